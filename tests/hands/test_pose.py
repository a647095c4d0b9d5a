"""Hand pose files and quaternion helpers (:mod:`exgrasp.hands.pose`)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.hands.pose import POSE_FORMAT, compose, load_pose, matrix_to_quat, pose_to_dict, quat_to_matrix
from exgrasp.hands.scene import Pose

quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1)


@given(quaternions)
def test_quaternion_matrix_round_trip(q) -> None:
    q = np.asarray(q) / np.linalg.norm(q)
    r = quat_to_matrix(q)
    assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert_allclose(np.linalg.det(r), 1.0, rtol=1e-12)
    back = matrix_to_quat(r)
    assert back[0] >= 0
    assert_allclose(back, q if q[0] >= 0 else -q, atol=1e-9)  # q and -q are one rotation
    # scipy's rotation (x, y, z, w order) is the independent reference
    assert_allclose(r, Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix(), atol=1e-12)


def test_quat_to_matrix_known_values_and_normalises() -> None:
    assert_allclose(quat_to_matrix([2.0, 0, 0, 0]), np.eye(3), atol=1e-15)
    s = np.sqrt(0.5)
    assert_allclose(quat_to_matrix([s, 0, 0, s]), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)


def test_compose_applies_the_rigid_motion() -> None:
    rng = np.random.default_rng(2)
    r = Rotation.random(random_state=3).as_matrix()
    t = rng.normal(size=3)
    pose = Pose((0.1, -0.2, 0.3), tuple(matrix_to_quat(Rotation.random(random_state=4).as_matrix())))
    out = compose(r, t, pose)
    assert_allclose(out.position, r @ np.array(pose.position) + t, atol=1e-12)
    assert_allclose(quat_to_matrix(out.quaternion), r @ quat_to_matrix(pose.quaternion), atol=1e-12)


def test_pose_file_round_trip(tmp_path, exhand) -> None:
    wrist = Pose((0.01, 0.02, 0.15), (0.0, 1.0, 0.0, 0.0))
    joints = {"index_mcp": 0.4, "thumb_abd": -0.2}
    doc = pose_to_dict(exhand, wrist, joints)
    assert doc["format"] == POSE_FORMAT == "exgrasp.handpose/1" and doc["hand"] == exhand.source
    path = tmp_path / "pose.json"
    path.write_text(json.dumps(doc))
    back, back_joints = load_pose(str(path), exhand)
    assert_allclose(back.position, wrist.position, rtol=0)
    assert_allclose(back.quaternion, wrist.quaternion, atol=1e-15)
    assert back_joints == joints


def test_pose_quaternion_is_normalised_on_reading(tmp_path, exhand) -> None:
    path = tmp_path / "pose.json"
    path.write_text(json.dumps({"format": POSE_FORMAT, "wrist": {"position": [0, 0, 0.1],
                                                                 "quaternion": [2, 0, 0, 0]},
                                "joints": {}}))
    with pytest.warns(ExgraspWarning, match=r"wrist.quaternion: quaternion has length 2; normalised"):
        pose, joints = load_pose(str(path), exhand)
    assert_allclose(pose.quaternion, [1, 0, 0, 0], rtol=1e-15)
    assert joints == {}


@pytest.mark.parametrize(("doc", "message"), [
    ([1, 2], "expected a JSON object, got list"),
    ({"format": "exgrasp.handpose/2"}, 'format: expected "exgrasp.handpose/1", got \'exgrasp.handpose/2\''),
    ({"format": POSE_FORMAT, "hand": 3, "wrist": {"position": [0, 0, 0], "quaternion": [1, 0, 0, 0]},
      "joints": {}}, "hand: expected a string, got 3"),
    ({"format": POSE_FORMAT, "wrist": {"position": [0, 0, 0], "quaternion": [1, 0, 0, 0]},
      "joints": {"pinky_mcp": 0.1}}, "joints.pinky_mcp: the hand builtin:exhand has no such joint"),
    ({"format": POSE_FORMAT, "wrist": {"position": [0, 0], "quaternion": [1, 0, 0, 0]}, "joints": {}},
     "wrist.position: expected"),
])
def test_bad_pose_files_give_one_line_errors_naming_the_field(tmp_path, exhand, doc, message) -> None:
    path = tmp_path / "pose.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError) as info:
        load_pose(str(path), exhand)
    text = str(info.value)
    assert text.startswith(f"{path}: {message}"), text
    assert "\n" not in text

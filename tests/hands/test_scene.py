"""Hand and object in one MuJoCo model (:mod:`exgrasp.hands.scene`): configuration, contacts read back."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.mesh.builtin import builtin_object

mujoco = pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.hands.scene import Pose, build_scene, read_contacts, rest_self_pairs, self_contacts  # noqa: E402

DOWN = (0.0, 1.0, 0.0, 0.0)  # 180 deg about x: the palm's +z face looks down


def _scene(hand, z: float, **kw):
    """The hand's wrist fixed at height ``z`` over the box, the object free (MuJoCo does not
    collide two bodies that are both welded to the world)."""
    kw.setdefault("object_free", True)
    kw.setdefault("excludes", rest_self_pairs(hand))  # knuckles seated in the palm
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_scene(hand, builtin_object("box"), wrist=Pose((0.0, 0.0, z), DOWN), **kw)


def test_palm_above_the_box_top_reads_contacts_on_the_top_face(exhand) -> None:
    """The palm (half thickness 10 mm) 0.5 mm into the box top z = 0.03: object points on
    z = 0.03, outward normals +z, distance -0.5 mm, hand points 0.5 mm below."""
    scene = _scene(exhand, 0.03 + 0.01 - 0.0005)
    mujoco.mj_forward(scene.model, scene.data)
    c, self_pen = read_contacts(scene)
    assert len(c) >= 1 and set(c.links) == {"palm"}
    assert_allclose(c.points[:, 2], 0.03, atol=1e-6)
    assert_allclose(c.normals, np.tile([0, 0, 1.0], (len(c), 1)), atol=1e-9)
    assert_allclose(c.distances, -0.0005, atol=2e-5)
    assert_allclose(c.hand_points, c.points + c.normals * c.distances[:, None], atol=1e-12)
    assert all(scene.is_hand[g] for g in c.geoms)
    assert self_pen == 0.0


def test_nothing_touches_far_away_and_a_margin_reports_near_contacts(exhand) -> None:
    far = _scene(exhand, 0.03 + 0.01 + 0.001)  # 1 mm above the top
    mujoco.mj_forward(far.model, far.data)
    assert len(read_contacts(far)[0]) == 0
    near = _scene(exhand, 0.03 + 0.01 + 0.001, margin=2e-3)
    mujoco.mj_forward(near.model, near.data)
    c, _ = read_contacts(near)
    palm = np.array([k == "palm" for k in c.links])
    assert palm.sum() >= 1
    assert_allclose(c.distances[palm], 0.001, atol=2e-5)  # a gap: positive distance
    assert (c.distances > 0).all()  # the fingers are farther still


def test_configuration_round_trip(exhand) -> None:
    scene = _scene(exhand, 0.2)
    q = np.array([0.5 * (j.range[0] + j.range[1]) for j in exhand.joints])
    scene.set_configuration(None, q)
    joints = scene.joints()
    assert list(joints) == list(exhand.joint_names)
    assert_allclose([joints[j.name] for j in exhand.joints], q, rtol=0)
    assert_allclose(scene.joint_vector(joints), q, rtol=0)


def test_free_wrist_pose_round_trip(exhand) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(exhand, builtin_object("box"))
    assert scene.wrist_qadr is not None
    s = np.sqrt(0.5)
    pose = Pose((0.01, -0.02, 0.3), (s, 0.0, s, 0.0))
    scene.set_configuration(pose, np.zeros(len(exhand.joints)))
    mujoco.mj_kinematics(scene.model, scene.data)
    back = scene.wrist()
    assert_allclose(back.position, pose.position, rtol=0)
    assert_allclose(back.quaternion, pose.quaternion, atol=1e-15)


def test_rest_self_pairs_are_the_only_hand_hand_contacts_at_rest(exhand) -> None:
    pairs = rest_self_pairs(exhand)
    assert all(isinstance(a, str) and isinstance(b, str) for a, b in pairs)
    scene = _scene(exhand, 0.3, excludes=pairs)
    mujoco.mj_forward(scene.model, scene.data)
    assert self_contacts(scene) == []
    assert read_contacts(scene)[1] == 0.0
    # without the exclusions those pairs do touch at rest (and nothing else does)
    scene = _scene(exhand, 0.3, excludes=())
    mujoco.mj_forward(scene.model, scene.data)
    m = scene.model
    touching = {tuple(sorted((m.body(b1).name, m.body(b2).name))) for b1, b2, *_ in self_contacts(scene)}
    assert touching and touching <= {tuple(sorted(p)) for p in pairs}
    assert read_contacts(scene)[1] > 0

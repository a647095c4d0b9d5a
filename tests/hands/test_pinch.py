"""Fingertip pinches by IK, and the shipped Allegro pinch of the built-in box (issue 13).

The shipped pose must give, from the contacts MuJoCo reports there, a force-closure example
with every contact on a face and every region on the box non-empty at beta 0.3; a fit on the
box from it must return grasps whose certified contacts pass the LP of Definition 5
(``quality_lp``, which shares nothing with the hull or membership code) at beta Q(G), checked
here in a fresh MuJoCo model.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np
import pytest

from exgrasp.core.quality import quality_lp
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.regions.file import load_regions

from .conftest import ALLEGRO

TIP_LINKS = {"link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"}


def _quiet(f, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*args, **kwargs)


@pytest.fixture(scope="module")
def allegro():
    from exgrasp.hands.model import load_hand

    return _quiet(load_hand, str(ALLEGRO))


@pytest.fixture(scope="module")
def box_example(allegro):
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.pinch import ALLEGRO_BOX_PINCH
    from exgrasp.hands.pose import load_pose

    wrist, joints = load_pose(str(ALLEGRO_BOX_PINCH), allegro)
    return _quiet(hand_example, allegro, builtin_object("box"), wrist=wrist, joints=joints)


@pytest.fixture(scope="module")
def box_regions(tmp_path_factory, box_example):
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.io import dumps, grasp_to_dict

    out = tmp_path_factory.mktemp("abox")
    ex = out / "example.json"
    ex.write_text(dumps(grasp_to_dict(box_example.grasp)))
    _quiet(run_regions, str(ex), "builtin:box", "gravity", "quality", 0.3, "sample", 4000, 0,
           str(out), render=False)
    return out / "regions.json"


def test_shipped_pose_is_a_fingertip_pinch_on_faces_in_force_closure(box_example):
    from exgrasp.core.quality import assess
    from exgrasp.core.task import ball_task
    from exgrasp.formats.task import load_task
    from exgrasp.hands.pregrasp import off_face_angles

    ex = box_example
    assert set(ex.contacts.links) == TIP_LINKS and len(ex.contacts) == 4  # one per tip, no phalanx
    assert ex.penetration <= 1e-3 and ex.self_penetration <= 1e-4
    angles = off_face_angles(builtin_object("box"), ex.contacts.points, ex.contacts.normals)
    assert np.all(angles <= 1.0)  # on faces (not edges): within 1 degree of the face normal
    assert assess(ex.grasp.extremes()[0], ball_task()).force_closure
    # independently of the hull code: the LP of Definition 5 for the gravity task is positive
    assert quality_lp(ex.grasp.extremes()[0], load_task("gravity").points) > 1e-3


def test_shipped_pose_regions_on_the_box_are_all_non_empty(box_regions):
    doc = json.loads(box_regions.read_text())
    counts = [len(c["samples"]) for c in doc["contacts"]]
    assert len(counts) == 4 and min(counts) > 0
    assert doc["empty_regions"] == []


@pytest.fixture(scope="module")
def box_fit(tmp_path_factory, box_regions):
    from exgrasp.hands.app import run_fit

    out = tmp_path_factory.mktemp("aboxfit")
    summary = _quiet(run_fit, str(box_regions), str(ALLEGRO), 4, str(out), seed=0, tries=40,
                     simulate=False)
    return summary, json.loads((out / "handgrasps.json").read_text())


def test_fit_on_the_box_returns_grasps_the_independent_lp_certifies(box_fit, box_regions):
    summary, doc = box_fit
    assert summary["found"] == len(doc["grasps"]) == 4  # seeded: 4 of 4 (10 of 10 in the bench)
    rf = load_regions(str(box_regions))
    example = rf.example
    beta_q = rf.beta * quality_lp(example.extremes()[0], rf.task.points)
    np.testing.assert_allclose(doc["guaranteed_quality"], beta_q, rtol=1e-6)
    for entry in doc["grasps"]:
        chosen = sorted((c for c in entry["contacts"] if c["region"] is not None),
                        key=lambda c: c["region"])
        assert [c["region"] for c in chosen] == list(range(example.n_contacts))
        assert [c["link"] for c in chosen] == list(example.links)
        w = example.with_contacts(np.array([c["point"] for c in chosen]),
                                  np.array([c["normal"] for c in chosen])).extremes()[0]
        assert quality_lp(w, rf.task.points) >= beta_q * (1 - 1e-7)


def test_fit_grasps_are_physically_valid_in_a_fresh_model(box_fit, allegro):
    import mujoco

    from exgrasp.hands.scene import Pose, build_scene, read_contacts, rest_self_pairs

    _, doc = box_fit
    obj = builtin_object("box").translated(-np.asarray(doc["object"]["to_mesh"]))
    for entry in doc["grasps"]:
        q = np.array([entry["joints"][j.name] for j in allegro.joints])
        assert np.all(q >= allegro.lower) and np.all(q <= allegro.upper)
        w = entry["wrist"]
        scene = _quiet(build_scene, allegro, obj, wrist=Pose(tuple(w["position"]), tuple(w["quaternion"])),
                       margin=2e-3, excludes=rest_self_pairs(allegro), object_free=True)
        scene.data.qpos[scene.qadr] = q
        mujoco.mj_forward(scene.model, scene.data)
        contacts, self_pen = read_contacts(scene)
        assert self_pen <= 1e-4
        assert -contacts.distances.min() <= 1e-3 + 1e-9
        touching = contacts.select(contacts.distances <= 1e-4)
        found = {(lk, tuple(np.round(p, 6))) for lk, p in zip(touching.links, touching.points,
                                                             strict=True)}
        assert {(c["link"], tuple(np.round(c["point"], 6))) for c in entry["contacts"]} == found


@pytest.fixture(scope="module")
def pose_script():
    from pathlib import Path

    bench = Path(__file__).resolve().parents[2] / "benchmarks"
    sys.path.insert(0, str(bench))
    try:
        import allegro_box_pose
    finally:
        sys.path.remove(str(bench))
    return allegro_box_pose


def test_fingertip_pinch_puts_each_pad_on_its_point_and_rebuilds_the_shipped_pose(allegro,
                                                                                  pose_script):
    import mujoco

    from exgrasp.hands.pinch import ALLEGRO_BOX_PINCH, fingertip_pinch
    from exgrasp.hands.pose import load_pose
    from exgrasp.hands.scene import build_scene

    box = builtin_object("box")
    tips, start = pose_script.pinch_tips(*pose_script.CHOSEN)
    wrist, joints = _quiet(fingertip_pinch, allegro, box, tips, start, pose_script.START_JOINTS)
    scene = _quiet(build_scene, allegro, box)
    scene.set_configuration(wrist, scene.joint_vector(joints))
    mujoco.mj_kinematics(scene.model, scene.data)
    for t in tips:  # the tip spheres' centres: 12 mm (radius) less 0.3 mm (aimed depth) out
        body = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, t.link)
        d = scene.data.xpos[body] - np.asarray(t.point)
        n = np.asarray(t.normal)
        assert 0.0110 <= d @ n <= 0.0120
        # along the face the IK weights the error by 0.1: index and ring stay within 6 mm
        assert np.linalg.norm(d - (d @ n) * n) <= 0.006
    w0, j0 = load_pose(str(ALLEGRO_BOX_PINCH), allegro)
    np.testing.assert_allclose(wrist.position, w0.position, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.dot(wrist.quaternion, w0.quaternion)), 1.0, atol=1e-9)
    np.testing.assert_allclose([joints[k] for k in j0], list(j0.values()), atol=1e-5)


def test_fingertip_pinch_refuses_bad_tips(allegro):
    from exgrasp.hands.pinch import TipTarget, fingertip_pinch
    from exgrasp.hands.scene import Pose

    box = builtin_object("box")
    start = Pose((0.0, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0))
    with pytest.raises(InputError, match=r"^tips\[0\]\.link: .* has no link 'thumb'"):
        fingertip_pinch(allegro, box, [TipTarget("thumb", (0, 0, 0.03), (0, 0, 1), 0.01)], start)
    with pytest.raises(InputError, match=r"^tips\[1\]\.normal: expected a non-zero 3-vector"):
        fingertip_pinch(allegro, box, [TipTarget("link_3.0_tip", (0, 0, 0.03), (0, 0, 1), 0.01),
                                       TipTarget("link_7.0_tip", (0, 0, 0.03), (0, 0, 0), 0.01)],
                        start)

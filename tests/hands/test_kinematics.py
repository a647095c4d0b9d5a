"""Kinematics on a hand scene (:mod:`exgrasp.hands.kinematics`): Jacobians, the body tree, closing."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.mesh.builtin import builtin_object
from exgrasp.tol import PHYSICS

mujoco = pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.hands.kinematics import (  # noqa: E402
    ancestors,
    approach_until_touch,
    body_jacobians,
    close_fingers,
    closing_directions,
    joint_body,
    leaf_bodies,
    point_jacobian,
    tip_point,
)
from exgrasp.hands.scene import Pose, build_scene, read_contacts, rest_self_pairs  # noqa: E402


def _scene(hand, wrist=None, obj="box"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_scene(hand, builtin_object(obj), wrist=wrist, excludes=rest_self_pairs(hand),
                           object_free=wrist is not None)


def test_body_tree_of_the_builtin_hand(exhand) -> None:
    s = _scene(exhand, Pose((0, 0, 0.3), (1, 0, 0, 0)))
    m = s.model
    names = {m.body(b).name for b in leaf_bodies(s)}
    assert names == {"index_distal", "middle_distal", "ring_distal", "thumb_distal"}
    up = {m.body(b).name for b in ancestors(s, m.body("index_distal").id)}
    assert up == {"index_distal", "index_middle", "index_proximal", "index_base", "palm"}
    jb = joint_body(s)
    assert [m.body(b).name for b in jb[:4]] == ["index_base", "index_proximal", "index_middle",
                                                "index_distal"]


def test_point_jacobian_matches_finite_differences(exhand) -> None:
    s = _scene(exhand, Pose((0, 0, 0.3), (1, 0, 0, 0)))
    m, d = s.model, s.data
    rng = np.random.default_rng(0)
    d.qpos[s.qadr] = [rng.uniform(*j.range) for j in exhand.joints]
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    b = m.body("index_distal").id
    local = np.array([0.0, 0.01, 0.002])
    x = d.xpos[b] + d.xmat[b].reshape(3, 3) @ local
    jac = point_jacobian(s, x, b)
    jp, jr = body_jacobians(s, x, b)
    assert_allclose(jp, jac, rtol=0)
    h = 1e-7
    for k in range(len(exhand.joints)):
        q0 = d.qpos.copy()
        d.qpos[s.qadr[k]] += h
        mujoco.mj_kinematics(m, d)
        x1 = d.xpos[b] + d.xmat[b].reshape(3, 3) @ local
        d.qpos[:] = q0
        mujoco.mj_kinematics(m, d)
        assert_allclose((x1 - x) / h, jac[:, s.dadr[k]], atol=1e-5)
    assert_allclose(np.linalg.norm(jr[:, s.dadr[3]]), 1.0, rtol=1e-9)  # a hinge: unit angular rate


def test_closing_directions_close_the_flexion_joints_and_skip_abduction(exhand) -> None:
    s = _scene(exhand, Pose((0, 0, 0.3), (1, 0, 0, 0)))
    mujoco.mj_forward(s.model, s.data)  # documented: needs a forward pass (mj_jac reads cdof)
    centre = np.array([0.0, 0.0, 0.3 + 0.05])  # above the palm, on its +z side
    direction = closing_directions(s, centre)
    names = [j.name for j in exhand.joints]
    for name, v in zip(names, direction, strict=True):
        assert v == (0.0 if name.endswith("_abd") else 1.0), name
    tip = tip_point(s, s.model.body("index_distal").id)
    g = s.model.geom("index_distal_geom").id
    assert_allclose(tip, s.data.geom_xpos[g], atol=1e-12)


def test_close_fingers_stops_on_the_object_without_deep_penetration(exhand) -> None:
    """The hand over the cylinder, palm toward it; closing ends with links touching, none deeper
    than PHYSICS.close_penetration, joints within their limits."""
    wrist = Pose((0.0, 0.0, 0.07), (0.0, 1.0, 0.0, 0.0))  # palm faces -z, over the cylinder's top
    s = _scene(exhand, wrist, obj="cylinder")
    mujoco.mj_forward(s.model, s.data)
    joints = close_fingers(s, np.zeros(3))
    q = np.array([joints[j.name] for j in exhand.joints])
    assert np.all(q >= exhand.lower - 1e-12) and np.all(q <= exhand.upper + 1e-12)
    c, _ = read_contacts(s)
    assert len(c) and c.distances.min() >= -PHYSICS.close_penetration - 1e-9
    assert (c.distances <= PHYSICS.touch).any()
    assert q.any()  # something closed


def test_approach_needs_a_free_wrist_and_stops_at_the_touch(exhand) -> None:
    fixed = _scene(exhand, Pose((0, 0, 0.3), (1, 0, 0, 0)))
    with pytest.raises(ValueError, match="free wrist"):
        approach_until_touch(fixed, np.array([0, 0, -1.0]))
    s = _scene(exhand)
    s.set_configuration(Pose((0.0, 0.0, 0.06), (0.0, 1.0, 0.0, 0.0)), np.zeros(len(exhand.joints)))
    mujoco.mj_forward(s.model, s.data)
    assert approach_until_touch(s, np.array([0, 0, -1.0]))
    c, _ = read_contacts(s)
    assert c.distances.min() <= PHYSICS.touch and c.distances.min() >= -PHYSICS.close_penetration - 1e-9
    s.set_configuration(Pose((0.0, 0.0, 0.06), (0.0, 1.0, 0.0, 0.0)), np.zeros(len(exhand.joints)))
    mujoco.mj_forward(s.model, s.data)
    assert not approach_until_touch(s, np.array([0, 0, 1.0]), limit=0.02)  # moving away

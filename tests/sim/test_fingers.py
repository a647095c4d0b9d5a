"""Point fingers (:mod:`exgrasp.sim.fingers`): the quaternion helper, placement, commands."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.sim.fingers import FINGER_CONTYPE, OBJECT_CONTYPE, PointFingers, quat_z_to


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by the unit quaternion q = (w, x, y, z): v + 2 w (u x v) + 2 u x (u x v)."""
    w, u = q[0], q[1:]
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda d: np.linalg.norm(d) > 1e-3))
def test_quat_z_to_turns_z_onto_the_direction(d) -> None:
    d = np.asarray(d)
    q = quat_z_to(d)
    assert_allclose(np.linalg.norm(q), 1.0, rtol=1e-12)
    assert_allclose(_rotate(q, np.array([0.0, 0.0, 1.0])), d / np.linalg.norm(d), atol=1e-9)


def test_quat_z_to_known_values() -> None:
    assert_allclose(quat_z_to([0, 0, 2.0]), [1, 0, 0, 0], atol=1e-15)  # identity
    assert_allclose(quat_z_to([0, 0, -1.0]), [0, 1, 0, 0], atol=1e-15)  # half turn about x
    s = np.sqrt(0.5)
    assert_allclose(quat_z_to([1.0, 0, 0]), [s, 0, s, 0], atol=1e-15)  # quarter turn about y


@pytest.fixture()
def compiled():
    mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")
    fingers = PointFingers(3, radius=0.005, clearance=0.001, travel=0.02)
    spec = mujoco.MjSpec()
    fingers.add_to(spec)
    model = spec.compile()
    fingers.bind(model)
    return mujoco, fingers, model, mujoco.MjData(model)


def test_point_fingers_add_bind_and_place(compiled) -> None:
    mujoco, fingers, model, data = compiled
    assert (model.nbody, model.njnt, model.nu) == (4, 3, 3)  # the world and three fingers
    assert len(fingers.geoms) == 3
    for g in fingers.geoms:
        assert_allclose(model.geom_size[g, 0], 0.005, rtol=0)
        assert (model.geom_contype[g], model.geom_conaffinity[g]) == (FINGER_CONTYPE, OBJECT_CONTYPE)
    for j in range(3):
        assert_allclose(model.jnt_range[j], [-0.02, 0.02], rtol=0)
    rng = np.random.default_rng(4)
    pos = rng.normal(size=(3, 3)) * 0.05
    nor = rng.normal(size=(3, 3))
    nor /= np.linalg.norm(nor, axis=1, keepdims=True)
    fingers.place(model, pos, 2.0 * nor)  # normals need not be unit
    mujoco.mj_kinematics(model, data)
    for i in range(3):
        b = model.body(f"finger{i}").id
        # the sphere's centre is radius + clearance out along the normal; the slide pushes along -n
        assert_allclose(data.xpos[b], pos[i] + 0.006 * nor[i], atol=1e-12)
        assert_allclose(data.xaxis[model.joint(f"finger{i}_slide").id], -nor[i], atol=1e-9)


def test_point_fingers_command_ramps_the_forces_and_no_contact_means_no_depth(compiled) -> None:
    mujoco, fingers, model, data = compiled
    fingers.set_forces([1.0, 2.0, 3.0])
    fingers.command(model, data, 0.5)
    assert_allclose(data.ctrl, [0.5, 1.0, 1.5], rtol=0)
    fingers.command(model, data, 1.0)
    assert_allclose(data.ctrl, [1.0, 2.0, 3.0], rtol=0)
    mujoco.mj_forward(model, data)
    assert fingers.tip_contacts(model, data).shape == (0,)
    with pytest.raises(ValueError):
        fingers.set_forces([1.0, 2.0])  # one force per finger

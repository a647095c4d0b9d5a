"""Validation cases of the physics check: each must discriminate (hold vs fall)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp import ContactModel, Grasp, ball_task, builtin_object, gravity_task
from exgrasp.errors import InputError
from exgrasp.sim.protocol import PointFingerSim, SimParams, pose_change, run_direction, task_directions

from .test_forces import SIDE_NORMALS, SIDES

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")

BOX = builtin_object("box")  # 0.10 x 0.08 x 0.06 m
POLES = np.array([[0.05, 0, 0], [-0.05, 0, 0], [0, 0.04, 0], [0, -0.04, 0], [0, 0, 0.03], [0, 0, -0.03]])
POLE_NORMALS = POLES / np.linalg.norm(POLES, axis=1, keepdims=True)


def _quality(pos, nor, task, mu=0.5):
    from exgrasp.draw import grasp_quality

    return grasp_quality(Grasp(pos, nor, (ContactModel("hard", mu, 6),)), task)


@pytest.fixture(scope="module")
def pole_sim():
    return PointFingerSim(BOX, 6, 0.5, SimParams())


def test_six_pole_contacts_hold_the_box_under_gravity(pole_sim):
    task = gravity_task()
    wrenches, gauges = task_directions(task)
    budget = 1 / _quality(POLES, POLE_NORMALS, task)
    res = pole_sim.run(POLES, POLE_NORMALS, wrenches, gauges, budget_per_unit=budget, lp_mu=0.5, edges=6)
    assert len(res.directions) == 5  # four cone samples and the axis
    assert all(d.status == "simulated" for d in res.directions)
    assert res.held and res.held_loose
    assert res.translation < 1e-3 and res.rotation_deg < 1.0
    assert 0 < res.penetration < 1e-4  # the fingers touch, and barely sink in


def test_six_pole_contacts_hold_the_box_against_the_ball(pole_sim):
    task = ball_task(1.0)
    wrenches, gauges = task_directions(task)
    res = pole_sim.run(POLES, POLE_NORMALS, wrenches, gauges,
                       budget_per_unit=1 / _quality(POLES, POLE_NORMALS, task), lp_mu=0.5, edges=6)
    assert len(res.directions) == 12
    assert res.held
    assert res.penetration < 1e-3


def test_contacts_all_on_one_side_fall(pole_sim):
    # the LP finds no forces: the grasp fails without simulating ...
    sim = PointFingerSim(BOX, 4, 0.5, SimParams())
    pos = np.array([[0.05, y, z] for y in (-0.02, 0.02) for z in (-0.01, 0.01)])
    nor = np.tile([1.0, 0.0, 0.0], (4, 1))
    wrenches, gauges = task_directions(gravity_task())
    res = sim.run(pos, nor, wrenches, gauges, budget_per_unit=10.0, lp_mu=0.5, edges=6)
    assert not res.held
    assert {d.status for d in res.directions} == {"infeasible"}
    # ... and physically: squeezed from one side with the pole grasp's forces, the box goes
    sim.fingers.place(sim.model, pos, nor)
    sim.fingers.set_forces(np.full(4, 0.5))
    ok, ok_loose, moved, _, _ = run_direction(sim.model, sim.data, sim.fingers, sim.body_id,
                                              0.981 * wrenches[-1], sim.params)
    assert not ok and not ok_loose and moved >= 0.02


@pytest.mark.parametrize(("factor", "holds"), [(0.95, False), (1.05, True)])
def test_side_contacts_at_the_friction_limit(factor, holds):
    # four side contacts carry the weight by friction alone, each exactly at the LP's limit
    # (no shrink): the box holds when the simulator's mu is slightly above the LP's, slips below
    lp_mu = 0.5
    sim = PointFingerSim(BOX, 4, lp_mu * factor, SimParams(shrink=0.0))
    axis = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    res = sim.run(SIDES, SIDE_NORMALS, axis, [1.0], budget_per_unit=1 / lp_mu, lp_mu=lp_mu, edges=6)
    d = res.directions[0]
    assert d.status == "simulated"
    assert_allclose(d.total_force, sim.params.scale / lp_mu, rtol=1e-9)
    assert d.held is holds
    if holds:
        assert d.translation < 1e-3
    else:
        assert d.translation >= sim.params.loose_translation  # it slides down and away


def test_frictionless_contacts_get_a_frictionless_sim():
    sim = PointFingerSim(BOX, 6, 0.0, SimParams())
    assert set(sim.model.geom_condim.tolist()) == {1}
    wrenches, gauges = task_directions(gravity_task(cone_deg=0.0, samples=1))
    # poles, frictionless: the bottom finger carries the weight
    res = sim.run(POLES, POLE_NORMALS, wrenches, gauges, budget_per_unit=1.0, lp_mu=0.0, edges=1)
    assert res.held
    # a side-only grasp cannot, without friction
    side = PointFingerSim(BOX, 4, 0.0, SimParams())
    res = side.run(SIDES, SIDE_NORMALS, wrenches, gauges, budget_per_unit=100.0, lp_mu=0.0, edges=1)
    assert not res.held and res.directions[0].status == "infeasible"


def test_directions_and_their_budgets():
    w, g = task_directions(gravity_task(cone_deg=20.0, samples=4))
    assert w.shape == (5, 6)
    assert_allclose(g[:4], 1.0, rtol=1e-9)
    # the axis is outside the hull of the 4 boundary samples: its gauge is 1 / cos 20 deg
    assert_allclose(g[4], 1 / np.cos(np.radians(20.0)), rtol=1e-7)
    w, g = task_directions(ball_task(0.5))
    assert_allclose(np.abs(w).sum(axis=1), 0.5, rtol=0)
    assert_allclose(g, 1.0, rtol=0)


def test_pose_change_measures_translation_and_angle():
    half = np.radians(10.0) / 2
    t, r = pose_change([0, 0, 0], [1, 0, 0, 0], [0.003, 0.004, 0], [np.cos(half), 0, np.sin(half), 0])
    assert_allclose(t, 0.005, rtol=1e-12)
    assert_allclose(r, 10.0, rtol=1e-9)


def test_bad_params_are_refused():
    with pytest.raises(InputError, match="mass"):
        SimParams(mass=0.0)
    with pytest.raises(InputError, match="ramp"):
        SimParams(ramp=2.0, duration=1.0)

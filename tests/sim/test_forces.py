"""The budgeted force LP, checked against exgrasp's own quality LP and by its constraints."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp import ContactModel, Grasp, gravity_task
from exgrasp.contact import tangent_basis
from exgrasp.errors import InputError
from exgrasp.quality import gauge_lp
from exgrasp.sim.forces import budgeted_forces, pyramid_edges

from ..helpers import random_example

BOX_POLES = np.array([[0.05, 0, 0], [-0.05, 0, 0], [0, 0.04, 0], [0, -0.04, 0], [0, 0, 0.03], [0, 0, -0.03]])


def _poles():
    return BOX_POLES, BOX_POLES / np.linalg.norm(BOX_POLES, axis=1, keepdims=True)


def _check_solution(sol, pos, nor, com, load, mu_lp, rtol=1e-7):
    """Equilibrium, normal forces and the friction pyramid, from the force vectors alone."""
    f = sol.forces
    r = pos - com
    assert_allclose(f.sum(axis=0), load[:3], atol=rtol * np.abs(load).max())
    assert_allclose(np.cross(r, f).sum(axis=0), load[3:], atol=rtol * np.abs(load).max())
    d = -nor
    normal = np.einsum("ij,ij->i", f, d)
    assert_allclose(normal, sol.normal, atol=rtol * np.abs(load).max())
    t1, t2 = tangent_basis(d)
    tang = np.stack([np.einsum("ij,ij->i", f, t1), np.einsum("ij,ij->i", f, t2)], axis=1)
    # inside the circle of radius mu_lp * normal (the pyramid is inscribed in it)
    assert np.all(np.linalg.norm(tang, axis=1) <= mu_lp * normal + rtol * np.abs(load).max())


def test_pole_grasp_total_force_is_the_quality_gauge():
    pos, nor = _poles()
    g = Grasp(pos, nor, (ContactModel("hard", 0.5, 6),))
    w, _, _ = g.extremes()
    task = gravity_task()
    for s in task.points:
        load = 0.981 * s
        sol = budgeted_forces(pos, nor, np.zeros(3), load, mu=0.5, edges=6, budget=10.0, shrink=0.0)
        assert sol.feasible and sol.shrink == 0.0
        # Definition 5 by exgrasp's LP over the grasp's unit extremes: the same least total force
        assert_allclose(sol.total, 0.981 * gauge_lp(w, s[None, :])[0], rtol=1e-7)
        _check_solution(sol, pos, nor, np.zeros(3), load, 0.5)


@pytest.mark.parametrize("seed", range(6))
def test_random_grasps_agree_with_the_quality_lp(seed):
    g = random_example(np.random.default_rng(seed), "mug", 5, ContactModel("hard", 0.7, 6))
    rng = np.random.default_rng(100 + seed)
    load = rng.normal(size=6) * np.r_[1, 1, 1, 0.02, 0.02, 0.02]
    w, _, _ = g.extremes()
    expected = gauge_lp(w, load[None, :])[0]
    sol = budgeted_forces(g.positions, g.normals, g.center_of_mass, load, mu=0.7, edges=g.models[0].edges,
                          budget=1e9, shrink=0.0)
    if np.isfinite(expected):
        assert sol.feasible
        assert_allclose(sol.total, expected, rtol=1e-6)
        _check_solution(sol, g.positions, g.normals, g.center_of_mass, load, 0.7, rtol=1e-6)
    else:
        assert sol.status == "infeasible"


def test_shrunk_pyramid_keeps_forces_inside_the_cone():
    pos, nor = _poles()
    load = np.array([0.2, 0.1, 0.9, 0.0, 0.0, 0.0])
    sol = budgeted_forces(pos, nor, np.zeros(3), load, mu=0.5, edges=6, budget=5.0, shrink=0.05)
    assert sol.feasible and sol.shrink == 0.05
    assert_allclose(sol.budget, 5.0 / 0.95, rtol=1e-12)
    _check_solution(sol, pos, nor, np.zeros(3), load, 0.5 * 0.95)


SIDES = np.array([[0.05, 0.02, 0], [0.05, -0.02, 0], [-0.05, 0.02, 0], [-0.05, -0.02, 0]])
SIDE_NORMALS = np.array([[1.0, 0, 0], [1, 0, 0], [-1, 0, 0], [-1, 0, 0]])
WEIGHT = np.array([0.0, 0.0, 0.981, 0.0, 0.0, 0.0])


def test_budget_is_enforced():
    # four side contacts: friction carries all the weight, total normal force m g / mu
    exact = budgeted_forces(SIDES, SIDE_NORMALS, np.zeros(3), WEIGHT, mu=0.5, edges=6, budget=100.0,
                            shrink=0.0)
    assert_allclose(exact.total, 0.981 / 0.5, rtol=1e-9)
    at = budgeted_forces(SIDES, SIDE_NORMALS, np.zeros(3), WEIGHT, mu=0.5, edges=6, budget=exact.total,
                         shrink=0.05)
    assert at.feasible and at.shrink == 0.05  # m g / (0.95 mu): exactly the margin
    assert_allclose(at.total, exact.total / 0.95, rtol=1e-9)
    short = budgeted_forces(SIDES, SIDE_NORMALS, np.zeros(3), WEIGHT, mu=0.5, edges=6,
                            budget=0.99 * exact.total, shrink=0.05)
    assert not short.feasible and short.status == "over budget" and short.shrink == 0.0
    assert_allclose(short.normal, 0.0, atol=0)


def test_a_grasp_the_margin_does_not_cover_gets_the_exact_pyramid():
    # friction and normal forces share the load: shrinking mu by 5 % costs 14 % more force,
    # so the LP falls back to smaller shrinks and finally to the guarantee's own pyramid
    pos = np.array([[0.03103193, -0.00386906, 0.03], [-0.02623134, -0.04, 0.00128233],
                    [0.04603723, 0.0026265, -0.03], [0.03098863, -0.03491489, 0.03]])
    nor = np.array([[0.0, 0, 1], [0, -1, 0], [0, 0, -1], [0, 0, 1]])
    exact = budgeted_forces(pos, nor, np.zeros(3), WEIGHT, mu=0.5, edges=6, budget=1e9, shrink=0.0)
    sol = budgeted_forces(pos, nor, np.zeros(3), WEIGHT, mu=0.5, edges=6, budget=exact.total, shrink=0.05)
    assert sol.feasible and sol.shrink == 0.0
    assert_allclose(sol.total, exact.total, rtol=1e-9)
    _check_solution(sol, pos, nor, np.zeros(3), WEIGHT, 0.5, rtol=1e-6)


def test_contacts_on_one_side_cannot_balance_gravity():
    pos = np.array([[0.05, y, z] for y in (-0.02, 0.02) for z in (-0.01, 0.01)])
    nor = np.tile([1.0, 0.0, 0.0], (4, 1))
    sol = budgeted_forces(pos, nor, np.zeros(3), [0, 0, 0.981, 0, 0, 0], mu=0.5, edges=6, budget=1e6)
    assert not sol.feasible and sol.status == "infeasible"


def test_frictionless_edges_and_bad_shrink():
    nor = np.array([[0.0, 0.0, 1.0]])
    assert_allclose(pyramid_edges(nor, 0.0, 6), [[[0.0, 0.0, -1.0]]], atol=0)
    with pytest.raises(InputError, match="shrink"):
        budgeted_forces(BOX_POLES, BOX_POLES, np.zeros(3), np.ones(6), mu=0.5, edges=6, budget=1.0,
                        shrink=1.0)

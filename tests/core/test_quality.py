import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.hull import Hull, hull_halfspaces
from exgrasp.core.quality import is_force_closure, quality, quality_from_support, quality_lp
from exgrasp.core.task import ball_task, gravity_task, polytope_task, rotation_task
from exgrasp.errors import DegenerateExampleError

from ..helpers import random_example, random_polytope_task

POLES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


@pytest.mark.parametrize("mu,expected", [(0.5, 0.408248), (1.0, 0.816497)])
def test_known_values_six_poles(mu, expected):
    g = Grasp(POLES, POLES, (ContactModel("hard", mu, 8),))
    w, _, _ = g.extremes()
    assert_allclose(quality(w, ball_task(1.0)), expected, rtol=1e-6)


def test_six_poles_polytope_tasks_hull_equals_lp():
    g = Grasp(POLES, POLES, (ContactModel("hard", 1.0, 8),))
    w, _, _ = g.extremes()
    for task in (gravity_task(), rotation_task()):
        assert_allclose(quality(w, task), quality_lp(w, task.points), rtol=1e-7)


@pytest.mark.parametrize("seed", range(12))
def test_hull_quality_equals_lp_quality_on_random_grasps(seed):
    rng = np.random.default_rng(seed)
    obj = ["sphere", "box", "cylinder", "mug"][seed % 4]
    g = random_example(rng, obj, int(rng.integers(3, 9)))
    w, _, _ = g.extremes()
    for task in (random_polytope_task(rng, 5), gravity_task(), rotation_task()):
        q_hull = quality(w, task)
        q_lp = quality_lp(w, task.points)
        assert_allclose(q_hull, q_lp, rtol=1e-6, atol=1e-12)


def test_quality_zero_when_task_impossible():
    # two frictionless contacts pushing up cannot pull down
    w = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0.1, 0, 0], [0, 0, 1, 0, 0.1, 0],
                  [0.1, 0, 1, 0, 0, 0.1], [0, 0.1, 1, 0, 0, 0], [0, 0, 1, -0.1, -0.1, -0.1]])
    down = polytope_task([[0, 0, -1, 0, 0, 0]])
    assert quality(w, down) == 0.0
    assert quality_lp(w, down.points) == 0.0
    assert not is_force_closure(w)


def test_quality_is_scale_free_in_torque_units():
    rng = np.random.default_rng(3)
    g = random_example(rng, "box", 6, ContactModel("hard", 0.5, 6))
    q1 = quality(g.extremes()[0], gravity_task())
    k = 1000.0  # metres -> millimetres, torque_scale along
    g2 = Grasp(g.positions * k, g.normals, g.models, g.center_of_mass * k, k)
    assert_allclose(quality(g2.extremes()[0], gravity_task()), q1, rtol=1e-9)


def test_merged_facets_of_a_cube_are_six():
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    normals, offsets = hull_halfspaces(cube)
    assert len(offsets) == 6
    assert_allclose(np.sort(np.abs(normals).max(axis=1)), 1.0, rtol=1e-12)
    assert_allclose(offsets, 1.0, rtol=1e-12)


def test_missing_directions_are_named():
    w = np.zeros((6, 6))
    w[:, :5] = np.random.default_rng(0).normal(size=(6, 5))  # no tz anywhere
    with pytest.raises(DegenerateExampleError, match=r"missing direction.*tz"):
        Hull.of(w)


def test_incidence_contains_the_facets_through_each_vertex():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(20, 6))
    hull = Hull.of(pts)
    gap = pts @ hull.normals.T - hull.offsets
    for i, rho in enumerate(hull.incidence()):
        assert_allclose(gap[i, rho], 0.0, atol=1e-9)
        others = np.setdiff1d(np.arange(hull.n_facets), rho)
        assert np.all(gap[i, others] < -1e-12)


def test_polytope_task_support():
    t = polytope_task([[1, 0, 0, 0, 0, 0], [0, 2, 0, 0, 0, 0]])
    assert_allclose(t.support(np.eye(6)), [1, 2, 0, 0, 0, 0], atol=0)
    assert_allclose(ball_task(2.0).support(np.eye(6)), 2.0, rtol=1e-15)


def test_gravity_and_rotation_task_geometry():
    g = gravity_task(cone_deg=20, magnitude=2.0, samples=4)
    f = g.points[:, :3]
    assert_allclose(np.linalg.norm(f, axis=1), 2.0, rtol=1e-14)
    assert_allclose(np.degrees(np.arccos(f[:, 2] / 2.0)), 20.0, rtol=1e-12)
    assert_allclose(g.points[:, 3:], 0.0, atol=0)
    r = rotation_task(sweep_deg=90, steps=4)
    axes_tilt = np.degrees(np.arccos(r.points[:, 2].max()))
    assert r.points.shape == (20, 6) and axes_tilt < 20.0 + 1e-9
    assert r.points[:, 0].max() > 0.9  # swept to +x


def test_quality_from_support_of_a_task_that_pushes_nowhere_is_infinite():
    assert quality_from_support([1.0, 2.0], [0.0, -1.0], 1.0) == float("inf")
    assert quality_from_support([1.0, 2.0], [0.5, 4.0], 1.0) == 0.5
    assert quality_from_support([-1e-18, 2.0], [0.5, 4.0], 1.0) == 0.0  # offsets clipped at 0

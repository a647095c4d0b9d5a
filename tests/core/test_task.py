"""Tasks (section 5): balls, gravity cones, rotations, polytopes, and their supports."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.task import Task, ball_task, gravity_task, polytope_task, rotation_task
from exgrasp.errors import InputError


def test_ball_support_is_radius_times_norm() -> None:
    t = ball_task(2.0)
    assert t.kind == "ball" and t.dim == 6 and t.scale == 2.0
    n = np.random.default_rng(1).normal(size=(5, 6))
    assert_allclose(t.support(n), 2.0 * np.linalg.norm(n, axis=1), rtol=1e-15)
    assert ball_task(1.0, dim=3).to_dict() == {"type": "ball", "radius": 1.0, "dim": 3}


def test_gravity_forces_are_on_the_cone_around_up() -> None:
    up = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    t = gravity_task(up, cone_deg=30.0, magnitude=2.0, samples=8)
    assert t.kind == "polytope" and t.points is not None and t.points.shape == (8, 6)
    f = t.points[:, :3]
    assert_allclose(t.points[:, 3:], 0.0, atol=0)  # pure forces
    assert_allclose(np.linalg.norm(f, axis=1), 2.0, rtol=1e-12)
    assert_allclose(f @ up / 2.0, np.cos(np.radians(30.0)), rtol=1e-12)
    spec = t.to_dict()
    assert_allclose(spec.pop("up"), up, rtol=1e-15)
    assert spec == {"type": "gravity", "cone_deg": 30.0, "magnitude": 2.0, "samples": 8}


def test_polytope_support_is_the_max_over_its_wrenches() -> None:
    rng = np.random.default_rng(2)
    w = rng.normal(size=(7, 6))
    t = polytope_task(w)
    n = rng.normal(size=(4, 6))
    assert_allclose(t.support(n), [max(row @ s for s in w) for row in n], rtol=1e-12)
    assert t.scale == pytest.approx(np.linalg.norm(w, axis=1).max(), rel=1e-15)


def test_rotation_sweeps_the_cone_from_up_to_toward() -> None:
    t = rotation_task((0, 0, 1), (1, 0, 0), sweep_deg=90.0, steps=2, cone_deg=0.0, samples=1)
    assert t.points is not None
    assert_allclose(t.points[:, :3], [[0, 0, 1], [np.sqrt(0.5), 0, np.sqrt(0.5)], [1, 0, 0]],
                    atol=1e-12)


@pytest.mark.parametrize("make, field", [
    (lambda: ball_task(0.0), "task.radius"),
    (lambda: gravity_task((0, 0, 0)), "task.up"),
    (lambda: gravity_task(cone_deg=90.0), "task.cone_deg"),
    (lambda: gravity_task(samples=0), "task.samples"),
    (lambda: rotation_task(toward=(0, 0, 2)), "task.toward"),
    (lambda: rotation_task(sweep_deg=200.0), "task.sweep_deg"),
    (lambda: polytope_task(np.zeros((0, 6))), "task.wrenches"),
])
def test_bad_parameters_name_their_field(make, field: str) -> None:  # noqa: ANN001
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        make()


def test_a_task_without_spec_describes_itself() -> None:
    assert Task("ball", 6, radius=0.5).to_dict() == {"type": "ball", "radius": 0.5}
    pts = np.eye(6)[:2]
    assert Task("polytope", 6, points=pts).to_dict() == {"type": "polytope", "wrenches": pts.tolist()}


def test_direction_errors_show_plain_lists_not_numpy_reprs():
    """3-D and planar tasks share one direction check; the value shows as a list."""
    from exgrasp.core.task import gravity_task
    from exgrasp.errors import InputError
    from exgrasp.planar.model import planar_gravity_task

    three = r"^task\.up: expected 3 finite numbers, not all zero, got \[0\.0, 0\.0, 0\.0\]$"
    two = r"^task\.up: expected 2 finite numbers, not both zero, got \[0\.0, 0\.0\]$"
    with pytest.raises(InputError, match=three):
        gravity_task(np.zeros(3))
    with pytest.raises(InputError, match=two):
        planar_gravity_task(np.array([0.0, 0.0]))
    with pytest.raises(InputError, match=r"task\.up: .*got 'up'"):
        gravity_task("up")


@pytest.mark.parametrize("k", [1, 2, 4, 20, 64, 65, 130])
def test_polytope_support_is_the_largest_product_exactly(k):
    """The running column maximum of Task.support equals numpy's max of the products."""
    rng = np.random.default_rng(k)
    task = polytope_task(rng.normal(size=(k, 6)))
    normals = rng.normal(size=(300, 6))
    normals[:7] = 0.0  # zero products: ties
    want = (normals @ task.points.T).max(axis=-1)
    got = task.support(normals)
    assert got.shape == (300,)
    np.testing.assert_array_equal(got, want)
    one = normals[10]  # one normal, shape (6,): numpy's max of its own (gemv) products
    assert task.support(one) == (one @ task.points.T).max()


def test_scale_is_measured_once_and_a_replaced_task_measures_its_own() -> None:
    t = polytope_task(np.random.default_rng(4).normal(size=(5, 6)))
    assert t.scale == float(np.linalg.norm(t.points, axis=1).max())
    assert t.scale is t.scale  # the same float object: not computed again
    bigger = dataclasses.replace(t, points=2 * t.points)
    assert bigger.scale == 2 * t.scale
    assert dataclasses.replace(ball_task(2.0), radius=3.0).scale == 3.0

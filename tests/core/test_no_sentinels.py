"""Issue 10, no sentinels: a failure is an error, never a value that reads as a result."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import OptimizeResult
from scipy.spatial import QhullError

import exgrasp.core.hull as hull_module
import exgrasp.core.quality as quality_module
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import gauge_lp, is_force_closure, quality_lp
from exgrasp.core.task import gravity_task, polytope_task, rotation_task
from exgrasp.errors import DegenerateExampleError, InputError, SolverError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.draw import RegionPoints, draw_contacts, grasp_quality, verify_grasps

UP = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0.1, 0, 0], [0, 0, 1, 0, 0.1, 0],
               [0.1, 0, 1, 0, 0, 0.1], [0, 0.1, 1, 0, 0, 0], [0, 0, 1, -0.1, -0.1, -0.1]], float)
"""Wrenches that all push up: they span R^6 but cannot pull down."""


def _failing_qhull(*args, **kwargs):  # noqa: ANN002, ANN003, ARG001
    raise QhullError("QH6154 Qhull precision error: initial simplex is flat (test)")


# --------------------------------------------------------------------------- gauge_lp


def test_gauge_lp_tells_infeasible_from_solver_failure(monkeypatch):
    down = np.array([[0, 0, -1, 0, 0, 0]], float)
    assert gauge_lp(UP, down)[0] == np.inf  # proven infeasible: a real Q = 0
    assert quality_lp(UP, down) == 0.0
    assert_allclose(gauge_lp(UP, [[0, 0, 2, 0, 0, 0]]), [2.0], rtol=1e-9)

    def stalled(*args, **kwargs):  # noqa: ANN002, ANN003, ARG001
        return OptimizeResult(status=4, fun=None, message="Numerical difficulties (test)")

    monkeypatch.setattr(quality_module, "linprog", stalled)
    with pytest.raises(SolverError, match=r"gauge_lp: HiGHS failed on target 0 of 1 \(status 4"):
        gauge_lp(UP, down)
    with pytest.raises(SolverError, match="status 4"):
        quality_lp(UP, down)


def test_gauge_lp_iteration_limit_is_an_error(monkeypatch):
    def limited(*args, **kwargs):  # noqa: ANN002, ANN003, ARG001
        return OptimizeResult(status=1, fun=None, message="Iteration limit reached (test)")

    monkeypatch.setattr(quality_module, "linprog", limited)
    with pytest.raises(SolverError, match="status 1: Iteration limit"):
        gauge_lp(UP, [[0, 0, 1, 0, 0, 0]])


# --------------------------------------------------------------------------- force closure


def test_is_force_closure_raises_on_qhull_failure_instead_of_false(monkeypatch):
    rng = np.random.default_rng(0)
    half = rng.normal(size=(10, 6))
    w = np.vstack([half, -half])  # centrally symmetric and spanning: the origin is interior
    assert is_force_closure(w) is True
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _failing_qhull)  # the Qhull call
    with pytest.raises(DegenerateExampleError, match="no certified 6-D hull.*QH6154"):
        is_force_closure(w)


def test_is_force_closure_false_only_for_a_flat_set_and_raises_on_nan():
    flat = np.zeros((6, 6))
    flat[:, :5] = np.random.default_rng(1).normal(size=(6, 5))
    assert is_force_closure(flat) is False  # does not span R^6: a true "no"
    assert is_force_closure(UP) is False    # spans R^6, origin on the boundary
    bad = UP.copy()
    bad[0, 0] = np.nan
    with pytest.raises(DegenerateExampleError, match="not finite"):
        is_force_closure(bad)


# --------------------------------------------------------------------------- draw.grasp_quality


def test_grasp_quality_raises_when_the_hull_raises_not_zero(monkeypatch):
    g = builtin_example("octahedron-8-hard")
    task = gravity_task()
    q = grasp_quality(g, task)
    assert q > 0
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _failing_qhull)  # the Qhull call
    with pytest.raises(DegenerateExampleError, match="no certified"):
        grasp_quality(g, task)
    with pytest.raises(DegenerateExampleError, match="^drawn grasp 0: no certified"):
        verify_grasps([g, g], task, 0.5 * q)


# --------------------------------------------------------------------------- frozen arrays


@pytest.mark.parametrize("make", [gravity_task, rotation_task])
def test_task_points_read_only_for_gravity_and_rotation(make):
    t = make()
    assert not t.points.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        t.points[0, 0] = 5.0


def test_polytope_task_copies_then_freezes():
    mine = np.array([[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]])
    t = polytope_task(mine)
    assert mine.flags.writeable  # the caller's array is left alone
    mine[0, 0] = 7.0
    assert t.points[0, 0] == 1.0  # and the task does not move with it
    with pytest.raises(ValueError, match="read-only"):
        t.points[1, 1] = 3.0


def test_family_rho_arrays_read_only():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.5)
    arrays = [r for per_contact in fam.rho for r in per_contact]
    assert len(arrays) == 8 * 6 and any(len(r) for r in arrays)
    for r in arrays:
        assert not r.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        next(r for r in arrays if len(r))[0] = -1


# --------------------------------------------------------------------------- messages


def test_grasp_raises_input_error_on_mismatched_lengths():
    hard = ContactModel("hard", 0.5, 6)
    with pytest.raises(InputError, match=r"^grasp: .*one entry per contact, got 2 positions, "
                                         r"1 normals and 2 models"):
        Grasp(np.zeros((2, 3)), [[0, 0, 1]], (hard, hard))


def test_library_errors_name_parameters_not_cli_flags():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.5)
    obj = builtin_object("octahedron")
    with pytest.raises(InputError, match=r"^samples: expected an integer >= 1, got 0$"):
        compute_regions(fam, obj, samples=0)
    with pytest.raises(InputError, match=r"^method: expected one of"):
        compute_regions(fam, obj, method="guess")
    with pytest.raises(InputError, match=r"^at: expected one of"):
        compute_regions(fam, obj, at="edges")
    region = RegionPoints(np.zeros((1, 3)), np.array([[0.0, 0, 1]]))
    with pytest.raises(InputError, match=r"^count: expected an integer >= 1, got 0$"):
        draw_contacts([region], 0)

"""Grasp quality (Definition 5), by the hull (eq. 15) and by linear programming.

Quality is the reciprocal of the sum of contact normal forces needed for the
worst wrench of the task. It is computed on the hull of the grasp's extremes
TOGETHER WITH the zero wrench (Lemma 1), so ``Q >= 0``, and ``Q = 0`` means the
grasp cannot perform the task.

Two independent implementations:

* :func:`quality_from_hull` -- eq. 15, ``Q = min_h d_h / max(0, sigma_T(n_h))``;
* :func:`quality_lp` -- Definition 5 directly: for a polytope task,
  ``Q = 1 / max_k min { sum(alpha) : W alpha = s_k, alpha >= 0 }`` by HiGHS.

Definition 5 holds for EVERY grasp, not only for those whose wrenches span the
wrench space: :func:`assess` and :func:`quality` evaluate a lower-rank grasp in
its own span (its hull is full-dimensional there). A task that leaves the span
(any ball, or a task wrench with a component the grasp cannot apply) gets
``Q = 0``; a task inside it gets eq. 15 on the hull in the span.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from ..errors import DegenerateExampleError, InputError, SolverError
from ..tol import TOL
from .hull import Hull, hull_halfspaces, span_basis
from .task import Task


def quality_from_hull(normals: ArrayLike, offsets: ArrayLike, task: Task) -> float:
    """Eq. 15 on a hull given as half-spaces ``n_h . w <= d_h``.

    Facets the task does not push against (``sigma_T(n_h) <= 0``, within
    ``TOL.zero_offset`` of the task's size) impose no bound; ``inf`` is returned when none does (a zero task).
    """
    n = np.asarray(normals, dtype=np.float64)
    return quality_from_support(offsets, task.support(n), task.scale)


def quality_from_support(offsets: ArrayLike, sigma: ArrayLike, task_scale: float) -> float:
    """Eq. 15 from the offsets ``d_h`` and the task's support ``sigma_T(n_h)``, both shape (H,).

    :func:`quality_from_hull` with the support computed once by the caller
    (``task_scale``: :attr:`Task.scale`, the size below which a support counts as zero).
    """
    d = np.asarray(offsets, dtype=np.float64)
    s = np.asarray(sigma, dtype=np.float64)
    pushing = s > TOL.zero_offset * task_scale
    if not np.any(pushing):
        return float("inf")
    return float(np.min(np.maximum(d[pushing], 0.0) / s[pushing]))


@dataclass(frozen=True)
class QualityReport:
    """What :func:`assess` finds about one grasp.

    Attributes
    ----------
    quality : float
        ``Q`` (Definition 5), ``>= 0``; ``inf`` for a task whose wrenches are all zero.
    force_closure : bool
        Proposition 1 (never true for a grasp that does not span the wrench space).
    rank : int
        Dimension of the span of the grasp's wrenches (``D`` when it spans).
    facets : int
        Facets of the hull of the wrenches and the zero wrench, within their span.
    """

    quality: float
    force_closure: bool
    rank: int
    facets: int

    def to_dict(self) -> dict:
        """JSON form; an infinite quality (zero task) is ``null``."""
        q = self.quality if np.isfinite(self.quality) else None
        return {"quality": q, "force_closure": self.force_closure, "facets": self.facets,
                "rank": self.rank}


def _checked(wrenches: ArrayLike, task: Task) -> NDArray[np.float64]:
    w = np.asarray(wrenches, dtype=np.float64)
    if w.ndim != 2 or w.shape[0] == 0:
        raise InputError(f"wrenches: expected a non-empty (M, D) array, got shape {w.shape}")
    if w.shape[1] != task.dim:
        raise InputError(
            f"task: wrench dimension {task.dim} does not match the grasp's {w.shape[1]}"
        )
    if not np.isfinite(w).all():
        raise DegenerateExampleError(
            "the grasp's wrenches are not finite (NaN or overflow: coordinates, torque_scale "
            "or friction too large?)"
        )
    return w


def _span_hull(coords: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Half-spaces of ``conv(coords u {0})`` for coordinates of shape (M, r), r >= 1."""
    if coords.shape[1] == 1:  # an interval [min(t, 0), max(t, 0)]: Qhull needs 2-D at least
        t = coords[:, 0]
        return np.array([[1.0], [-1.0]]), np.array([max(t.max(), 0.0), max(-t.min(), 0.0)])
    return hull_halfspaces(coords)


def assess(wrenches: ArrayLike, task: Task) -> QualityReport:
    """Quality (eq. 15) and force closure of any grasp from its wrench extremes, shape (M, D).

    A grasp whose wrenches span R^D is evaluated on its hull. One that does
    not is evaluated in its span ``S`` (orthonormal basis ``B``, rank ``r``,
    the split of :func:`~exgrasp.hull.span_basis`): ``Q = 0`` when the task
    leaves ``S`` (a ball always does; a polytope task when a task wrench has a
    component orthogonal to ``S`` above ``TOL.rank`` times the task's size),
    else eq. 15 on the r-dimensional hull of ``W B^T`` for the task ``T B^T``.

    Raises
    ------
    InputError
        The task's dimension differs from the wrenches'.
    DegenerateExampleError
        Wrenches not finite, too many for a hull, or no certified hull (the
        message says which); never a silent zero.
    """
    w = _checked(wrenches, task)
    dim = w.shape[1]
    basis, missing = span_basis(w)
    rank = len(basis)
    if rank == dim:
        hull = Hull.of(w)
        q = quality_from_hull(hull.normals, hull.offsets, task)
        return QualityReport(q, hull.force_closure, dim, hull.n_facets)
    normals, offsets = (np.zeros((0, 0)), np.zeros(0)) if rank == 0 else _span_hull(w @ basis.T)
    facets = len(offsets)
    if task.kind != "polytope":  # a ball of positive radius is full-dimensional
        return QualityReport(0.0, False, rank, facets)
    assert task.points is not None
    if np.abs(task.points @ missing.T).max() > TOL.rank * task.scale:
        return QualityReport(0.0, False, rank, facets)
    if rank == 0:  # only the zero task lies in {0}
        return QualityReport(float("inf"), False, rank, facets)
    inner = Task("polytope", rank, points=task.points @ basis.T)
    return QualityReport(quality_from_hull(normals, offsets, inner), False, rank, facets)


def quality(wrenches: ArrayLike, task: Task) -> float:
    """Quality ``Q`` (Definition 5) of any grasp from its wrench extremes, shape (M, D).

    See :func:`assess` (grasps that do not span R^D are evaluated in their span).
    """
    return assess(wrenches, task).quality


def gauge_lp(wrenches: ArrayLike, targets: ArrayLike) -> NDArray[np.float64]:
    """``min { sum(alpha) : W alpha = s, alpha >= 0 }`` for each target ``s``.

    This is the gauge of ``conv(W u {0})`` at ``s``: the least total normal force
    (every extreme has unit normal force) that produces ``s``.

    Parameters
    ----------
    wrenches : array_like, shape (M, D)
    targets : array_like, shape (K, D)

    Returns
    -------
    ndarray, shape (K,)
        ``inf`` where ``s`` cannot be produced (HiGHS proves the LP infeasible).

    Raises
    ------
    SolverError
        When HiGHS stops with any other status (iteration limit, numerical
        trouble): that is no answer, not an infinite gauge.
    """
    w = np.asarray(wrenches, dtype=np.float64)
    s = np.atleast_2d(np.asarray(targets, dtype=np.float64))
    out = np.empty(len(s))
    c = np.ones(len(w))
    for k, target in enumerate(s):
        if not np.any(target):
            out[k] = 0.0
            continue
        res = linprog(c, A_eq=w.T, b_eq=target, bounds=(0, None), method="highs",
                      options={"primal_feasibility_tolerance": TOL.lp,
                               "dual_feasibility_tolerance": TOL.lp})
        if res.status == 0:
            out[k] = res.fun
        elif res.status == 2:  # proven infeasible: s is outside the cone of the wrenches
            out[k] = np.inf
        else:
            raise SolverError(
                f"gauge_lp: HiGHS failed on target {k} of {len(s)} (status {res.status}: "
                f"{' '.join(str(res.message).split())[:160]})"
            )
    return out


def quality_lp(wrenches: ArrayLike, task_points: ArrayLike) -> float:
    """Definition 5 by LP for a polytope task with vertices ``task_points`` (K, D)."""
    g = gauge_lp(wrenches, task_points)
    worst = float(np.max(g))
    if worst == 0.0:
        return float("inf")
    return 0.0 if not np.isfinite(worst) else 1.0 / worst


def is_force_closure(wrenches: ArrayLike) -> bool:
    """Proposition 1: the origin lies in the interior of the hull of ``wrenches``, shape (M, D).

    False for a set that does not span R^D (its hull is flat).

    Raises
    ------
    DegenerateExampleError
        When the wrenches are not finite, too many, or no certified hull can
        be built: the answer is unknown, so none is given.
    """
    w = np.asarray(wrenches, dtype=np.float64)
    if w.ndim != 2 or w.shape[0] == 0:
        raise InputError(f"wrenches: expected a non-empty (M, D) array, got shape {w.shape}")
    if not np.isfinite(w).all():
        raise DegenerateExampleError("the grasp's wrenches are not finite (NaN or overflow)")
    basis, _ = span_basis(w)
    if len(basis) < w.shape[1]:
        return False
    return Hull.of(w).force_closure

"""Grasp quality (Definition 5), by the hull (eq. 15) and by linear programming.

Quality is the reciprocal of the sum of contact normal forces needed for the
worst wrench of the task. It is computed on the hull of the grasp's extremes
TOGETHER WITH the zero wrench (Lemma 1), so ``Q >= 0``, and ``Q = 0`` means the
grasp cannot perform the task.

Two independent implementations:

* :func:`quality_from_hull` -- eq. 15, ``Q = min_h d_h / max(0, sigma_T(n_h))``;
* :func:`quality_lp` -- Definition 5 directly: for a polytope task,
  ``Q = 1 / max_k min { sum(alpha) : W alpha = s_k, alpha >= 0 }`` by HiGHS.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from ..errors import DegenerateExampleError
from ..tol import TOL
from .hull import Hull
from .task import Task


def quality_from_hull(normals: ArrayLike, offsets: ArrayLike, task: Task) -> float:
    """Eq. 15 on a hull given as half-spaces ``n_h . w <= d_h``.

    Facets the task does not push against (``sigma_T(n_h) <= 0``, within
    ``TOL.zero_offset`` of the task's size) impose no bound; ``inf`` is returned when none does (a zero task).
    """
    n = np.asarray(normals, dtype=np.float64)
    d = np.asarray(offsets, dtype=np.float64)
    sigma = task.support(n)
    pushing = sigma > TOL.zero_offset * task.scale
    if not np.any(pushing):
        return float("inf")
    return float(np.min(np.maximum(d[pushing], 0.0) / sigma[pushing]))


def quality(wrenches: ArrayLike, task: Task) -> float:
    """Quality of a grasp from its wrench extremes, shape (M, D), by its hull."""
    hull = Hull.of(wrenches)
    return quality_from_hull(hull.normals, hull.offsets, task)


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
        ``inf`` where ``s`` cannot be produced.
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
        out[k] = res.fun if res.status == 0 else np.inf
    return out


def quality_lp(wrenches: ArrayLike, task_points: ArrayLike) -> float:
    """Definition 5 by LP for a polytope task with vertices ``task_points`` (K, D)."""
    g = gauge_lp(wrenches, task_points)
    worst = float(np.max(g))
    if worst == 0.0:
        return float("inf")
    return 0.0 if not np.isfinite(worst) else 1.0 / worst


def is_force_closure(wrenches: ArrayLike) -> bool:
    """Proposition 1: the origin lies in the interior of the hull of ``wrenches``."""
    try:
        hull = Hull.of(wrenches)
    except DegenerateExampleError:  # a set that does not span R^D is not force-closure
        return False
    return hull.force_closure

"""The reported ``Q(C)`` of a hand grasp as one linear program (Definition 5).

For a polytope task with vertices ``t_k`` (K, D), ``Q = max s`` such that every
``s t_k`` lies in ``conv(W u {0})``, i.e. ``s t_k = W^T a_k`` with ``a_k >= 0`` and
``sum(a_k) <= 1`` for every ``k``. All ``K`` vertices share ``s``, so this is one LP
with ``K M + 1`` unknowns (``M`` wrench extremes), solved by HiGHS in a few
milliseconds, where the 6-D hull of a hand grasp's many contacts takes tens
(Allegro on the mug: about 60 ms against 5 ms CPU). It is the same number as
``exgrasp.core.quality.quality`` (eq. 15 on the hull) and as
``exgrasp.core.quality.quality_lp`` (one gauge LP per task vertex), up to the LP's
tolerance; it is only *reported*: the certificate ``Q(C) >= beta Q(G)`` rests on
the membership test (:mod:`exgrasp.hands.certify`), never on this number.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from ..errors import InputError, SolverError
from .upstream import TOL

FIRST_TRY = ("highs-ds", False)
"""HiGHS's dual simplex without presolve: on the benchmark's Allegro grasps of the mug (48-78
extremes, 4 task vertices) 3.5 ms a solve against 6.2 ms for ``method="highs"`` with presolve,
the same optimum to the last bit; presolve only pays on large LPs. When it stops without an
optimum, the LP is solved again with ``method="highs"`` and presolve."""


def quality_block_lp(wrenches: ArrayLike, task_points: ArrayLike) -> float:
    """``Q`` (Definition 5) of wrench extremes ``wrenches`` (M, D) for the polytope task
    with vertices ``task_points`` (K, D), by one LP (see the module docstring).

    Returns ``inf`` for a task whose vertices are all zero, ``0.0`` when some task vertex
    leaves the cone of the wrenches.

    Raises
    ------
    InputError
        Shapes that do not match.
    SolverError
        HiGHS stops with no answer (iteration limit, numerical trouble).
    """
    w = np.asarray(wrenches, dtype=np.float64)
    t = np.atleast_2d(np.asarray(task_points, dtype=np.float64))
    if w.ndim != 2 or len(w) == 0 or t.ndim != 2 or t.shape[1] != w.shape[1]:
        raise InputError(f"quality_block_lp: wrenches {w.shape} and task_points {t.shape} do not "
                         "match: expected (M, D) and (K, D)")
    if not np.any(t):
        return float("inf")
    k, dim = t.shape
    m = len(w)
    # unknowns [a_1 .. a_K, s]: W^T a_k - s t_k = 0, sum(a_k) <= 1
    a_eq = np.zeros((k * dim, k * m + 1))  # dense: a few tens of rows, building sparse costs more
    a_ub = np.zeros((k, k * m + 1))
    for i in range(k):
        a_eq[i * dim : (i + 1) * dim, i * m : (i + 1) * m] = w.T
        a_ub[i, i * m : (i + 1) * m] = 1.0
    a_eq[:, -1] = -t.reshape(-1)
    cost = np.zeros(k * m + 1)
    cost[-1] = -1.0
    tolerances = {"primal_feasibility_tolerance": TOL.lp, "dual_feasibility_tolerance": TOL.lp}
    for method, presolve in FIRST_TRY, ("highs", True):  # the plain call if the fast one fails
        res = linprog(cost, A_ub=a_ub, b_ub=np.ones(k), A_eq=a_eq, b_eq=np.zeros(k * dim),
                      bounds=(0, None), method=method, options={**tolerances, "presolve": presolve})
        if res.status == 0:
            return max(0.0, float(-res.fun))
    raise SolverError(f"quality_block_lp: HiGHS failed on {m} wrenches and {k} task vertices "
                      f"(status {res.status}: {' '.join(str(res.message).split())[:160]})")

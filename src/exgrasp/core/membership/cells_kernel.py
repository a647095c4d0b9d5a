"""A compiled loop (numba) for the corner certificates of whole planar cells.

:func:`~exgrasp.core.membership.decide.decide_cells` in numpy computes every
product ``n_h . Y_j(x_k)`` of every cell (all ``R`` facets x ``L`` extremes x
``K`` corners) before it reduces them. The loop here decides a cell with the
same two certificates, stopping early:

* a group ``g`` is certified when one extreme ``j`` has ``n_h . Y_j(x_k) - b_h
  >= high`` for every facet ``h`` of the group at every corner ``k`` (the loop
  stops at the first facet and corner that fail; the extreme that certified the
  group last is tried first);
* otherwise the group may be certified by interpolating the corners' own best
  ``alpha_k`` (each from a small dense simplex on that corner's game): every
  coefficient ``Q_km`` of the quadratic form in the barycentric coordinates must
  reach ``high`` (docs/projection.md; the same certificate as the numpy
  ``decide._interpolated``, re-evaluated from the margins, so the simplex only
  proposes the ``alpha_k``);
* the cell is accepted when every group is certified, and otherwise rejected when
  one facet has ``max_{j, k} n_h . Y_j(x_k) - b_h < low``.

What none of these decides is left to the numpy path (its games on all corners'
constraints together), which the caller runs on those cells only. A cell accepted
here is not one the numpy path could reject: every facet belongs to a group, and
each certificate gives it a margin ``>= high > low`` at every corner.

Products are summed in component order without ``fastmath``, so they differ from
the BLAS products of the numpy path by the rounding of one 6-term dot product;
the certificates carry ``margin`` (a multiple of the rounding error) on purpose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ...tol import TOL
from .kernel import compiled, game_simplex

CELL_PIVOTS = 60
"""Pivots of a corner's game before its ``alpha`` is taken as it stands (speed only)."""
_PIVOT_TOL = TOL.kernel_pivot
"""Reduced-cost and pivot tolerance of the corner games, on the shifted matrix scaled to 1
(a module constant: numba freezes globals). It only steers which ``alpha`` is proposed; the
certificate is re-evaluated exactly."""


def _cells_py(y, normals, bounds, starts, ends, low, high, hint, max_pivots, status, need):  # noqa: PLR0912, PLR0915
    """The loop (plain Python source; compiled by numba in :func:`certify_cells`).

    ``y`` (C, K, L, D); ``normals`` (R, D) and ``bounds`` (R,) ordered group
    after group (rows ``starts[g]:ends[g]``). Writes ``status`` (C,) and
    ``need`` (C, G).
    """
    n_cells, n_corners, big_l, dim = y.shape
    n_groups = len(starts)
    n_rows = len(bounds)
    r_max = 0
    for g in range(n_groups):
        r_max = max(r_max, ends[g] - starts[g])
    p = np.empty((n_corners, big_l, r_max))  # margins of one group, n_h . Y_j(x_k) - b_h
    alphas = np.empty((n_corners, big_l))
    alpha = np.empty(big_l)
    tab = np.empty((big_l, r_max + big_l))
    rhs = np.empty(big_l)
    obj = np.empty(r_max + big_l)
    game = np.empty((big_l, max(r_max, 1)))
    basis = np.empty(big_l, dtype=np.int64)
    for c in range(n_cells):
        all_ok = True
        for g in range(n_groups):
            ok_g = False
            for t in range(big_l):
                j = (hint[g] + t) % big_l
                good = True
                for h in range(starts[g], ends[g]):
                    for k in range(n_corners):
                        s = 0.0
                        for d in range(dim):
                            s += normals[h, d] * y[c, k, j, d]
                        if s - bounds[h] < high:
                            good = False
                            break
                    if not good:
                        break
                if good:
                    ok_g = True
                    hint[g] = j
                    break
            if not ok_g:
                ok_g = _interp(y, c, normals, bounds, starts[g], ends[g], high, max_pivots,
                               p, alphas, alpha, tab, rhs, obj, game, basis)
            if not ok_g:
                need[c, g] = True
                all_ok = False
        if all_ok:
            status[c] = 1
            continue
        for h in range(n_rows):
            meets = False  # some extreme at some corner reaches low: h cannot reject
            for k in range(n_corners):
                for j in range(big_l):
                    s = 0.0
                    for d in range(dim):
                        s += normals[h, d] * y[c, k, j, d]
                    if not s - bounds[h] < low:
                        meets = True
                        break
                if meets:
                    break
            if not meets:
                status[c] = -1
                break


def _interpolated_py(y, c, normals, bounds, h0, h1, high, max_pivots, p, alphas, alpha, tab, rhs,  # noqa: PLR0913
                  obj, game, basis):
    """The interpolated certificate of cell ``c`` for the group of rows ``h0:h1``.

    Each corner ``k`` gets the ``alpha_k`` of its own game (``max_alpha min_h
    alpha . (p[k, :, h] - high)``, :func:`~exgrasp.core.membership.kernel.game_simplex`
    to optimality, ``alpha`` its simplex multipliers); the certificate is that every
    ``Q_km = (alpha_m . p[k, :, h] + alpha_k . p[m, :, h]) / 2 >= high``, evaluated
    afresh (see ``decide._interpolated``: then ``alpha(x) = sum_k t_k alpha_k``
    reaches ``high`` at every point ``x = sum_k t_k x_k`` of the cell). The simplex
    only proposes the ``alpha_k``, so its tolerances cannot make a wrong certificate.
    """
    n_corners, big_l, dim = y.shape[1], y.shape[2], y.shape[3]
    r = h1 - h0
    for k in range(n_corners):
        for j in range(big_l):
            for i in range(r):
                s = 0.0
                for d in range(dim):
                    s += normals[h0 + i, d] * y[c, k, j, d]
                p[k, j, i] = s - bounds[h0 + i]
    for k in range(n_corners):
        for j in range(big_l):
            for i in range(r):
                game[j, i] = p[k, j, i] - high
        _game(game, r, tab, rhs, obj, basis, alpha, max_pivots, _PIVOT_TOL, False)
        total = 0.0
        for j in range(big_l):
            alpha[j] = max(obj[r + j], 0.0)
            total += alpha[j]
        for j in range(big_l):
            alphas[k, j] = alpha[j] / total if total > 0.0 else 1.0 / big_l
    for i in range(r):
        for k in range(n_corners):
            for m in range(k, n_corners):
                a_km = 0.0
                a_mk = 0.0
                for j in range(big_l):
                    a_km += alphas[m, j] * p[k, j, i]
                    a_mk += alphas[k, j] * p[m, j, i]
                if 0.5 * (a_km + a_mk) < high:
                    return False
    return True



_interp = _interpolated_py
"""What ``_cells_py`` calls: the plain function, or once compiled its numba dispatcher
(numba resolves this global when it compiles ``_cells_py``)."""


_game = game_simplex
"""What ``_interpolated_py`` calls: the plain function, or once compiled its dispatcher."""


def _cells_loop():  # noqa: ANN202
    """``_cells_py`` compiled, after the ``_interpolated_py`` and the game simplex it calls."""
    global _interp, _game  # noqa: PLW0603
    _game = compiled(game_simplex)
    _interp = compiled(_interpolated_py)
    return compiled(_cells_py)


def certify_cells(
    corner_wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    low: float,
    high: float,
    hint: NDArray[np.int64],
    max_pivots: int = CELL_PIVOTS,
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Vertex, interpolated and reject certificates of planar cells from their corners, compiled.

    Parameters
    ----------
    corner_wrenches : ndarray, shape (C, K, L, D)
        ``Y`` at the ``K`` corners of each of ``C`` cells.
    normals : ndarray, shape (R, D)
        Every group's facets, one group after another (unit, outward).
    bounds : ndarray, shape (R,)
        Their bounds ``b_h`` (without threshold or margin).
    starts, ends : ndarray of int, shape (G,)
        Rows ``starts[g]:ends[g]`` form group ``g``.
    low, high : float
        A facet with ``max_{j,k} n_h . Y_j(x_k) - b_h < low`` rejects; an extreme
        with every margin ``>= high`` certifies a group.
    hint : ndarray of int, shape (G,)
        Extreme tried first per group; updated in place (speed only).
    max_pivots : int
        Pivots per corner game of the interpolated certificate (speed only).

    Returns
    -------
    status : ndarray of int8, shape (C,)
        1 accepted, -1 rejected, 0 undecided.
    need : ndarray of bool, shape (C, G)
        For the undecided, the groups neither certificate certifies.
    """
    y = np.ascontiguousarray(corner_wrenches, dtype=np.float64)
    status = np.zeros(y.shape[0], dtype=np.int8)
    need = np.zeros((y.shape[0], len(starts)), dtype=np.bool_)
    _cells_loop()(y, np.ascontiguousarray(normals, dtype=np.float64),
                  np.ascontiguousarray(bounds, dtype=np.float64),
                  np.ascontiguousarray(starts, dtype=np.int64),
                  np.ascontiguousarray(ends, dtype=np.int64), float(low), float(high),
                  hint, int(max_pivots), status, need)
    return status, need


def _rejected_py(w, starts, normals, bounds, low, out):
    """The loop of :func:`rejected_whole` (plain Python source; compiled by numba)."""
    n_points, big_l, dim = w.shape
    for c in range(len(starts)):
        stop = starts[c + 1] if c + 1 < len(starts) else n_points
        for h in range(len(bounds)):
            meets = False  # some extreme at some corner reaches low: h does not reject
            for q in range(starts[c], stop):
                for j in range(big_l):
                    s = 0.0
                    for d in range(dim):
                        s += normals[h, d] * w[q, j, d]
                    if not s - bounds[h] < low:
                        meets = True
                        break
                if meets:
                    break
            if not meets:
                out[c] = True
                break


def rejected_whole(
    corner_wrenches: NDArray[np.float64],
    starts: NDArray[np.int64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    low: float,
) -> NDArray[np.bool_]:
    """Cells that one facet rejects at every corner, compiled (an exact reject of a convex cell).

    Parameters
    ----------
    corner_wrenches : ndarray, shape (P, L, D)
        ``Y`` at the corners of all cells, cell after cell.
    starts : ndarray of int, shape (C,)
        Cell ``c`` has corners ``starts[c]:starts[c + 1]`` (the last up to ``P``).
    normals : ndarray, shape (U, D)
    bounds : ndarray, shape (U,)
        ``b_h``.
    low : float
        Facet ``h`` rejects when ``n_h . Y_j(x) - b_h < low`` for every extreme
        ``j`` at every corner ``x``.

    Returns
    -------
    ndarray of bool, shape (C,)
    """
    out = np.zeros(len(starts), dtype=np.bool_)
    compiled(_rejected_py)(np.ascontiguousarray(corner_wrenches, dtype=np.float64),
                           np.ascontiguousarray(starts, dtype=np.int64),
                           np.ascontiguousarray(normals, dtype=np.float64),
                           np.ascontiguousarray(bounds, dtype=np.float64), float(low), out)
    return out

"""A compiled loop (numba) for the corner certificates of whole planar cells.

:func:`~exgrasp.core.membership.decide.decide_cells` in numpy computes every
product ``n_h . Y_j(x_k)`` of every cell (all ``R`` facets x ``L`` extremes x
``K`` corners) before it reduces them. The loop here decides a cell with the
same two certificates, stopping early:

* a group ``g`` is certified when one extreme ``j`` has ``n_h . Y_j(x_k) - b_h
  >= high`` for every facet ``h`` of the group at every corner ``k`` (the loop
  stops at the first facet and corner that fail; the extreme that certified the
  group last is tried first); the cell is accepted when every group is;
* otherwise the cell is rejected when one facet has ``max_{j, k} n_h . Y_j(x_k)
  - b_h < low``.

What neither decides (a group no single extreme certifies, in a cell no facet
rejects) is left to the games of the numpy path, which the caller runs on those
cells only. A cell accepted here is not one the numpy path could reject: every
facet belongs to a group, and at the certifying extreme its margin is ``>= high >
low`` at every corner.

Products are summed in component order without ``fastmath``, so they differ from
the BLAS products of the numpy path by the rounding of one 6-term dot product;
the certificates carry ``margin`` (a multiple of the rounding error) on purpose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .kernel import compiled


def _cells_py(y, normals, bounds, starts, ends, low, high, hint, status, need):  # noqa: PLR0912
    """The loop (plain Python source; compiled by numba in :func:`certify_cells`).

    ``y`` (C, K, L, D); ``normals`` (R, D) and ``bounds`` (R,) ordered group
    after group (rows ``starts[g]:ends[g]``). Writes ``status`` (C,) and
    ``need`` (C, G).
    """
    n_cells, n_corners, big_l, dim = y.shape
    n_groups = len(starts)
    n_rows = len(bounds)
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
                need[c, g] = True
                all_ok = False
        if all_ok:
            status[c] = 1
            continue
        for h in range(n_rows):
            best = -np.inf
            for k in range(n_corners):
                for j in range(big_l):
                    s = 0.0
                    for d in range(dim):
                        s += normals[h, d] * y[c, k, j, d]
                    if s > best:
                        best = s
            if best - bounds[h] < low:
                status[c] = -1
                break


def certify_cells(
    corner_wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    low: float,
    high: float,
    hint: NDArray[np.int64],
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Vertex and reject certificates of planar cells from their corners, compiled.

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

    Returns
    -------
    status : ndarray of int8, shape (C,)
        1 accepted, -1 rejected, 0 undecided.
    need : ndarray of bool, shape (C, G)
        For the undecided, the groups no single extreme certifies.
    """
    y = np.ascontiguousarray(corner_wrenches, dtype=np.float64)
    status = np.zeros(y.shape[0], dtype=np.int8)
    need = np.zeros((y.shape[0], len(starts)), dtype=np.bool_)
    compiled(_cells_py)(y, np.ascontiguousarray(normals, dtype=np.float64),
                        np.ascontiguousarray(bounds, dtype=np.float64),
                        np.ascontiguousarray(starts, dtype=np.int64),
                        np.ascontiguousarray(ends, dtype=np.int64), float(low), float(high),
                        hint, status, need)
    return status, need

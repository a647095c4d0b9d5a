"""The hull's certification loops compiled (numba): merge graph, vertex checks, incidence.

:func:`exgrasp.core.hull.hull_facets` merges Qhull's simplices into facets, checks
every combinatorial vertex against its merged facet and bounds the drift of Qhull's
own facets; :class:`~exgrasp.core.hull.Hull` then reads the incidence sets off the
product ``p @ normals.T``. In numpy that is some sixty passes over arrays of a few
thousand entries (2,304 simplices, a 50 x 1,958 product on the octahedron example),
each a few microseconds of dispatch. The loops here do the integer and elementwise
parts in one pass each. Every floating-point number that ends up in a result (the
merge test's sums of squares, the group sums, the unit normals, the product, the
offsets) is still computed by numpy, by the same calls; the loops only make
elementwise differences and comparisons (the same IEEE operations as numpy's, so
the same decisions), integer bookkeeping, and one bound whose only use is to decide
whether the exact drift check is needed (see :func:`vertex_checks`).

numba is optional (the ``fast`` extra): :func:`hull_compiled` says whether these
loops run (numba installed and the membership kernel on, ``EXGRASP_KERNEL`` not
``numpy``); otherwise :mod:`exgrasp.core.hull` runs its numpy path, with the same
results (``tests/core/test_hull_kernel.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .membership.kernel import HAVE_NUMBA, compiled_loop, kernel_enabled


def hull_compiled() -> bool:
    """Whether :mod:`exgrasp.core.hull` certifies with these compiled loops."""
    return HAVE_NUMBA and kernel_enabled()


def _jit(py_function):  # noqa: ANN001, ANN202
    return compiled_loop(py_function, "hull certification")


def _ridge_pairs_py(off, nb, tol2, f_out, g_out):  # noqa: ANN001, ANN202
    """Ridges ``(f, nb[f, k])`` with ``nb[f, k] > f`` whose offsets' squared difference is
    at most ``tol2``, by ``f`` then ``k``, into ``f_out``, ``g_out``; returns their number."""
    n = 0
    for f in range(nb.shape[0]):
        of = off[f]
        for k in range(nb.shape[1]):
            g = nb[f, k]
            d = off[g] - of
            # written always, kept when it passes: no branch to mispredict
            f_out[n] = f
            g_out[n] = g
            n += (g > f) & (d * d <= tol2)
    return n


def _groups_py(f, g, parent, labels, first, merged, order, starts):  # noqa: ANN001, ANN202
    """Connected components of the graph with edges ``(f[e], g[e])`` on ``len(parent)`` nodes.

    Union by the smaller root, so every root is its component's smallest node. Fills
    ``labels`` (numbered by smallest node, ascending), ``first`` (each component's smallest
    node), ``merged`` (the nodes of components of more than one); ``order`` gets the merged
    nodes sorted by label, ascending within a label, and ``starts`` where each label's run
    begins in it. Returns ``(groups, merged nodes, runs)``.
    """
    m = parent.shape[0]
    for i in range(m):
        parent[i] = i
    for e in range(f.shape[0]):
        a = f[e]
        while parent[a] != a:
            parent[a] = parent[parent[a]]  # path halving
            a = parent[a]
        b = g[e]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    for e in range(f.shape[0]):
        merged[f[e]] = True
        merged[g[e]] = True
    count = 0
    for i in range(m):
        r = parent[i]  # parent[i] <= i, and parent[parent[i]] is final already: its root
        if r != i:
            r = parent[r]
            parent[i] = r
        if r == i:
            labels[i] = count
            first[i] = True
            count += 1
        else:
            labels[i] = labels[r]  # r < i: already numbered
            first[i] = False
    # merged nodes by label (a counting sort, stable): a label's size, then its run
    size = np.zeros(count, dtype=np.int64)
    n_merged = 0
    for i in range(m):
        if merged[i]:
            size[labels[i]] += 1
            n_merged += 1
    runs = 0
    at = 0
    for c in range(count):
        if size[c]:
            starts[runs] = at
            runs += 1
            s = size[c]
            size[c] = at  # from here on: the next free place of label c
            at += s
    for i in range(m):
        if merged[i]:
            c = labels[i]
            order[size[c]] = i
            size[c] += 1
    return count, n_merged, runs


def _vertex_checks_py(prod, offsets, labels, simplices, eq, normals, scale, radius,  # noqa: ANN001, ANN202, PLR0913
                      origin, check_drift, at_origin):
    """The least vertex gap ``min prod[v, l] - offsets[l]`` (v a vertex of simplex f, l its
    label) and the drift bound's largest value (0 without ``check_drift``; NaN when any
    term is NaN); marks ``at_origin[l]`` for the labels with ``origin`` as a vertex."""
    dim = simplices.shape[1]
    least = np.inf
    bound = 0.0
    nan = False
    for f in range(simplices.shape[0]):
        lab = labels[f]
        off = offsets[lab]
        for k in range(dim):
            v = simplices[f, k]
            gap = prod[v, lab] - off
            if gap < least:
                least = gap
            elif gap != gap:
                nan = True
            if v == origin:
                at_origin[lab] = True
        if check_drift:
            s = 0.0
            for d in range(dim):
                t = eq[f, d] - normals[lab, d]
                s += t * t
            b = abs(off / scale + eq[f, dim]) + math.sqrt(s) * radius
            if b > bound:
                bound = b
            elif b != b:
                nan = True
    if nan:
        return np.nan, np.nan
    return least, bound


def _incidence_py(prod, d, threshold, rows, cols, bounds):  # noqa: ANN001, ANN202
    """For each of the first ``rows`` rows ``i`` of ``prod``, the columns ``h`` with
    ``prod[i, h] - d[h] >= threshold`` (ascending) into ``cols``; row ``i``'s run is
    ``cols[bounds[i]:bounds[i + 1]]``. Returns the number of entries."""
    n = 0
    h_count = d.shape[0]
    for i in range(rows):
        bounds[i] = n
        for h in range(h_count):
            cols[n] = h  # written always, kept when it passes: no branch to mispredict
            n += prod[i, h] - d[h] >= threshold
    bounds[rows] = n
    return n


def ridge_pairs(offsets: NDArray[np.float64], neighbors: NDArray[np.integer], tol2: float
                ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The ridges ``(f, g)``, ``g > f``, of Qhull's neighbour table (F, D) whose facets'
    offsets (F,) differ by at most ``sqrt(tol2)`` (squared difference ``<= tol2``), ordered
    by ``f`` then by the ridge's column; int64 arrays (P,)."""
    off = np.ascontiguousarray(offsets, dtype=np.float64)
    nb = np.ascontiguousarray(neighbors)
    f = np.empty(nb.size + 1, dtype=np.int64)
    g = np.empty(nb.size + 1, dtype=np.int64)
    n = _jit(_ridge_pairs_py)(off, nb, float(tol2), f, g)
    return f[:n], g[:n]


def facet_groups(f: NDArray[np.int64], g: NDArray[np.int64], m: int) -> tuple[
        NDArray[np.int64], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.int64],
        NDArray[np.int64]]:
    """Components of the graph on ``0 .. m - 1`` with edges ``(f[e], g[e])``.

    Returns
    -------
    labels : ndarray of int, shape (m,)
        Numbered by each component's smallest node, ascending.
    first, merged : ndarray of bool, shape (m,)
        Each component's smallest node; the nodes of components of more than one.
    order : ndarray of int, shape (K,)
        The merged nodes sorted by label (stable).
    starts : ndarray of int, shape (R,)
        Where each label's run begins in ``order``.
    """
    parent = np.empty(m, dtype=np.int64)
    labels = np.empty(m, dtype=np.int64)
    first = np.empty(m, dtype=bool)
    merged = np.zeros(m, dtype=bool)
    order = np.empty(m, dtype=np.int64)
    starts = np.empty(m, dtype=np.int64)
    _, k, r = _jit(_groups_py)(np.ascontiguousarray(f, dtype=np.int64),
                               np.ascontiguousarray(g, dtype=np.int64), parent, labels, first,
                               merged, order, starts)
    return labels, first, merged, order[:k], starts[:r]


def vertex_checks(prod: NDArray[np.float64], offsets: NDArray[np.float64],
                  labels: NDArray[np.int64], simplices: NDArray[np.integer],
                  equations: NDArray[np.float64], normals: NDArray[np.float64], scale: float,
                  radius: float, origin: int | None, check_drift: bool
                  ) -> tuple[float, float, NDArray[np.bool_]]:
    """What the certification checks of the merged facets, in one pass over the simplices.

    Parameters
    ----------
    prod : ndarray, shape (M, G)
        ``p_i . n_g`` for every point and merged facet.
    offsets : ndarray, shape (G,)
        The merged facets' supports (column maxima of ``prod``).
    labels : ndarray of int, shape (F,)
        Each simplex's merged facet.
    simplices : ndarray of int, shape (F, D)
    equations : ndarray, shape (F, D + 1)
        Qhull's ``[n_f, b_f]`` (for the points divided by ``scale``).
    normals : ndarray, shape (G, D)
    scale, radius : float
        The points' scale and ``max_i |p_i| / scale``.
    origin : int or None
        The row of the origin among the points.
    check_drift : bool

    Returns
    -------
    least : float
        ``min prod[v, l_f] - offsets[l_f]`` over every simplex f and vertex v of it
        (NaN when any is NaN).
    bound : float
        With ``check_drift``, the largest ``|offsets[l_f] / scale + b_f| + |n_f -
        normals[l_f]| radius``, a bound on the drift of Qhull's facet f (0 without; NaN
        when any term is NaN). Its sum of squares runs in another order than numpy's
        ``einsum``, so it may differ from the numpy path's bound by rounding; it only
        decides whether the exact drift is computed, whose test decides either way.
    at_origin : ndarray of bool, shape (G,)
        The merged facets with ``origin`` as a vertex.
    """
    at_origin = np.zeros(prod.shape[1], dtype=bool)
    least, bound = _jit(_vertex_checks_py)(
        prod, offsets, np.ascontiguousarray(labels, dtype=np.int64),
        np.ascontiguousarray(simplices), np.ascontiguousarray(equations, dtype=np.float64),
        np.ascontiguousarray(normals, dtype=np.float64), float(scale), float(radius),
        -1 if origin is None else int(origin), bool(check_drift), at_origin)
    return float(least), float(bound), at_origin


def incidence_runs(prod: NDArray[np.float64], offsets: NDArray[np.float64], threshold: float
                   ) -> tuple[NDArray[np.int64], list[int]]:
    """The columns ``h`` with ``prod[i, h] - offsets[h] >= threshold``, row by row.

    Parameters
    ----------
    prod : ndarray, shape (M, H)
        Not modified.
    offsets : ndarray, shape (H,)
    threshold : float

    Returns
    -------
    cols : ndarray of int, shape (K,)
        By row, ascending within each.
    bounds : list of int, length M + 1
        Row ``i``'s columns are ``cols[bounds[i]:bounds[i + 1]]``.
    """
    p = np.ascontiguousarray(prod, dtype=np.float64)
    d = np.ascontiguousarray(offsets, dtype=np.float64)
    m = len(p)
    cols = np.empty(m * len(d) + 1, dtype=np.int64)  # + 1: the last write may be dropped
    bounds = np.empty(m + 1, dtype=np.int64)
    n = _jit(_incidence_py)(p, d, float(threshold), m, cols, bounds)
    return cols[:n].copy(), bounds.tolist()

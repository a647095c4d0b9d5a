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


def _merge_py(eq, nb, tol2, lo, hi, parent, labels, first, merged, order, summed):  # noqa: ANN001, ANN202, PLR0913
    """The merge of :func:`exgrasp.core.hull._facet_groups` and the sums of
    :func:`exgrasp.core.hull._group_sums`.

    Ridges ``(f, g = nb[f, k])``, ``g > f``, whose offsets' squared difference is at most
    ``tol2`` are compared in full: the sum ``s`` of the squared differences of the rows
    ``eq[f] - eq[g]`` (the same differences and squares as numpy's; the sum in another
    order than ``einsum``'s, so it is trusted only away from ``tol2``): ``s <= lo``
    merges, ``s > hi`` does not, anything between stops the loop (returns -1; the caller
    then runs the numpy path). Components by union with the smaller root (each root is
    its component's smallest node, path halving keeps ``parent[i] <= i``), then numbered
    by smallest node into ``labels``; ``first`` marks each component's smallest node,
    ``merged`` the nodes of components of more than one (``order`` is scratch). Then
    ``summed[c]``, the sum of the rows ``eq[i, :-1]`` of group ``c``, as
    ``np.add.reduceat`` makes it over the group's rows in ascending order: the first row
    plus numpy's pairwise sum of the others (tested against it). Returns the number of
    groups.
    """
    m = nb.shape[0]
    width = eq.shape[1]
    last = width - 1
    off = labels  # the offsets, contiguous (one cache line holds 8), until labels are made
    off_f = off.view(np.float64)
    for i in range(m):
        parent[i] = i
        merged[i] = False
        off_f[i] = eq[i, last]
    near = np.empty(nb.shape[1], dtype=np.int64)
    for f in range(m):
        of = off_f[f]
        # the candidates of row f by arithmetic, not by a branch: half the ridges have
        # g < f in no pattern, so a branch on that mispredicts half the time (in a build;
        # a loop timing this on one hull learns the pattern and hides it), and LLVM turns
        # a branch on "a & b" back into two branches
        c = 0
        for k in range(nb.shape[1]):
            g = nb[f, k]
            d = off_f[g] - of
            near[c] = g
            c += (g > f) & (d * d <= tol2)
        for j in range(c):
            g = near[j]
            s = 0.0
            for e in range(width):
                t = eq[f, e] - eq[g, e]
                s += t * t
            if s > hi or s != s:
                continue
            if s > lo:
                return -1
            merged[f] = True
            merged[g] = True
            a = f
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            b = g
            while parent[b] != b:
                parent[b] = parent[parent[b]]
                b = parent[b]
            if a < b:
                parent[b] = a
            elif b < a:
                parent[a] = b
    count = 0
    for i in range(m):  # without branches: which way they go follows no pattern
        r = parent[parent[i]]  # parent[i] <= i, and parent[parent[i]] is final: the root
        parent[i] = r
        root = r == i
        lab = labels[r]  # r < i: already numbered (r == i: not yet, and not used)
        labels[i] = count if root else lab
        first[i] = root
        count += root
    # merged nodes by label (a counting sort, stable): each label's size, then its run
    size = np.zeros(count + 1, dtype=np.int64)
    for i in range(m):
        size[labels[i] + 1] += merged[i]
    for c in range(count):
        size[c + 1] += size[c]  # size[c]: where label c's run begins
    dim = width - 1
    for i in range(m):  # no branch on merged[i] (no pattern either)
        c = labels[i]
        # kept when i is merged (size[c] then moves on, to the end of c's run: the next
        # label's beginning); else the slot is one a node of a later label fills later
        # (its nodes are all above i, the first node of c), or the one past the merged
        order[size[c]] = i
        size[c] += merged[i]
        for d in range(dim):  # every row: a group of one keeps its own, the sums below
            summed[c, d] = eq[i, d]  # replace those of the others
    # numpy's pairwise sum (pairwise_sum in its loops_utils) of the rows after a group's
    # first, column by column: at most _PAIRWISE_BLOCK terms as one block (below 8 one
    # running sum from -0.0, else eight running sums combined as a tree, then the
    # remainder); more are split in two (the first part a multiple of 8, about half) and
    # the parts' sums added, the recursion made here with a stack of (begin, terms, stage)
    frame_begin = np.empty(64, dtype=np.int64)
    frame_n = np.empty(64, dtype=np.int64)
    frame_stage = np.empty(64, dtype=np.int64)
    frame_left = np.empty(64)
    begin = 0
    for c in range(count):
        end = size[c]
        if end - begin > 1:
            head = order[begin]
            for d in range(dim):
                top = 0
                frame_begin[0] = begin + 1
                frame_n[0] = end - begin - 1
                frame_stage[0] = 0
                ret = 0.0
                while top >= 0:
                    b = frame_begin[top]
                    n = frame_n[top]
                    if n <= _PAIRWISE_BLOCK:
                        if n < 8:
                            res = -0.0
                            for k in range(b, b + n):
                                res += eq[order[k], d]
                        else:
                            r0 = eq[order[b], d]
                            r1 = eq[order[b + 1], d]
                            r2 = eq[order[b + 2], d]
                            r3 = eq[order[b + 3], d]
                            r4 = eq[order[b + 4], d]
                            r5 = eq[order[b + 5], d]
                            r6 = eq[order[b + 6], d]
                            r7 = eq[order[b + 7], d]
                            i = 8
                            while i < n - n % 8:
                                r0 += eq[order[b + i], d]
                                r1 += eq[order[b + i + 1], d]
                                r2 += eq[order[b + i + 2], d]
                                r3 += eq[order[b + i + 3], d]
                                r4 += eq[order[b + i + 4], d]
                                r5 += eq[order[b + i + 5], d]
                                r6 += eq[order[b + i + 6], d]
                                r7 += eq[order[b + i + 7], d]
                                i += 8
                            res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
                            while i < n:
                                res += eq[order[b + i], d]
                                i += 1
                        ret = res
                        top -= 1
                        continue
                    half = n // 2
                    half -= half % 8
                    stage = frame_stage[top]
                    if stage == 2:  # both halves summed: the left one, plus the right one
                        ret = frame_left[top] + ret
                        top -= 1
                        continue
                    if stage == 1:  # the left half's sum came back: now the right half
                        frame_left[top] = ret
                        b += half
                        n -= half
                    else:
                        n = half
                    frame_stage[top] = stage + 1
                    top += 1
                    frame_begin[top] = b
                    frame_n[top] = n
                    frame_stage[top] = 0
                summed[c, d] = eq[head, d] + ret  # reduceat: the first row, plus the rest
        begin = end
    return count


_PAIRWISE_BLOCK = 128
"""numpy's ``PW_BLOCKSIZE``: the longest sum its pairwise summation makes without recursing."""


def _certify_py(prod, offsets, labels, simplices, eq, normals, p, scale, origin,  # noqa: ANN001, ANN202, C901, PLR0912, PLR0913
                check_drift, at_origin, half_tol, finish, zero, threshold, rows, cols, bounds,
                mask, place, count):
    """The vertex checks of the merged facets, then (``finish``, when they pass) the final
    offsets and the incidence sets.

    First the least vertex gap ``min prod[v, l] - offsets[l]`` (v a vertex of simplex f, l
    its label) and the drift bound's largest value (0 without ``check_drift``; both NaN
    when any term is NaN); ``at_origin[l]`` marks the labels with ``origin`` as a vertex.
    With ``finish``, a bound within ``half_tol`` (or no drift check) and a least gap of
    ``-half_tol * scale`` or more (the decisions of ``hull._certified_facets``): the
    offsets of ``at_origin`` and those at or below ``zero`` become ``+0.0``, then, for each
    of the first ``rows`` rows ``i`` of ``prod``, the columns ``h`` with ``prod[i, h] -
    offsets[h] >= threshold`` (ascending) go into ``cols``, row ``i``'s run being
    ``cols[bounds[i]:bounds[i + 1]]``: the tests into the bytes of ``mask`` (0 or 1; a loop
    numba vectorises), then eight bytes at a time, gathered into one byte ``b`` by a
    multiplication, whose set bits' places ``place[b]`` (``count[b]`` of them) are
    written whole (eight entries, the unused ones overwritten next) without a branch.
    Returns ``(least, bound, entries)``, ``entries`` -1 when not finished.
    """
    dim = simplices.shape[1]
    radius = 0.0
    if check_drift:
        for i in range(p.shape[0]):
            r = 0.0
            for d in range(p.shape[1]):
                r += p[i, d] * p[i, d]
            if r > radius:
                radius = r
        radius = math.sqrt(radius) / scale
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
        return np.nan, np.nan, -1
    if not (finish and (not check_drift or bound <= half_tol) and -least / scale <= half_tol):
        return least, bound, -1
    h_count = offsets.shape[0]
    for h in range(h_count):
        if at_origin[h] or offsets[h] <= zero:
            offsets[h] = 0.0
    n = 0
    words = mask.view(np.uint64)
    for i in range(rows):
        bounds[i] = n
        for h in range(h_count):
            mask[h] = prod[i, h] - offsets[h] >= threshold
        for q in range(words.shape[0]):
            b = (words[q] * np.uint64(0x0102040810204080)) >> np.uint64(56)
            base = q * 8
            for j in range(8):
                cols[n + j] = base + place[b, j]
            n += count[b]
    bounds[rows] = n
    return least, bound, n


def _spans_py(p, ratio2):  # noqa: ANN001, ANN202
    """Whether ``1 / (trace(G^-1) trace(G)) > ratio2`` for ``G = p^T p`` (a Cholesky
    factorisation that fails, or a pivot that is not positive, gives False)."""
    dim = p.shape[1]
    g = np.zeros((dim, dim))
    for i in range(p.shape[0]):
        for a in range(dim):
            pa = p[i, a]
            for b in range(a + 1):
                g[a, b] += pa * p[i, b]
    trace = 0.0
    for a in range(dim):
        trace += g[a, a]
    low = np.zeros((dim, dim))  # G = L L^T
    for j in range(dim):
        s = g[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > 0.0:
            return False
        low[j, j] = math.sqrt(s)
        for i in range(j + 1, dim):
            t = g[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / low[j, j]
    inv = np.zeros((dim, dim))  # L^-1, lower triangular, by forward substitution
    inverse_trace = 0.0  # trace(G^-1) = |L^-1|_F^2
    for j in range(dim):
        inv[j, j] = 1.0 / low[j, j]
        for i in range(j + 1, dim):
            t = 0.0
            for k in range(j, i):
                t -= low[i, k] * inv[k, j]
            inv[i, j] = t / low[i, i]
        for i in range(j, dim):
            inverse_trace += inv[i, j] * inv[i, j]
    return 1.0 / (inverse_trace * trace) > ratio2


_BYTES: dict[str, NDArray[np.int64]] = {}


def _byte_places() -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For each byte ``b``: the places of its set bits, in ``(256, 8)`` (then zeros), and
    their number (256,); made on first use."""
    if not _BYTES:
        bits = (np.arange(256)[:, None] >> np.arange(8)[None, :]) & 1  # (256, 8)
        count = bits.sum(axis=1)
        place = np.zeros((256, 8), dtype=np.int64)
        for b in range(256):
            place[b, : count[b]] = np.flatnonzero(bits[b])
        _BYTES["place"], _BYTES["count"] = place, count.astype(np.int64)
    return _BYTES["place"], _BYTES["count"]


def merge_groups(equations: NDArray[np.float64], neighbors: NDArray[np.integer], tol: float
                 ) -> tuple[NDArray[np.int64], NDArray[np.float64]] | None:
    """Qhull's simplices grouped into facets and summed, as ``hull._facet_groups`` and
    ``hull._group_sums`` do.

    Parameters
    ----------
    equations : ndarray, shape (F, D + 1)
        Qhull's ``[n_f, b_f]``.
    neighbors : ndarray of int, shape (F, D)
        The simplices across each ridge.
    tol : float
        Rows closer than this (Euclidean) across a ridge are one facet.

    Returns
    -------
    labels : ndarray of int, shape (F,)
        Numbered by each group's first simplex, ascending.
    summed : ndarray, shape (G, D)
        The sum of each group's ``n_f``, the numbers of ``np.add.reduceat`` over its
        simplices in ascending order.

    None (the caller then uses numpy) when a compared pair's squared distance lies
    within ``1e-12`` (relative) of ``tol ** 2``, where the order of its sum could matter
    (never seen on real hulls: pieces of one facet differ by rounding, ~1e-16, other
    facets by far more).
    """
    eq = np.ascontiguousarray(equations, dtype=np.float64)
    nb = np.ascontiguousarray(neighbors)
    m = len(eq)
    work = np.empty((3, m), dtype=np.int64)  # parent, labels, order
    flags = np.empty((2, m), dtype=bool)  # first, merged
    summed = np.empty((m, eq.shape[1] - 1))
    tol2 = tol * tol
    count = _jit(_merge_py)(eq, nb, tol2, tol2 * (1.0 - _MARGIN), tol2 * (1.0 + _MARGIN),
                            work[0], work[1], flags[0], flags[1], work[2], summed)
    if count < 0:
        return None
    return work[1], summed[:count]


_MARGIN = 1e-12
"""Relative band about ``tol ** 2`` where the merge's sum of squares is left to numpy: far
above the rounding of a sum of D + 1 squares in any order (``(D + 2) eps``, ~2e-15)."""


def vertex_checks(prod: NDArray[np.float64], offsets: NDArray[np.float64],
                  labels: NDArray[np.int64], simplices: NDArray[np.integer],
                  equations: NDArray[np.float64], normals: NDArray[np.float64],
                  points: NDArray[np.float64], scale: float, origin: int | None,
                  check_drift: bool, finish: tuple[float, float, float] | None = None
                  ) -> tuple[float, float, NDArray[np.bool_], tuple | None]:
    """What the certification checks of the merged facets, in one pass over the simplices,
    and with ``finish`` the rest of the hull's work when they pass.

    Parameters
    ----------
    prod : ndarray, shape (M, G)
        ``p_i . n_g`` for every point and merged facet (C-contiguous).
    offsets : ndarray, shape (G,)
        The merged facets' supports (column maxima of ``prod``); with ``finish``, changed
        in place when the checks pass.
    labels : ndarray of int, shape (F,)
        Each simplex's merged facet.
    simplices : ndarray of int, shape (F, D)
    equations : ndarray, shape (F, D + 1)
        Qhull's ``[n_f, b_f]`` (for the points divided by ``scale``).
    normals : ndarray, shape (G, D)
    points : ndarray, shape (M, D)
        The points (unscaled).
    scale : float
        What Qhull's points were divided by.
    origin : int or None
        The row of the origin among the points.
    check_drift : bool
    finish : (half_tol, zero, threshold), optional
        When the checks pass (a drift bound of at most ``half_tol``, or no drift check, and
        a least gap of ``-half_tol * scale`` or more): the offsets of the facets with the
        origin as a vertex and those at or below ``zero`` set to ``+0.0``, then the
        incidence sets of the rows other than ``origin`` (``prod[i, h] - offsets[h] >=
        threshold``).

    Returns
    -------
    least : float
        ``min prod[v, l_f] - offsets[l_f]`` over every simplex f and vertex v of it
        (NaN when any is NaN).
    bound : float
        With ``check_drift``, the largest ``|offsets[l_f] / scale + b_f| + |n_f -
        normals[l_f]| radius`` (``radius = max_i |p_i| / scale``), a bound on the drift
        of Qhull's facet f (0 without; NaN when any term is NaN). Its sums of squares run
        in another order than numpy's ``einsum``, so it may differ from the numpy path's
        bound by rounding; it only decides whether the exact drift is computed, whose
        test decides either way.
    at_origin : ndarray of bool, shape (G,)
        The merged facets with ``origin`` as a vertex.
    sets : (cols, bounds) or None
        With ``finish`` and the checks passed: row ``i``'s facets are
        ``cols[bounds[i]:bounds[i + 1]]`` (ascending); else None.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    g = offsets.shape[0]
    at_origin = np.zeros(g, dtype=bool)
    rows = len(p) if origin is None else int(origin)
    half_tol, zero, threshold = (0.0, 0.0, 0.0) if finish is None else finish
    words = -(-g // 8)
    cols = np.empty(rows * g + 8 if finish else 0, dtype=np.int64)  # + 8: the last writes
    bounds = np.empty(rows + 1, dtype=np.int64)
    mask = np.zeros(8 * words, dtype=np.uint8)  # the bytes past g stay 0
    place, count = _byte_places()
    least, bound, n = _jit(_certify_py)(
        prod, offsets, np.ascontiguousarray(labels, dtype=np.int64),
        np.ascontiguousarray(simplices), np.ascontiguousarray(equations, dtype=np.float64),
        np.ascontiguousarray(normals, dtype=np.float64), p, float(scale),
        -1 if origin is None else int(origin), bool(check_drift), at_origin, float(half_tol),
        finish is not None, float(zero), float(threshold), rows, cols, bounds, mask, place,
        count)
    sets = None if n < 0 else (cols[:n].copy(), bounds.tolist())
    return float(least), float(bound), at_origin, sets


def surely_spans(points: NDArray[np.float64], rank_tol: float) -> bool:
    """True only when the rows of ``points`` (M, D) span R^D so well that the rank test of
    :func:`exgrasp.core.hull.hull_facets` (singular values of the points, the smallest
    above ``rank_tol`` times the largest) passes; False says nothing.

    For ``G = p^T p``, ``sigma_min^2 / sigma_max^2 = lambda_min(G) / lambda_max(G) >=
    1 / (trace(G^-1) trace(G))`` (every eigenvalue is at most the trace, and
    ``1 / lambda_min <= trace(G^-1)``), computed from a Cholesky factor in a few hundred
    operations. It must exceed ``(1e5 rank_tol) ** 2``: a singular value ratio above
    ``1e5`` times the tolerance, so that rounding (relative ``~kappa(G) eps``, at most
    ``1e-6`` here, in the Gram matrix, the factor and its inverse, and in LAPACK's
    singular values) cannot bring it below. ``points`` should have a largest row norm
    of about 1 (no overflow or underflow in ``G``). Used when numba runs: the SVD costs
    ~50 us in a build, this ~5 us; the SVD is still made whenever this says False.
    """
    fast = 1e5 * rank_tol
    if not fast < 1.0 or points.shape[0] < points.shape[1]:
        return False
    p = np.ascontiguousarray(points, dtype=np.float64)
    return bool(_jit(_spans_py)(p, fast * fast))


def incidence_runs(prod: NDArray[np.float64], offsets: NDArray[np.float64], threshold: float
                   ) -> tuple[NDArray[np.int64], list[int]]:
    """The columns ``h`` with ``prod[i, h] - offsets[h] >= threshold``, row by row (the
    incidence loop of :func:`vertex_checks`, with no simplex to check).

    Parameters
    ----------
    prod : ndarray, shape (M, H)
        Not modified.
    offsets : ndarray, shape (H,)
        Not modified.
    threshold : float

    Returns
    -------
    cols : ndarray of int, shape (K,)
        By row, ascending within each.
    bounds : list of int, length M + 1
        Row ``i``'s columns are ``cols[bounds[i]:bounds[i + 1]]``.
    """
    p = np.ascontiguousarray(prod, dtype=np.float64)
    d = np.array(offsets, dtype=np.float64)  # a copy: nothing is zeroed (zero = -inf), but
    dim = 1  # the loop may write it
    _, _, _, sets = vertex_checks(p, d, np.zeros(0, dtype=np.int64),
                                  np.zeros((0, dim), dtype=np.int64), np.zeros((0, dim + 1)),
                                  np.zeros((0, dim)), np.zeros((len(p), dim)), 1.0, None, False,
                                  (0.0, -np.inf, float(threshold)))
    assert sets is not None  # nothing to check: always finished
    return sets

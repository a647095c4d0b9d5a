"""A compiled kernel (numba) for the membership decisions: screening, vertex certificates, games.

The numpy path of :func:`~exgrasp.core.membership.decide.decide_prepared` computes
every product ``n_h . Y_j(c)`` of a surviving candidate (all ``R`` facets x ``L``
extremes) before it reduces them. One loop per candidate here
(:func:`decide_candidates`) stops early instead, with the same certificates as the
numpy path's (see ``decide.py``):

* reject when one facet ``h`` has ``max_j n_h . Y_j(c) < b_h + threshold`` (the
  screening facets, the facets that rejected the latest candidates, and kept facet
  mixtures are tried first);
* a group is certified when one extreme ``j`` meets all its facets (the 6-D test
  runs in vectorised chunks of facets);
* a group that no extreme certifies gets a guessed mixture of the extremes, then its
  matrix game, played first on a few of its facets and widened by the facets its
  ``alpha`` violates most (column generation), the whole game only when that does
  not settle; every accept is checked on the wrenches and every reject on exact
  columns, and what stays open goes back to the numpy path's games.

Products are summed in component order without ``fastmath`` (no reassociation),
so they differ from the BLAS products of the numpy path by the rounding of one
6-term dot product, far below the positive acceptance tolerance that every bound
``b_h`` carries (``Family.acceptance``); the tests check that both paths decide
seeded random families identically, and the games against HiGHS.

numba is optional (the ``fast`` extra). Without it, or with the environment
variable ``EXGRASP_KERNEL=numpy``, :func:`kernel_enabled` is false and the numpy
path runs. The first call compiles the kernel (8-10 s of CPU once, cached on disk,
``cache=True``; about 0.5 s to load in a later process, numba's import included).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import threading
from collections.abc import Iterator
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from ...errors import install_hint
from ...tol import TOL

# module constants: numba freezes globals at compile time (it cannot read a dataclass)
_REDUCED_COST = TOL.game_reduced_cost
_PIVOT = TOL.kernel_pivot

HAVE_NUMBA = importlib.util.find_spec("numba") is not None
"""Whether numba is installed (the ``fast`` extra); it is imported on first use only."""
_state = {"enabled": HAVE_NUMBA and os.environ.get("EXGRASP_KERNEL", "") != "numpy"}


def kernel_enabled() -> bool:
    """Whether membership decisions use the compiled kernel."""
    return _state["enabled"]


@contextlib.contextmanager
def use_kernel(enabled: bool) -> Iterator[None]:
    """Turn the compiled kernel on or off inside the block (for tests and benchmarks).

    Turning it on without numba installed raises :class:`RuntimeError`.
    """
    if enabled and not HAVE_NUMBA:
        raise RuntimeError(f"use_kernel(True): numba is not installed; {install_hint('fast')}")
    old = _state["enabled"]
    _state["enabled"] = enabled
    try:
        yield
    finally:
        _state["enabled"] = old


def _move_to_front(recent, h):  # noqa: ANN001, ANN202
    """Put facet ``h`` first in ``recent`` (most recent first), shifting the others down."""
    m = len(recent) - 1
    for t in range(len(recent)):
        if recent[t] == h:
            m = t
            break
    for t in range(m, 0, -1):
        recent[t] = recent[t - 1]
    recent[0] = h


def _facet_rejects(y, rows, h, bound):  # noqa: ANN001, ANN202
    """Whether every extreme (rows of ``y``, shape (L, D)) has ``rows[h] . y_j < bound``.

    The facet comes as its array and row: no view is made per call (a view of a counted
    array takes a reference count, see :func:`_borrowed_intrinsic`)."""
    for j in range(y.shape[0]):
        v = 0.0
        for k in range(y.shape[1]):
            v += rows[h, k] * y[j, k]
        if v >= bound:
            return False
    return True


def _cheap_accept(y, normals, normt, low, lowb, bnd, h0, r, warm, g, use_warm, ym, spare):  # noqa: ANN001, ANN202, PLR0913
    """A group certified by a guessed mixture of the extremes, checked on the wrenches.

    The guesses: ``warm[g]`` (the last ``alpha`` that certified group ``g``) when
    ``use_warm``, the midpoints of neighbouring extremes, then the centre; each is
    accepted when ``n_h . (sum_j alpha_j y_j) >= bnd_h`` for every facet of the group
    (rows ``h0:h0 + r``), checked until one fails. ``ym`` (1, D) holds the mixed wrench.
    """
    big_l, dim = y.shape
    if big_l == 1:
        return False
    for t in range(-1 if use_warm else 0, big_l + 1):
        for k in range(dim):
            if t < 0:
                v = 0.0
                for j in range(big_l):
                    v += warm[g, j] * y[j, k]
                ym[0, k] = v
            elif t < big_l:
                ym[0, k] = 0.5 * (y[t, k] + y[(t + 1) % big_l, k])
            else:
                v = 0.0
                for j in range(big_l):
                    v += y[j, k]
                ym[0, k] = v / big_l
        if _meets_group(ym, 0, normals, normt, low, lowb, bnd, h0, h0 + r, spare, 0):
            return True
    return False


def _game_matrix(y, normals, bnd, h0, r, a):  # noqa: ANN001, ANN202
    """``a[j, c] = n_{h0+c} . y_j - bnd_{h0+c}``; returns a column ``c`` whose entries are
    all negative (that facet alone rejects the candidate), or -1."""
    big_l, dim = y.shape
    for c in range(r):
        alive = False
        for j in range(big_l):
            v = 0.0
            for k in range(dim):
                v += normals[h0 + c, k] * y[j, k]
            v -= bnd[h0 + c]
            a[j, c] = v
            if v >= 0.0:
                alive = True
        if not alive:
            return c
    return -1


def game_simplex(a, r, tab, rhs, obj, basis, alpha, max_pivots, reduced_cost, certify):  # noqa: ANN001, ANN201, PLR0912, PLR0913
    """The game ``a`` (L, >= r; columns ``:r``) by a dense tableau simplex (plain Python
    source, compiled by numba for its callers here and in :mod:`.cells_kernel`).

    The LP is ``max 1.y : (a + shift) y <= 1, y >= 0`` (``L`` rows, ``shift`` making
    the matrix positive, scaled to 1); its basic ``y`` gives a facet mixture
    ``lambda``, its simplex multipliers ``obj[r:]`` an ``alpha``. Pivots stop at
    optimality (reduced costs ``>= -reduced_cost``), at ``max_pivots`` or when no row
    can pivot. With ``certify``, both are re-evaluated from ``a`` after every pivot:
    returns 1 when ``min_c (alpha a)_c >= 0`` (``alpha`` then holds it, summing to
    1), -1 when ``max_j (a lambda)_j < 0`` (its weights are ``rhs[j] / sum`` over the
    rows ``j`` with ``basis[j] < r`` and ``rhs[j] > 0``), 0 when neither is found.
    Without ``certify`` it returns 0 and leaves the multipliers in ``obj`` (the
    cells' interpolated certificate checks its own).
    """
    big_l = a.shape[0]
    amin = np.inf
    amax = 0.0
    for j in range(big_l):
        for c in range(r):
            amin = min(amin, a[j, c])
            amax = max(amax, abs(a[j, c]))
    shift = max(-amin, 0.0) + max(amax, 1e-300)
    for j in range(big_l):
        for c in range(r):
            tab[j, c] = (a[j, c] + shift) / shift
        for c in range(big_l):
            tab[j, r + c] = 1.0 if c == j else 0.0
        rhs[j] = 1.0
        basis[j] = r + j
    for c in range(r):
        obj[c] = -1.0
    for c in range(big_l):
        obj[r + c] = 0.0
    for _ in range(max_pivots):
        kin = 0
        for c in range(1, r + big_l):
            if obj[c] < obj[kin]:
                kin = c
        optimal = obj[kin] >= -reduced_cost
        if not optimal:
            row = -1
            best = np.inf
            for j in range(big_l):
                if tab[j, kin] > _PIVOT:
                    ratio = rhs[j] / tab[j, kin]
                    if ratio < best:
                        best = ratio
                        row = j
            if row < 0:
                return 0
            piv = tab[row, kin]
            for c in range(r + big_l):
                tab[row, c] /= piv
            rhs[row] /= piv
            for j in range(big_l):
                if j != row:
                    f = tab[j, kin]
                    if f != 0.0:
                        for c in range(r + big_l):
                            tab[j, c] -= f * tab[row, c]
                        rhs[j] -= f * rhs[row]
            f = obj[kin]
            for c in range(r + big_l):
                obj[c] -= f * tab[row, c]
            basis[row] = kin
        if not certify:
            if optimal:
                return 0
            continue
        # dual certificate: lambda from the basic y (a reject)
        total = 0.0
        for j in range(big_l):
            if basis[j] < r and rhs[j] > 0.0:
                total += rhs[j]
        if total > 0.0:
            worst = -np.inf
            for i in range(big_l):
                v = 0.0
                for j in range(big_l):
                    if basis[j] < r and rhs[j] > 0.0:
                        v += a[i, basis[j]] * (rhs[j] / total)
                worst = max(worst, v)
            if worst < 0.0:
                return -1
        # primal certificate: alpha from the simplex multipliers (an accept)
        total = 0.0
        for j in range(big_l):
            alpha[j] = max(obj[r + j], 0.0)
            total += alpha[j]
        if total > 0.0:
            ok = True
            for c in range(r):
                v = 0.0
                for j in range(big_l):
                    v += (alpha[j] / total) * a[j, c]
                if v < 0.0:
                    ok = False
                    break
            if ok:
                for j in range(big_l):
                    alpha[j] /= total
                return 1
        if optimal:
            return 0
    return 0


def _keep_cut(normals, bnd, h0, cols, basis, rhs, cuts, cut_bounds, cut_next):  # noqa: ANN001, ANN202
    """Store the rejecting mixture ``lambda`` of :func:`game_simplex` (on the game whose column
    ``c`` is facet ``h0 + cols[c]``) as one inequality ``(sum_h lambda_h n_h) . w >=
    sum_h lambda_h bnd_h``, valid for every member."""
    if len(cut_bounds) == 0:
        return
    r = len(cols)
    total = 0.0
    for j in range(len(basis)):
        if basis[j] < r and rhs[j] > 0.0:
            total += rhs[j]
    m = cut_next[0]
    for k in range(cuts.shape[1]):
        cuts[m, k] = 0.0
    cut_bounds[m] = 0.0
    for j in range(len(basis)):
        if basis[j] < r and rhs[j] > 0.0:
            f = rhs[j] / total
            h = h0 + cols[basis[j]]
            for k in range(cuts.shape[1]):
                cuts[m, k] += f * normals[h, k]
            cut_bounds[m] += f * bnd[h]
    cut_next[0] = (m + 1) % len(cut_bounds)
    cut_next[1] = min(cut_next[1] + 1, len(cut_bounds))


def _active_game(y, normals, normt, bnd, h0, r, seeds, act, a, tab, rhs, obj, basis, alpha,  # noqa: ANN001, ANN202, PLR0912, PLR0913, PLR0915
                 ym, margin, max_pivots):
    """The game of one group on a growing set of its facets (column generation).

    Starts from the facets ``seeds`` (offsets within the group; those that stopped
    the vertex tests), solves the game on the facets chosen so far (``act[:m]``,
    columns ``a[:, :m]``) by :func:`game_simplex`, and checks its ``alpha`` on every
    facet of the group directly, on ``sum_j alpha_j y_j``; the most violated
    facets join and the game is solved again. Returns 1 when an ``alpha`` meets
    every facet (checked on the wrenches), -1 when a mixture of chosen facets
    rejects (checked on their columns, which are exact: a valid rejection whatever
    the other facets), 0 when neither happens within the rounds the buffers allow
    (the caller then plays the whole game). ``act[:m]`` and ``basis``/``rhs`` then
    describe the rejecting mixture.
    """
    big_l, dim = y.shape
    cap = a.shape[1]
    m = 0
    for t in range(len(seeds)):
        c = seeds[t]
        new = True
        for u in range(m):
            if act[u] == c:
                new = False
                break
        if new:
            act[m] = c
            m += 1
    for u in range(m):
        for j in range(big_l):
            v = 0.0
            for k in range(dim):
                v += normals[h0 + act[u], k] * y[j, k]
            a[j, u] = v - bnd[h0 + act[u]]
    worst = np.empty(_ADD)
    which = np.empty(_ADD, dtype=np.int64)
    while True:
        dec = game_simplex(a, m, tab, rhs, obj, basis, alpha, max_pivots, _REDUCED_COST, True)
        if dec <= 0:
            return dec, m
        for k in range(dim):
            v = 0.0
            for j in range(big_l):
                v += alpha[j] * y[j, k]
            ym[0, k] = v
        if dim == 6:  # every margin first (a loop that vectorises), then the selection
            y0, y1, y2, y3, y4, y5 = ym[0, 0], ym[0, 1], ym[0, 2], ym[0, 3], ym[0, 4], ym[0, 5]
            off = np.uint64(h0)  # unsigned: no negative-index checks (see _meets_group)
            for c in range(r):
                h = off + np.uint64(c)
                v = 0.0 + normt[0, h] * y0  # component order, as the vertex test
                v += normt[1, h] * y1
                v += normt[2, h] * y2
                v += normt[3, h] * y3
                v += normt[4, h] * y4
                v += normt[5, h] * y5
                margin[c] = v - bnd[h]
        else:
            for c in range(r):
                v = 0.0
                for k in range(dim):
                    v += normals[h0 + c, k] * ym[0, k]
                margin[c] = v - bnd[h0 + c]
        n_bad = 0
        for c in range(r):
            v = margin[c]
            if v < 0.0:  # keep the _ADD most violated
                if n_bad < _ADD:
                    which[n_bad] = c
                    worst[n_bad] = v
                    n_bad += 1
                else:
                    top = 0
                    for u in range(1, _ADD):
                        if worst[u] > worst[top]:
                            top = u
                    if v < worst[top]:
                        worst[top] = v
                        which[top] = c
        if n_bad == 0:
            return 1, m
        if m + n_bad > cap:
            return 0, m
        for u in range(n_bad):
            act[m] = which[u]
            for j in range(big_l):
                v = 0.0
                for k in range(dim):
                    v += normals[h0 + which[u], k] * y[j, k]
                a[j, m] = v - bnd[h0 + which[u]]
            m += 1


_CHUNK = 16
"""Facets per step of the 6-D vertex test (:func:`_meets_group`): tested without a branch
(so that the loop vectorises), then the next chunk only when all were met."""


def _meets_group(y, j, normals, normt, low, lowb, bnd, h0, h1, failed, t):  # noqa: ANN001, ANN202, PLR0912, PLR0913, PLR0915
    """Whether row ``j`` of ``y`` (an extreme, or a mixed wrench) meets facets ``h0:h1``; if
    not, ``failed[t]`` is the first it fails. The answer and the facet are those of the
    float64 products, each summed in component order, as the loops above.

    6-D (``normt`` (6, R), component major): whole chunks of :data:`_CHUNK` facets with a
    constant trip count on unsigned indices, so that numba drops its negative-index checks
    and vectorises them, then the rest; only the early exit is per chunk. Each chunk is
    first tested in float32 (``low`` (6, R): the normals, component major, and ``lowb``
    (R,): the bounds rounded up, :func:`low_precision` and :func:`bounds_up`), where a
    chunk needs half the memory traffic: a float32 pass is
    certified by its slack (:func:`_float32_slack`) and needs no float64 product; a chunk
    float32 fails, and the rest, are decided in float64 up to the first failed facet. Any
    other dimension: the plain loop on
    ``normals``. The wrench comes as its array and row (no view per call), and the test
    calls no other compiled function.
    """
    dim = y.shape[1]
    ok = True  # one return at the end: numba's reference-count pruning then drops the
    # counts of the arrays passed in (with a return per branch it keeps them)
    if dim != 6:
        for h in range(h0, h1):
            v = 0.0
            for k in range(dim):
                v += normals[h, k] * y[j, k]
            if v < bnd[h]:
                failed[t] = h
                ok = False
                break
    else:
        y0, y1, y2, y3, y4, y5 = y[j, 0], y[j, 1], y[j, 2], y[j, 3], y[j, 4], y[j, 5]
        z0, z1, z2 = np.float32(y0), np.float32(y1), np.float32(y2)
        z3, z4, z5 = np.float32(y3), np.float32(y4), np.float32(y5)
        e = -_float32_slack(y0, y1, y2, y3, y4, y5)
        whole = (h1 - h0) // _CHUNK
        for c in range(whole + 1):  # the whole chunks, then the rest (c == whole)
            off = np.uint64(h0 + c * _CHUNK)
            if c < whole:
                miss = np.int32(0)  # an int32 OR: 5 % faster than an int64 count here
                for u in range(_CHUNK):
                    q = off + np.uint64(u)
                    w = e + low[0, q] * z0
                    w += low[1, q] * z1
                    w += low[2, q] * z2
                    w += low[3, q] * z3
                    w += low[4, q] * z4
                    w += low[5, q] * z5
                    miss |= np.int32(w < lowb[q])
                if not miss:
                    continue
            # not certified in float32 (or the rest): in float64, up to the first failed facet
            for u in range(min(_CHUNK, h1 - h0 - c * _CHUNK)):
                q = off + np.uint64(u)
                v = 0.0 + normt[0, q] * y0
                v += normt[1, q] * y1
                v += normt[2, q] * y2
                v += normt[3, q] * y3
                v += normt[4, q] * y4
                v += normt[5, q] * y5
                if v < bnd[q]:
                    failed[t] = h0 + c * _CHUNK + u
                    ok = False
                    break
            if not ok:
                break
    return ok


_UNIT32 = 2.0**-24
"""The unit roundoff of float32."""


def _float32_slack(y0, y1, y2, y3, y4, y5):  # noqa: ANN001, ANN202
    """``e`` (float32) such that ``fl32(-e + sum_k fl32(n_k) fl32(y_k)) >= b32`` (summed in
    component order, ``b32 >= b``: the bound rounded up) implies that the float64 product
    ``fl64(sum_k n_k y_k)`` is ``>= b``, for any unit ``n``.

    With ``u = 2^-24`` and ``S = sum_k |n_k y_k| <= |y|_2``: rounding ``n`` and ``y`` to
    float32 moves the sum by at most ``(2u + u^2) S``, the seven float32 roundings of the
    products and sums by ``gamma_7 (e + S (1 + 3u))``, and the float64 sum differs from
    the exact one by ``gamma_6`` (float64) ``S < 1e-15 S``; ``e = 12 u |y|_2`` (rounded up,
    plus the least normal float32 for underflow) exceeds the total.
    """
    n2 = y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3 + y4 * y4 + y5 * y5
    return np.float32(12.0 * _UNIT32 * np.sqrt(n2) * (1.0 + 2.0**-20) + 1.2e-38)


def low_precision(normals_t: NDArray[np.float64]) -> NDArray[np.float32]:
    """``normals_t`` (D, R) rounded to float32 (nearest), the first array of the float32
    test in :func:`_meets_group`."""
    return np.asarray(normals_t, dtype=np.float64).astype(np.float32)


def bounds_up(bounds: NDArray[np.float64], normals_t: NDArray[np.float64]) -> NDArray[np.float32]:
    """``bounds`` (R,) rounded up to float32 (each ``>=`` its float64 bound), the second
    array of the float32 test in :func:`_meets_group`; ``+inf`` (never certified in float32,
    always decided in float64) for a facet of ``normals_t`` (D, R) longer than 1.25, beyond
    what :func:`_float32_slack` covers (hull normals are unit), and for every facet outside
    6-D (where the test is float64 only)."""
    b = np.asarray(bounds, dtype=np.float64)
    b32 = b.astype(np.float32)
    below = b32.astype(np.float64) < b
    b32[below] = np.nextafter(b32[below], np.float32(np.inf))
    if normals_t.shape[0] != 6:
        b32[:] = np.inf
    else:
        b32[np.einsum("kh,kh->h", normals_t, normals_t) > 1.25**2] = np.inf
    return b32


def _game_buffers(big_l, dim, width):  # noqa: ANN001, ANN202
    """Work arrays of the games of groups of up to ``width`` facets: the whole game, its
    margins, a spare index, the column-generation facets and game, the tableau, its right
    side, objective and basis, ``alpha`` and one mixed wrench."""
    cap = min(width, big_l + _ADD * _ROUNDS)
    return (np.empty((big_l, width)), np.empty(width), np.empty(1, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty((big_l, cap)),
            np.empty((big_l, width + big_l)), np.empty(big_l), np.empty(width + big_l),
            np.empty(big_l, dtype=np.int64), np.empty(big_l), np.empty((1, dim)))


def _decide_work(big_l, dim, starts, ends, s=0):  # noqa: ANN001, ANN202
    """The work arrays of :func:`_decide_py` (made by its Python caller, which holds them for
    the call), for groups ``starts:ends`` (any shape: one contact's, or every contact's
    ``(N, G)``): one candidate's wrenches, the failed facets, the groups left and their
    seeds, column indices, the games' buffers (:func:`_game_buffers`), and for a growth
    over ``s`` candidates each queue entry's parent and each member's certifying extreme
    per group."""
    starts, ends = np.asarray(starts), np.asarray(ends)
    n_groups = starts.shape[-1] if starts.ndim else 0
    width = max(1, int((ends - starts).max()) if starts.size else 1)
    return ((np.empty((big_l, dim)), np.empty(big_l, dtype=np.int64),
             np.empty(n_groups, dtype=np.int64), np.empty((n_groups, big_l), dtype=np.int64),
             np.arange(width)) + _CALLEES["_game_buffers"](big_l, dim, width)  # the Python one
            + (np.empty(s, dtype=np.int64), np.empty((s, n_groups), dtype=np.int8)))


def _gather_py(normals, bounds, rows, ordered, ordered_t, low, ordered_b, low_b):  # noqa: ANN001, ANN202
    """The loop of :func:`gather_rows` (plain Python source; compiled by numba)."""
    r, dim = len(rows), normals.shape[1]
    for i in range(r):
        h = rows[i]
        b = bounds[h]
        ordered_b[i] = b
        f = np.float32(b)
        if np.float64(f) < b:
            f = np.nextafter(f, np.float32(np.inf))
        sq = 0.0
        for k in range(dim):
            v = normals[h, k]
            ordered[i, k] = v
            sq += v * v
        low_b[i] = f if (dim == 6 and sq <= 1.25**2) else np.float32(np.inf)
    for k in range(dim):
        for i in range(r):
            v = normals[rows[i], k]
            ordered_t[k, i] = v
            low[k, i] = np.float32(v)


def gather_rows(
    normals: NDArray[np.float64], bounds: NDArray[np.float64], rows: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32], NDArray[np.float64],
           NDArray[np.float32]]:
    """``normals[rows]`` (R, D), its transpose (D, R, contiguous), that in float32
    (:func:`low_precision`), ``bounds[rows]`` (R,) and those rounded up to float32
    (:func:`bounds_up`): one compiled pass where the kernel is on (numpy's gathers,
    transposition and rounding cost twice as much), numpy otherwise; the same numbers."""
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    bounds = np.ascontiguousarray(bounds, dtype=np.float64)
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    if not (HAVE_NUMBA and kernel_enabled()):
        ordered = np.take(normals, rows, axis=0)
        ordered_t = np.ascontiguousarray(ordered.T)
        ordered_b = np.take(bounds, rows)
        return (ordered, ordered_t, low_precision(ordered_t), ordered_b,
                bounds_up(ordered_b, ordered_t))
    r, dim = len(rows), normals.shape[1]
    out = (np.empty((r, dim)), np.empty((dim, r)), np.empty((dim, r), dtype=np.float32),
           np.empty(r), np.empty(r, dtype=np.float32))
    compiled_loop(_gather_py, "row gather")(normals, bounds, rows, *out)
    return out


def _decide_py(yt, queue, n_start, snorm, sbnd, norm, normt, low, lowb, bnd, starts, ends, hint, recent,  # noqa: PLR0912, PLR0913, PLR0915
               max_pivots, warm, warm_set, cuts, cut_bounds, cut_next, status, need, ptr, ind,
               state, work):
    """The loop of :func:`decide_candidates` and :func:`grow_all_candidates` (plain Python source;
    compiled by numba below); returns how many candidates ``queue`` ends with.

    Decides ``queue[i]`` for ``i`` from 0: ``status[i]`` is 1 accepted by vertices, 2
    accepted by games, -1 rejected by one facet (or a kept facet mixture), -2 rejected by a
    game, 0 left open for the groups ``g`` with ``need[i, g]`` (every other group
    certified), 3 a member known already (not decided). The queue starts with
    ``n_start`` candidates. With an adjacency (CSR ``ptr``, ``ind``; empty arrays for
    none) every member's neighbours whose ``state`` is -1 (undecided) join the queue
    (state 3), and those whose state is 1 (members decided before) join it as known
    members (state 4); other states (0 outside, 2 open, 3 and 4 queued) are left alone.
    """
    dim, big_l, _ = yt.shape
    n_groups = len(starts)
    # every array passed on to other compiled loops is borrowed (no reference counts): the
    # arguments, work buffers included, are held by the Python caller for the whole call
    norm, normt, bnd, snorm, recent = (_borrowed(norm), _borrowed(normt), _borrowed(bnd),
                                       _borrowed(snorm), _borrowed(recent))
    low, lowb = _borrowed(low), _borrowed(lowb)
    cuts, warm = _borrowed(cuts), _borrowed(warm)
    y, failed, needed, seeds, ident = (_borrowed(work[0]), _borrowed(work[1]),
                                       _borrowed(work[2]), _borrowed(work[3]),
                                       _borrowed(work[4]))
    full, margin, spare, act, small, tab = (_borrowed(work[5]), _borrowed(work[6]),
                                            _borrowed(work[7]), _borrowed(work[8]),
                                            _borrowed(work[9]), _borrowed(work[10]))
    rhs, obj, basis, alpha, ym = (_borrowed(work[11]), _borrowed(work[12]),
                                  _borrowed(work[13]), _borrowed(work[14]), _borrowed(work[15]))
    parent, jof = _borrowed(work[16]), _borrowed(work[17])
    grow = len(ptr) > 0
    n = n_start
    if grow:
        for i in range(n):
            state[queue[i]] = 4 if state[queue[i]] == 1 else 3
            parent[i] = -1
    i = -1
    while True:
        if grow and i >= 0 and status[i] > 0:  # the member just decided: its neighbours join
            v = queue[i]
            if status[i] < 3:  # decided here: its extremes are the hints of its neighbours
                for g in range(n_groups):
                    jof[v, g] = hint[g]
            for e in range(ptr[v], ptr[v + 1]):
                w = ind[e]
                if state[w] == -1 or state[w] == 1:
                    state[w] = 3 if state[w] == -1 else 4
                    queue[n] = w
                    parent[n] = v if status[i] < 3 else -1
                    n += 1
        i += 1
        if i >= n:
            break
        s = queue[i]
        if grow and state[s] == 4:
            status[i] = 3
            continue
        if grow and parent[i] >= 0:  # a neighbour's extremes first (the frames turn slowly)
            for g in range(n_groups):
                hint[g] = jof[parent[i], g]
        for j in range(big_l):
            for k in range(dim):
                y[j, k] = yt[k, j, s]
        dead = False
        for h in range(len(sbnd)):
            if _facet_rejects(y, snorm, h, sbnd[h]):
                dead = True
                break
        if not dead:  # the facets that rejected the last candidates (neighbours often share one)
            for m in range(len(recent)):
                h = recent[m]
                if h < 0:
                    break
                if _facet_rejects(y, norm, h, bnd[h]):
                    dead = True
                    _move_to_front(recent, h)
                    break
        if not dead:  # the facet mixtures of the latest game rejections
            for m in range(cut_next[1]):
                if _facet_rejects(y, cuts, m, cut_bounds[m]):
                    dead = True
                    break
        if dead:
            status[i] = -1
            continue
        # stage 1: per group the vertex test (the last certifying extreme first)
        n_needed = 0
        for g in range(n_groups):
            found = False
            for t in range(big_l):
                failed[t] = -1
            j = hint[g]
            while j >= 0:
                if _meets_group(y, j, norm, normt, low, lowb, bnd, starts[g], ends[g], failed, j):
                    found = True
                    hint[g] = j
                    break
                # the next extreme: of those not tried, the one that meets the facet j failed
                # best; those that fail it are not tried (it is their failed facet)
                h = failed[j]
                best = -np.inf
                j = -1
                for t in range(big_l):
                    if failed[t] < 0:
                        v = 0.0
                        for k in range(dim):
                            v += norm[h, k] * y[t, k]
                        if v < bnd[h]:
                            failed[t] = h
                        elif v > best:
                            best = v
                            j = t
            if found:
                continue
            # no vertex certifies the group: a facet that stopped a vertex test may reject
            for t in range(big_l):
                if _facet_rejects(y, norm, failed[t], bnd[failed[t]]):
                    dead = True
                    _move_to_front(recent, failed[t])
                    break
            if dead:
                break
            for t in range(big_l):
                seeds[n_needed, t] = failed[t] - starts[g]
            needed[n_needed] = g
            n_needed += 1
        if dead:
            status[i] = -1
            continue
        if n_needed == 0:
            status[i] = 1
            continue
        # stage 2, per group left: guessed mixtures, the game on a few of its facets
        # (column generation), and when that is not enough the whole game
        left = False
        fast = False
        for t in range(n_needed):
            g = needed[t]
            h0 = starts[g]
            r = ends[g] - h0
            if _cheap_accept(y, norm, normt, low, lowb, bnd, h0, r, warm, g, warm_set[g], ym,
                             spare):
                continue
            dec, m = _active_game(y, norm, normt, bnd, h0, r, seeds[t], act, small, tab, rhs,
                                  obj, basis, alpha, ym, margin, max_pivots)
            cols = act[:m]
            if dec == 0:
                c = _game_matrix(y, norm, bnd, h0, r, full)
                if c >= 0:
                    dead = True
                    fast = True
                    _move_to_front(recent, h0 + c)
                    break
                dec = game_simplex(full, r, tab, rhs, obj, basis, alpha, max_pivots, _REDUCED_COST,
                                  True)
                cols = ident[:r]
            if dec > 0:
                for j in range(big_l):
                    warm[g, j] = alpha[j]
                warm_set[g] = True
            elif dec < 0:
                _keep_cut(norm, bnd, h0, cols, basis, rhs, cuts, cut_bounds, cut_next)
                dead = True
                break
            else:
                need[i, g] = True
                left = True
        if dead and fast:
            status[i] = -1
            for g in range(n_groups):
                need[i, g] = False
            continue
        if dead:
            status[i] = -2
            for g in range(n_groups):
                need[i, g] = False
        elif left:
            status[i] = 0
        else:
            status[i] = 2
    return n


def _games_py(yt, rows, gidx, normals, normt, low, lowb, bnd, starts, ends, max_pivots, out):  # noqa: ANN001, ANN202, PLR0912
    """The loop of :func:`solve_games` (plain Python source; compiled by numba below)."""
    dim, big_l, _ = yt.shape
    width = 1
    for g in range(len(starts)):
        width = max(width, ends[g] - starts[g])
    y = np.empty((big_l, dim))
    seeds = np.empty(big_l, dtype=np.int64)
    full, margin, spare, act, small, tab, rhs, obj, basis, alpha, ym = _game_buffers(
        big_l, dim, width)
    rejected = -1
    for q in range(len(rows)):
        s = rows[q]
        if s == rejected:  # an earlier game of this candidate rejected it
            out[q] = -1
            continue
        h0 = starts[gidx[q]]
        r = ends[gidx[q]] - h0
        for j in range(big_l):
            for k in range(dim):
                y[j, k] = yt[k, j, s]
        # the facet each extreme fails first (an extreme that fails none certifies the group)
        vertex = False
        for j in range(big_l):
            if _meets_group(y, j, normals, normt, low, lowb, bnd, h0, h0 + r, seeds, j):
                vertex = True
                break
            seeds[j] -= h0
        if vertex or _cheap_accept(y, normals, normt, low, lowb, bnd, h0, r, full, 0, False, ym,
                                   spare):
            out[q] = 1
            continue
        dec, _ = _active_game(y, normals, normt, bnd, h0, r, seeds, act, small, tab, rhs, obj,
                              basis, alpha, ym, margin, max_pivots)
        if dec == 0:
            if _game_matrix(y, normals, bnd, h0, r, full) >= 0:
                dec = -1
            elif big_l > 1:
                dec = game_simplex(full, r, tab, rhs, obj, basis, alpha, max_pivots, _REDUCED_COST,
                                  True)
        out[q] = dec
        if dec < 0:
            rejected = s



def _grow_all_py(yt, n_start, ptr, ind, states, queues, statuses, needs, members, counts, hist,  # noqa: ANN001, ANN202, PLR0913
                 norm, normt, low, lowb, bnd, starts, ends, hints, recents, max_pivots, warms, warm_sets,
                 cuts, cut_bounds, cut_nexts, work):
    """The loop of :func:`grow_all_candidates` (plain Python source; compiled by numba below):
    :func:`_decide_py` once per contact ``n``, on its rows of the per-contact arrays, from
    its ``n_start[n]`` first entries of ``queues[n]`` (none: nothing is done for it); then
    each candidate reached gets its ``states`` (1 member, 0 outside, 2 open), its
    ``members`` entry (True for members) and a count in ``hist[n, status + 2]``."""
    snorm = np.zeros((0, yt.shape[0]))
    sbnd = np.zeros(0)
    for n in range(len(n_start)):
        if n_start[n] == 0:
            counts[n] = 0
            continue
        q, st, state = queues[n], statuses[n], states[n]
        m = _decide_one(yt, q, n_start[n], snorm, sbnd, norm, normt, low, lowb, bnd, starts[n],
                        ends[n],
                        hints[n], recents[n], max_pivots, warms[n], warm_sets[n], cuts[n],
                        cut_bounds[n], cut_nexts[n], st, needs[n], ptr, ind, state, work)
        counts[n] = m
        for i in range(m):
            v = st[i]
            hist[n, v + 2] += 1
            if v > 0:
                state[q[i]] = 1
                members[n, q[i]] = True
            elif v < 0:
                state[q[i]] = 0
            else:
                state[q[i]] = 2


_decide_one = _decide_py
"""What :func:`_grow_all_py` calls per contact: :func:`_decide_py`, rebound to its compiled
dispatcher before :func:`_grow_all_py` is compiled (by :func:`_jit`)."""


GAME_PIVOTS = 60
_ADD = 3
"""Facets that join a group's partial game per round (the most violated by its ``alpha``)."""
_ROUNDS = 8
"""Rounds of the partial game before the whole game is played."""
GAME_CUTS = 8
"""Facet mixtures of the latest game rejections kept per contact (:class:`GameCache`)."""
_compiled: dict = {}
_JIT_LOCK = threading.RLock()
_INLINED = ("_facet_rejects", "_meets_group", "_float32_slack")
"""Loops called several times per candidate, inlined where they are called (numba IR): 10 %
faster on the ``--connected`` vertices case than calls (with the arrays borrowed)."""
_CALLEES = {"_facet_rejects": _facet_rejects, "_move_to_front": _move_to_front,
            "_float32_slack": _float32_slack,
            "_cheap_accept": _cheap_accept, "_game_matrix": _game_matrix,
            "game_simplex": game_simplex, "_keep_cut": _keep_cut, "_active_game": _active_game,
            "_meets_group": _meets_group,
            "_game_buffers": _game_buffers}
"""The loops the two entry loops call: numba resolves these module globals when it compiles a
caller, so :func:`_jit` first rebinds each to its compiled dispatcher."""


def _jit(py_function):  # noqa: ANN001, ANN202
    """``py_function`` compiled by numba (imported here, on first use; cached on disk).

    Under a lock, so that threads calling the kernel for the first time at once (see
    ``threads.py``) compile and rebind each loop once."""
    fn = _compiled.get(py_function.__name__)
    if fn is not None:
        return fn
    with _JIT_LOCK:
        return _jit_locked(py_function)


def _jit_locked(py_function):  # noqa: ANN001, ANN202
    fn = _compiled.get(py_function.__name__)
    if fn is None:
        if not HAVE_NUMBA:
            raise RuntimeError(f"the compiled kernel needs numba; {install_hint('fast')}")
        import numba

        if py_function.__name__ == "_grow_all_py":
            globals()["_decide_one"] = _jit(_decide_py)
        if py_function.__name__ in ("_decide_py", "_games_py"):
            globals()["_borrowed"] = _borrowed_intrinsic()
            for name, callee in _CALLEES.items():
                globals()[name] = _jit(callee)
        # the loops other loops call need no Python entry point (compiles faster)
        inner = py_function.__name__ in _CALLEES
        inline = "always" if py_function.__name__ in _INLINED else "never"
        fn = numba.njit(cache=True, nogil=True, no_cpython_wrapper=inner, inline=inline)(
            py_function)
        _compiled[py_function.__name__] = fn
    return fn


def compiled_loops() -> dict:
    """The loops compiled so far, by name: numba dispatchers (for profiling tools, such as
    ``benchmarks/kernel_profile.py``; the loops a caller inlines or links are in its
    library)."""
    return dict(_compiled)


def _borrowed(a):  # noqa: ANN001, ANN202
    """``a`` itself (plain Python); compiled, the same array without its reference count
    (:func:`_borrowed_intrinsic`)."""
    return a


def _borrowed_intrinsic():  # noqa: ANN202
    """A numba intrinsic: the array it is given, with no meminfo (no reference count).

    A compiled function takes a reference on every array it is passed, two atomic
    operations per array and call, which were a fifth of the loop's time with the small
    loops called for every candidate. The entry loops pass their arrays through this
    once: the callees' counts on them are then null checks that LLVM removes. Sound
    because the caller holds the real arrays for the whole call and nothing keeps a
    borrowed one beyond it.
    """
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def borrowed(typingctx, arr):  # noqa: ANN001, ANN202, ARG001
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202, ARG001
            src = context.make_array(arr)(context, builder, args[0])
            out = context.make_array(arr)(context, builder)
            context.populate_array(out, data=src.data, shape=src.shape, strides=src.strides,
                                   itemsize=src.itemsize, meminfo=None)
            return out._getvalue()

        return arr(arr), codegen

    return borrowed


@dataclass
class GameCache:
    """What the compiled decisions of one contact learn between calls (speed only).

    Attributes
    ----------
    warm : ndarray, shape (G, L)
        Per group, the last game ``alpha`` (weights over the extremes) that certified
        it; tried first on the next candidate whose vertices do not certify the group.
    warm_set : ndarray of bool, shape (G,)
    cuts : ndarray, shape (GAME_CUTS, D)
        ``sum_h lambda_h n_h`` of the latest rejecting facet mixtures.
    cut_bounds : ndarray, shape (GAME_CUTS,)
        ``sum_h lambda_h b_h`` of the same mixtures (acceptance bounds).
    cut_next : ndarray of int, shape (2,)
        The next slot to fill and how many are filled.
    key : int or None
        A fingerprint of the bounds the cache was learnt with: a kept mixture is valid
        for those bounds only (a caller that decides with other bounds needs another
        cache, see :meth:`fits`).

    Every guess is checked on the candidate's own wrenches: ``warm`` accepts only
    when its mixture meets every facet of the group, and a cut is a valid inequality
    for every member (a convex combination of the group's facets), so it rejects
    only non-members.
    """

    warm: NDArray[np.float64]
    warm_set: NDArray[np.bool_]
    cuts: NDArray[np.float64]
    cut_bounds: NDArray[np.float64]
    cut_next: NDArray[np.int64]
    key: int | None = None

    @classmethod
    def empty(cls, groups: int, extremes: int, dim: int, key: int | None = None) -> GameCache:
        """A cache with nothing learnt, for ``groups`` groups of ``extremes`` x ``dim`` wrenches
        (and the bounds of fingerprint ``key``)."""
        return cls(np.zeros((groups, extremes)), np.zeros(groups, dtype=np.bool_),
                   np.zeros((GAME_CUTS, dim)), np.zeros(GAME_CUTS), np.zeros(2, dtype=np.int64),
                   key)

    def fits(self, groups: int, extremes: int, dim: int, key: int | None = None) -> bool:
        """Whether this cache was made for candidates of this shape and, with ``key``, for
        the bounds of that fingerprint."""
        return (self.warm.shape == (groups, extremes) and self.cuts.shape[1] == dim
                and (key is None or self.key == key))


def decide_candidates(
    yt: NDArray[np.float64],
    rows: NDArray[np.int64],
    screen_normals: NDArray[np.float64],
    screen_bounds: NDArray[np.float64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    hint: NDArray[np.int64],
    recent: NDArray[np.int64],
    cache: GameCache | None = None,
    max_pivots: int = GAME_PIVOTS,
    normals_t: NDArray[np.float64] | None = None,
    low: NDArray[np.float32] | None = None,
    low_bounds: NDArray[np.float32] | None = None,
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Membership of candidates ``rows``, compiled: screening, vertex certificates, games.

    Per candidate: the screening facets, the latest rejecting facets and kept facet
    mixtures (a reject when every extreme fails one); the vertex test of every group
    (a group is certified when one extreme meets all its facets); for the groups
    left, a guessed mixture of the extremes (the group's last certifying ``alpha``,
    midpoints, centre), then the game matrix ``A[j, h] = n_h . Y_j - b_h`` (a facet
    whose column is all negative rejects) and its simplex (:func:`solve_games`' loop).

    Parameters
    ----------
    yt : ndarray, shape (D, L, S)
        Component-major wrenches of all candidates.
    rows : ndarray of int, shape (n,)
        The candidates to decide (columns of ``yt``).
    screen_normals : ndarray, shape (k, D)
        Screening facets, tried first, in order.
    screen_bounds : ndarray, shape (k,)
        Their bounds ``b_h + threshold``.
    normals : ndarray, shape (R, D)
        Every group's facets, one group after another.
    bounds : ndarray, shape (R,)
        Their bounds ``b_h + threshold``.
    starts, ends : ndarray of int, shape (G,)
        Rows ``starts[g]:ends[g]`` of ``normals`` form group ``g``.
    hint : ndarray of int, shape (G,)
        Extreme tried first per group; updated in place (speed only).
    recent : ndarray of int, shape (m,)
        Rows of ``normals`` that rejected the latest candidates, most recent
        first, ``-1`` for none; updated in place (speed only).
    cache : GameCache, optional
        The contact's guesses from earlier calls; updated in place (speed only).
    max_pivots : int
        Simplex pivots per game.
    normals_t : ndarray, shape (D, R), optional
        ``normals`` component major (made here when not given).
    low : ndarray of float32, shape (D, R), optional
        :func:`low_precision` of ``normals_t`` (made here when not given).
    low_bounds : ndarray of float32, shape (R,), optional
        :func:`bounds_up` of ``bounds`` (made here when not given).

    Returns
    -------
    status : ndarray of int8, shape (n,)
        1 accepted by a vertex per group, 2 accepted with games, -1 rejected by one
        facet or facet mixture, -2 rejected by a game, 0 open (games undecided).
    need : ndarray of bool, shape (n, G)
        For the open candidates, the groups whose game is undecided.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    status = np.zeros(len(rows), dtype=np.int8)
    need = np.zeros((len(rows), len(starts)), dtype=np.bool_)
    none = np.zeros(0, dtype=np.int64)
    dim, big_l, _ = yt.shape
    if cache is None or not cache.fits(len(starts), big_l, dim):
        cache = GameCache.empty(len(starts), big_l, dim)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    normals_t = np.ascontiguousarray(np.transpose(normals) if normals_t is None else normals_t,
                                     dtype=np.float64)
    bounds = np.ascontiguousarray(bounds, dtype=np.float64)
    _jit(_decide_py)(
        np.ascontiguousarray(yt, dtype=np.float64), rows, len(rows),
        np.ascontiguousarray(screen_normals, dtype=np.float64),
        np.ascontiguousarray(screen_bounds, dtype=np.float64), normals, normals_t,
        low_precision(normals_t) if low is None else low,
        bounds_up(bounds, normals_t) if low_bounds is None else low_bounds, bounds,
        np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(ends, dtype=np.int64),
        hint, recent, int(max_pivots), cache.warm, cache.warm_set, cache.cuts, cache.cut_bounds,
        cache.cut_next, status, need, none, none, np.zeros(0, dtype=np.int8),
        _decide_work(big_l, dim, starts, ends))
    return status, need


@dataclass
class JointGrowth:
    """What :func:`grow_all_candidates` keeps per contact between its calls (one growth of
    ``N`` contacts over ``S`` candidates, ``G`` groups at most per contact, ``L`` extremes).

    Attributes
    ----------
    states : ndarray of int8, shape (N, S)
        -1 undecided, 0 outside, 1 member, 2 open (games left undecided).
    members : ndarray of bool, shape (N, S)
        The members reached.
    queues : ndarray of int, shape (N, S)
        Each call's candidates, in the order decided (``counts[n]`` of row ``n``).
    statuses : ndarray of int8, shape (N, S)
        Their statuses, as :func:`decide_candidates` gives them (3: a known member).
    counts : ndarray of int, shape (N,)
    hist : ndarray of int, shape (N, 6)
        Candidates reached per status ``-2 .. 3`` (column ``status + 2``), over all calls.
    hints, recents, warms, warm_sets, cuts, cut_bounds, cut_nexts : ndarray
        Each contact's hint, recent facets and :class:`GameCache` arrays (speed only).
    """

    states: NDArray[np.int8]
    members: NDArray[np.bool_]
    queues: NDArray[np.int64]
    statuses: NDArray[np.int8]
    counts: NDArray[np.int64]
    hist: NDArray[np.int64]
    hints: NDArray[np.int64]
    recents: NDArray[np.int64]
    warms: NDArray[np.float64]
    warm_sets: NDArray[np.bool_]
    cuts: NDArray[np.float64]
    cut_bounds: NDArray[np.float64]
    cut_nexts: NDArray[np.int64]

    @classmethod
    def empty(cls, contacts: int, candidates: int, groups: int, extremes: int, dim: int,
              recent: int) -> JointGrowth:
        """Nothing decided or learnt yet, for these sizes (``recent`` facets kept per contact)."""
        n, s = contacts, candidates
        return cls(np.full((n, s), -1, dtype=np.int8), np.zeros((n, s), dtype=np.bool_),
                   np.empty((n, s), dtype=np.int64), np.zeros((n, s), dtype=np.int8),
                   np.zeros(n, dtype=np.int64), np.zeros((n, 6), dtype=np.int64),
                   np.zeros((n, groups), dtype=np.int64), np.full((n, recent), -1, dtype=np.int64),
                   np.zeros((n, groups, extremes)), np.zeros((n, groups), dtype=np.bool_),
                   np.zeros((n, GAME_CUTS, dim)), np.zeros((n, GAME_CUTS)),
                   np.zeros((n, 2), dtype=np.int64))

    def rows(self, start: int, stop: int) -> JointGrowth:
        """Contacts ``start:stop``: views of every array (writes reach ``self``), so that
        separate ranges can be grown at the same time without sharing an element."""
        return JointGrowth(*(getattr(self, f.name)[start:stop] for f in fields(self)))


def grow_all_candidates(
    yt: NDArray[np.float64],
    n_start: NDArray[np.int64],
    indptr: NDArray[np.int64],
    indices: NDArray[np.int64],
    normals: NDArray[np.float64],
    normals_t: NDArray[np.float64],
    bounds: NDArray[np.float64],
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    growth: JointGrowth,
    max_pivots: int = GAME_PIVOTS,
    low: NDArray[np.float32] | None = None,
    low_bounds: NDArray[np.float32] | None = None,
) -> NDArray[np.bool_]:
    """Decide candidates breadth-first over a graph for every contact, in one compiled call:
    only the members reached and their neighbours are decided, one at a time in the order
    found.

    Contact ``n`` grows from the first ``n_start[n]`` entries of ``growth.queues[n]`` (none:
    nothing is done for it), with its own facets: groups ``starts[n, g]:ends[n, g]`` of the
    rows of ``normals`` (an empty group, ``starts == ends``, pads a contact with fewer groups
    and is met by every candidate), its own hint, recent facets and game cache (rows of
    ``growth``). The decisions are those of :func:`decide_candidates` (the same loop) on
    the contact's own facets. Every member decided (or known, state 1) adds its
    neighbours: undecided ones (state -1) are decided, known members are added undecided
    (status 3); neighbours of candidates left open (games undecided, state 2) are not
    added, so the caller resolves those and grows again from the members among them.
    ``growth`` is updated in place (states, members, queues, statuses, counts, hist).

    Parameters
    ----------
    yt : ndarray, shape (D, L, S)
        Component-major wrenches of every candidate (graph node), shared by the contacts.
    n_start : ndarray of int, shape (N,)
    indptr, indices : ndarray of int
        The graph on the S candidates, CSR (symmetric).
    normals : ndarray, shape (R, D)
        Every contact's groups of facets, one after another.
    normals_t : ndarray, shape (D, R)
        The same, component major (contiguous).
    bounds : ndarray, shape (R,)
        Their bounds ``b_h + threshold``.
    starts, ends : ndarray of int, shape (N, G)
    growth : JointGrowth
    max_pivots : int
        Simplex pivots per game.
    low : ndarray of float32, shape (D, R), optional
        :func:`low_precision` of ``normals_t`` (made here when not given).
    low_bounds : ndarray of float32, shape (R,), optional
        :func:`bounds_up` of ``bounds`` (made here when not given).

    Returns
    -------
    need : ndarray of bool, shape (N, S, G)
        For the open candidates of this call (status 0, row ``n`` of ``growth.queues``), the
        groups whose game is undecided.
    """
    dim, big_l, s = yt.shape
    n = len(n_start)
    need = np.zeros((n, s, starts.shape[1]), dtype=np.bool_)
    normals_t = np.ascontiguousarray(normals_t, dtype=np.float64)
    bounds = np.ascontiguousarray(bounds, dtype=np.float64)
    work = _decide_work(big_l, dim, starts, ends, s)
    _jit(_grow_all_py)(
        np.ascontiguousarray(yt, dtype=np.float64), np.ascontiguousarray(n_start, dtype=np.int64),
        np.ascontiguousarray(indptr, dtype=np.int64),
        np.ascontiguousarray(indices, dtype=np.int64), growth.states, growth.queues,
        growth.statuses, need, growth.members, growth.counts, growth.hist,
        np.ascontiguousarray(normals, dtype=np.float64), normals_t,
        low_precision(normals_t) if low is None else low,
        bounds_up(bounds, normals_t) if low_bounds is None else low_bounds, bounds,
        np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(ends, dtype=np.int64),
        growth.hints, growth.recents, int(max_pivots), growth.warms, growth.warm_sets,
        growth.cuts, growth.cut_bounds, growth.cut_nexts, work)
    return need


def solve_games(
    yt: NDArray[np.float64],
    rows: NDArray[np.int64],
    groups: NDArray[np.int64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    max_pivots: int = GAME_PIVOTS,
) -> NDArray[np.int8]:
    """The game of each (candidate ``rows[q]``, group ``groups[q]``) pair, compiled.

    The games of :func:`decide_candidates` on their own (same loops, no guesses
    from earlier candidates): the midpoints and centre, the game matrix (a facet
    whose column is all negative rejects), the simplex. Arguments as for
    :func:`decide_candidates`; the pairs of one candidate must be consecutive.
    Returns, shape (n,), 1 where a checked ``alpha`` certifies the group (value >=
    0), -1 where a checked facet mixture rejects the candidate (value < 0; its
    later pairs are then skipped and get -1 too), 0 where neither was found within
    ``max_pivots`` pivots (an optimum within rounding of 0, or a stall).
    """
    out = np.zeros(len(rows), dtype=np.int8)
    normals = np.asarray(normals, dtype=np.float64)
    normals_t = np.ascontiguousarray(np.transpose(normals))
    bounds = np.ascontiguousarray(bounds, dtype=np.float64)
    _jit(_games_py)(np.ascontiguousarray(yt, dtype=np.float64), np.ascontiguousarray(rows, dtype=np.int64),
           np.ascontiguousarray(groups, dtype=np.int64),
           np.ascontiguousarray(normals, dtype=np.float64), normals_t,
           low_precision(normals_t), bounds_up(bounds, normals_t), bounds,
           np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(ends, dtype=np.int64),
           int(max_pivots), out)
    return out


_loops: dict = {}


def compiled_loop(py_function, what: str):  # noqa: ANN001, ANN201
    """``py_function``, a self-contained loop of another module (it calls no other compiled
    function), compiled by numba without the GIL and cached on disk; one dispatcher per
    module and name. Without numba raises :class:`RuntimeError` naming ``what``."""
    key = (py_function.__module__, py_function.__qualname__)
    fn = _loops.get(key)
    if fn is None:
        if not HAVE_NUMBA:
            raise RuntimeError(f"the compiled {what} needs numba; {install_hint('fast')}")
        import numba

        fn = _loops[key] = numba.njit(cache=True, nogil=True)(py_function)
    return fn


def compiled(py_function):  # noqa: ANN001, ANN201
    """``py_function`` compiled by numba like this module's loops (on first use, cached on disk).

    For the compiled loops of other modules (e.g. :mod:`.cells_kernel`); raises
    :class:`RuntimeError` without numba, so callers check :func:`kernel_enabled` first.
    """
    return _jit(py_function)

"""A compiled kernel (numba) for the screening and vertex certificates of membership.

The numpy path of :func:`~exgrasp.core.membership.decide.decide_prepared` computes
every product ``n_h . Y_j(c)`` of a surviving candidate (all ``R`` facets x ``L``
extremes) before it reduces them. A loop can stop early: a screening facet stops
at the first extreme that meets it, a group's vertex test stops at the first
facet an extreme fails, and the next extreme is tried only then. The decisions
are the same certificates as the numpy path's (see ``decide.py``):

* reject when one facet ``h`` has ``max_j n_h . Y_j(c) < b_h + threshold``;
* a group is certified when one extreme ``j`` meets all its facets;
* the candidate is accepted when every group is, and otherwise its uncertified
  groups go to the games (the caller builds them), unless a facet rejects it.

Products are summed in component order without ``fastmath`` (no reassociation),
so they differ from the BLAS products of the numpy path by the rounding of one
6-term dot product, far below the positive acceptance tolerance that every bound
``b_h`` carries (``Family.acceptance``); the tests check that both paths decide
seeded random families identically.

numba is optional (the ``fast`` extra). Without it, or with the environment
variable ``EXGRASP_KERNEL=numpy``, :func:`kernel_enabled` is false and the numpy
path runs. The first call compiles the kernel (cached on disk, ``cache=True``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
from collections.abc import Iterator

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


def _certify_py(yt, rows, snorm, sbnd, norm, bnd, starts, ends, hint, recent, status, need):  # noqa: PLR0912
    """The loop (plain Python source; compiled by numba below).

    ``status[i]``: 1 accepted (every group by a vertex), -1 rejected, 0 games needed
    for the groups ``g`` with ``need[i, g]``. ``hint[g]``: the extreme tried first
    for group ``g`` (the last that certified it; only the order of the tries).
    """
    dim, big_l, _ = yt.shape
    n_groups = len(starts)
    y = np.empty((big_l, dim))
    failed = np.empty(big_l, dtype=np.int64)
    for i in range(len(rows)):
        s = rows[i]
        for j in range(big_l):
            for k in range(dim):
                y[j, k] = yt[k, j, s]
        dead = False
        for h in range(len(sbnd)):
            alive = False
            for j in range(big_l):
                v = 0.0
                for k in range(dim):
                    v += snorm[h, k] * y[j, k]
                if v >= sbnd[h]:
                    alive = True
                    break
            if not alive:
                dead = True
                break
        if not dead:
            # the facets that rejected the last candidates (neighbours often share one)
            for m in range(len(recent)):
                h = recent[m]
                if h < 0:
                    break
                alive = False
                for j in range(big_l):
                    v = 0.0
                    for k in range(dim):
                        v += norm[h, k] * y[j, k]
                    if v >= bnd[h]:
                        alive = True
                        break
                if not alive:
                    dead = True
                    for t in range(m, 0, -1):
                        recent[t] = recent[t - 1]
                    recent[0] = h
                    break
        if dead:
            status[i] = -1
            continue
        games = False
        for g in range(n_groups):
            found = False
            for t in range(big_l):
                j = (hint[g] + t) % big_l
                ok = True
                for h in range(starts[g], ends[g]):
                    v = 0.0
                    for k in range(dim):
                        v += norm[h, k] * y[j, k]
                    if v < bnd[h]:
                        ok = False
                        failed[t] = h
                        break
                if ok:
                    found = True
                    hint[g] = j
                    break
            if found:
                continue
            # no vertex certifies the group: a facet of it that every extreme fails rejects;
            # first the facets that stopped the vertex tests, then all of them
            for t in range(big_l):
                h = failed[t]
                alive = False
                for j in range(big_l):
                    v = 0.0
                    for k in range(dim):
                        v += norm[h, k] * y[j, k]
                    if v >= bnd[h]:
                        alive = True
                        break
                if not alive:
                    dead = True
                    for m in range(len(recent) - 1, 0, -1):
                        recent[m] = recent[m - 1]
                    recent[0] = h
                    break
            if dead:
                break
            for h in range(starts[g], ends[g]):
                alive = False
                for j in range(big_l):
                    v = 0.0
                    for k in range(dim):
                        v += norm[h, k] * y[j, k]
                    if v >= bnd[h]:
                        alive = True
                        break
                if not alive:
                    dead = True
                    for t in range(len(recent) - 1, 0, -1):
                        recent[t] = recent[t - 1]
                    recent[0] = h
                    break
            if dead:
                break
            need[i, g] = True
            games = True
        if dead:
            status[i] = -1
            for g in range(n_groups):
                need[i, g] = False
        elif games:
            status[i] = 0
        else:
            status[i] = 1


def _games_py(yt, rows, gidx, normals, bnd, starts, ends, max_pivots, out):  # noqa: PLR0912, PLR0915
    """Matrix games of (candidate ``rows[q]``, group ``gidx[q]``) pairs (plain Python source).

    ``out[q]``: 1 when a simplex point ``alpha`` meets every facet of the group
    (``min_h (alpha A)_h >= 0``), -1 when a facet mixture ``lambda`` has
    ``max_j (A lambda)_j < 0``, 0 when neither was found (the caller decides it
    another way). ``A[j, h] = n_h . Y_j(c) - bnd_h``; both certificates are
    evaluated from ``A`` itself. The search: the midpoints of neighbouring
    extremes and the centre (checked on ``Y(c) alpha`` directly, before ``A``
    is built), then a dense tableau simplex on the game's LP,
    ``max 1.y : (A + shift) y <= 1, y >= 0`` (``L`` rows), whose basic
    ``y`` gives ``lambda`` and whose simplex multipliers give ``alpha``.
    """
    dim, big_l, _ = yt.shape
    width = 0
    for g in range(len(starts)):
        width = max(width, ends[g] - starts[g])
    y = np.empty((big_l, dim))
    a = np.empty((big_l, width))
    tab = np.empty((big_l, width + big_l))
    rhs = np.empty(big_l)
    obj = np.empty(width + big_l)
    basis = np.empty(big_l, dtype=np.int64)
    alpha = np.empty(big_l)
    ym = np.empty(dim)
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
        # cheap accepts first, on the wrenches themselves (no game matrix): the midpoints
        # of neighbouring extremes, then the centre, each facet checked until one fails
        dec = 0
        for t in range(big_l + 1 if big_l > 1 else 0):
            for k in range(dim):
                if t < big_l:
                    ym[k] = 0.5 * (y[t, k] + y[(t + 1) % big_l, k])
                else:
                    ym[k] = 0.0
                    for j in range(big_l):
                        ym[k] += y[j, k]
                    ym[k] /= big_l
            ok = True
            for c in range(r):
                v = 0.0
                for k in range(dim):
                    v += normals[h0 + c, k] * ym[k]
                if v < bnd[h0 + c]:
                    ok = False
                    break
            if ok:
                dec = 1
                break
        if dec != 0:
            out[q] = dec
            continue
        amin = np.inf
        amax = 0.0
        for j in range(big_l):
            for c in range(r):
                v = 0.0
                for k in range(dim):
                    v += normals[h0 + c, k] * y[j, k]
                v -= bnd[h0 + c]
                a[j, c] = v
                amin = min(amin, v)
                amax = max(amax, abs(v))
        if dec != 0 or big_l == 1:
            out[q] = dec
            continue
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
            optimal = obj[kin] >= -_REDUCED_COST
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
                    break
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
                    dec = -1
                    break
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
                    dec = 1
                    break
            if optimal:
                break
        out[q] = dec
        if dec < 0:
            rejected = s


GAME_PIVOTS = 60
_compiled: dict = {}


def _jit(py_function):  # noqa: ANN001, ANN202
    """``py_function`` compiled by numba (imported here, on first use; cached on disk)."""
    fn = _compiled.get(py_function.__name__)
    if fn is None:
        if not HAVE_NUMBA:
            raise RuntimeError(f"the compiled kernel needs numba; {install_hint('fast')}")
        import numba

        fn = numba.njit(cache=True, nogil=True)(py_function)
        _compiled[py_function.__name__] = fn
    return fn


def certify(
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
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Screening and vertex certificates of candidates ``rows``, compiled.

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
        first, ``-1`` for none; tried after the screening facets and updated in
        place (speed only).

    Returns
    -------
    status : ndarray of int8, shape (n,)
        1 accepted, -1 rejected, 0 undecided (games needed).
    need : ndarray of bool, shape (n, G)
        For the undecided, the groups no vertex certifies.
    """
    status = np.zeros(len(rows), dtype=np.int8)
    need = np.zeros((len(rows), len(starts)), dtype=np.bool_)
    _jit(_certify_py)(np.ascontiguousarray(yt, dtype=np.float64), np.ascontiguousarray(rows, dtype=np.int64),
             np.ascontiguousarray(screen_normals, dtype=np.float64),
             np.ascontiguousarray(screen_bounds, dtype=np.float64),
             np.ascontiguousarray(normals, dtype=np.float64),
             np.ascontiguousarray(bounds, dtype=np.float64),
             np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(ends, dtype=np.int64),
             hint, recent, status, need)
    return status, need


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

    Arguments as for :func:`certify`; the pairs of one candidate must be
    consecutive. Returns, shape (n,), 1 where a checked ``alpha`` certifies the
    group (value >= 0), -1 where a checked facet mixture rejects the candidate
    (value < 0; its later pairs are then skipped and get -1 too), 0 where
    neither was found within ``max_pivots`` pivots (an optimum within rounding
    of 0, or a stall).
    """
    out = np.zeros(len(rows), dtype=np.int8)
    _jit(_games_py)(np.ascontiguousarray(yt, dtype=np.float64), np.ascontiguousarray(rows, dtype=np.int64),
           np.ascontiguousarray(groups, dtype=np.int64),
           np.ascontiguousarray(normals, dtype=np.float64),
           np.ascontiguousarray(bounds, dtype=np.float64),
           np.ascontiguousarray(starts, dtype=np.int64), np.ascontiguousarray(ends, dtype=np.int64),
           int(max_pivots), out)
    return out

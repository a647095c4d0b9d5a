"""Deciding region membership for many candidates at once (eqs. 8, 30-35).

For each candidate ``c`` and each extreme ``l`` of the example contact (a
*group* of facets ``rho_{n,l}``) we decide the sign of the value of a small
matrix game,

    ``v_l(c) = max_{alpha in simplex} min_{h in rho_{n,l}} (Y(c) alpha . n_h - b_h)``,

where ``b_h`` are the family's acceptance bounds (``eps_h`` plus a positive
tolerance, see ``Family.acceptance``); ``c`` is a member iff
``min_l v_l(c) >= threshold``. Every decision rests on a certificate that is
evaluated afresh in numpy:

1. exact reject, screening: a facet ``h`` with ``max_j Y_j(c) . n_h - b_h <
   threshold`` (the best extreme already fails it, so every convex combination
   does). A few screening facets, picked greedily (set cover) on a subset and
   applied as a cascade with compaction, reject most candidates cheaply;
2. for the survivors, all facets: the same reject test, then exact accept when
   one extreme ``j`` (a vertex of the simplex) meets every constraint;
3. for what is left, a batched dense simplex method (:func:`game_bounds`) on the
   ``L + 1`` row dual of eqs. 30-34, run on all undecided games together in
   numpy. Every iteration yields a primal ``alpha`` (clipped onto the simplex)
   and a dual mixture ``lambda`` of facets; ``min_h (alpha A)_h`` is a lower
   and ``max_j (A lambda)_j`` an upper bound on ``v``, both evaluated afresh.
   A game is accepted when the lower bound reaches the threshold and rejected
   when the upper bound falls below it (weak duality: an exact certificate);
4. the rare game neither bound decides (an optimum within rounding of the
   threshold, or a simplex that stalls) goes to HiGHS, batched block-diagonal;
   an accept there counts only if its ``alpha``, projected onto the simplex,
   meets every constraint when re-evaluated.

So the answers are those of an exact LP, with accepts always certified by an
``alpha`` that was checked. The frictionless case (``L = 1``) is always decided
by stage 1 or 2 (eq. 35).

Layout: candidates are held component-major, ``(D, L, S)``, and products with
the facets are ``(R, L, S)`` blocks of a few MiB, so every reduction runs over
contiguous candidates and stays in cache. The products are tiny GEMMs
(inner dimension ``D = 6``), for which BLAS threads only cost: the public
entry points run them single-threaded (:func:`single_threaded_blas`).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.optimize import linprog

_CHUNK_BYTES = 2 * 2**20
_TRAIN = 256
_TRAIN2 = 128
_GUESS_VOTES = 16
_SCREEN_MAX = 32
_SCREEN_COVER = 0.998
_SCREEN_MIN_CANDIDATES = 256
_GAME_ITER = 60
_GAME_REFRESH = 12
_GAME_DIRECT = 24
_GAME_ROUNDS = 12
_GAME_ADD = 6
_GAME_MERGE = 1500

_local = threading.local()


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run BLAS on one thread inside the block (re-entrant; a no-op without threadpoolctl).

    The membership products are GEMMs with inner dimension 6; OpenBLAS threads
    make them up to 30 times slower on a busy machine.
    """
    if getattr(_local, "depth", 0):
        _local.depth += 1
        try:
            yield
        finally:
            _local.depth -= 1
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional speed-up
        limiter: contextlib.AbstractContextManager = contextlib.nullcontext()
    else:
        limiter = threadpool_limits(1, user_api="blas")
    _local.depth = 1
    try:
        with limiter:
            yield
    finally:
        _local.depth = 0


@dataclass
class MembershipStats:
    """How the decisions were reached (for reports and benchmarks).

    ``candidates = rejected_fast + accepted_fast + lp``: ``lp`` counts the
    candidates that needed a linear program (the batched simplex of
    :func:`game_bounds` or HiGHS), ``highs`` those of them that reached HiGHS,
    ``by_cells`` the fast decisions made for whole planar cells at once.
    """

    candidates: int = 0
    rejected_fast: int = 0
    accepted_fast: int = 0
    lp: int = 0
    lp_accepted: int = 0
    highs: int = 0
    by_cells: int = 0

    def add(self, other: MembershipStats) -> None:
        for k in ("candidates", "rejected_fast", "accepted_fast", "lp", "lp_accepted", "highs",
                  "by_cells"):
            setattr(self, k, getattr(self, k) + getattr(other, k))


@dataclass
class Screen:
    """What a contact's decisions learn to go faster; never changes a decision.

    Filled on the first large batch :func:`decide_membership` sees and reused
    for later batches of the same contact (pass the same object).

    Attributes
    ----------
    first : ndarray of int or None
        Facets (rows of the contact's ``normals``) that reject most candidates,
        most useful first.
    second : ndarray of int or None
        Facets that reject most of the candidates ``first`` lets through.
    guess : ndarray of int or None
        Per group, the extreme ``j`` that most often certifies it alone.
    """

    first: NDArray[np.int64] | None = None
    second: NDArray[np.int64] | None = None
    guess: NDArray[np.int64] | None = None


# --------------------------------------------------------------------------- LPs


def lp_margins(blocks: NDArray[np.float64]) -> NDArray[np.float64]:
    """Certified ``max_alpha min_h (A alpha)_h`` lower bounds for each block, by HiGHS.

    Parameters
    ----------
    blocks : ndarray, shape (B, L, R)
        ``A[b, j, h] = Y_j(c_b) . n_h - eps_h``.

    Returns
    -------
    ndarray, shape (B,)
        ``min_h (alpha* A)_h`` re-evaluated in numpy at the LP's ``alpha*``
        projected onto the simplex: a value any accept can rely on.
    """
    b, big_l, r = blocks.shape
    nv = big_l + 1
    # variables per block: alpha_0..alpha_{L-1}, t ; minimise -sum t
    c = np.zeros(b * nv)
    c[big_l::nv] = -1.0
    # rows: t - sum_j A[b,j,h] alpha_j <= 0
    rows = np.repeat(np.arange(b * r), nv)
    base = (np.arange(b) * nv)[:, None, None]
    cols = np.broadcast_to(base + np.arange(nv)[None, None, :], (b, r, nv)).reshape(-1)
    vals = np.concatenate(
        [-np.transpose(blocks, (0, 2, 1)), np.ones((b, r, 1))], axis=2
    ).reshape(-1)
    a_ub = sparse.csr_matrix((vals, (rows, cols)), shape=(b * r, b * nv))
    eq_rows = np.repeat(np.arange(b), big_l)
    eq_cols = (np.arange(b)[:, None] * nv + np.arange(big_l)[None, :]).reshape(-1)
    a_eq = sparse.csr_matrix((np.ones(b * big_l), (eq_rows, eq_cols)), shape=(b, b * nv))
    span = float(np.abs(blocks).max()) + 1.0
    bounds = np.zeros((b * nv, 2))
    bounds[:, 1] = np.inf
    bounds[big_l::nv] = (-2 * span, 2 * span)
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(b * r), A_eq=a_eq, b_eq=np.ones(b),
                  bounds=bounds, method="highs")
    if res.x is None:  # pragma: no cover - HiGHS failed: decide nothing, reject all
        return np.full(b, -np.inf)
    alpha = np.clip(res.x.reshape(b, nv)[:, :big_l], 0.0, None)
    total = alpha.sum(axis=1, keepdims=True)
    alpha = np.where(total > 0, alpha / np.where(total > 0, total, 1.0), 1.0 / big_l)
    return np.einsum("bj,bjh->bh", alpha, blocks).min(axis=1)


def _simplex_point(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows clipped to ``>= 0`` and scaled to sum 1 (uniform where nothing is left)."""
    x = np.clip(x, 0.0, None)
    total = x.sum(axis=-1, keepdims=True)
    ok = total > 0
    return np.where(ok, x / np.where(ok, total, 1.0), 1.0 / x.shape[-1])


def _simplex_game(
    a: NDArray[np.float64], max_iter: int, stop_on_lower: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Batched dense simplex on ``min s : A lambda <= s 1, lambda in simplex``.

    Returns ``lower``, ``upper`` (as :func:`game_bounds`, on these columns)
    and the simplex point ``alpha`` (B, L) of the last basis of each game.
    A game stops when ``upper < 0``, at its optimum, after ``max_iter``
    pivots, or (``stop_on_lower``) when ``lower >= 0``.
    """
    nb, big_l, r = a.shape
    m = big_l + 1
    # starting bounds: best vertex alpha = e_j, best single facet lambda = e_h
    vmin = a.min(axis=2)
    jbest = vmin.argmax(axis=1)
    lower = vmin[np.arange(nb), jbest]
    alpha_out = np.zeros((nb, big_l))
    alpha_out[np.arange(nb), jbest] = 1.0
    colmax = a.max(axis=1)
    h0 = colmax.argmin(axis=1)
    upper = colmax[np.arange(nb), h0]
    open_ = upper >= 0
    if stop_on_lower:
        open_ &= lower < 0
    act = np.flatnonzero(open_)
    if len(act) == 0 or big_l == 1:
        return lower, upper, alpha_out
    # basis positions: 0 -> s (free, stays basic), 1 -> lambda_h0, 2.. -> slacks j != j*
    # column ids: 0..r-1 lambda_h, r..r+L-1 slack_j, r+L -> s
    aa = a[act]
    k = len(act)
    ar = np.arange(k)
    jstar = aa[ar, :, h0[act]].argmax(axis=1)
    slack_rows = np.array([[j for j in range(big_l) if j != js] for js in range(big_l)])
    basis = np.empty((k, m), dtype=np.int64)
    basis[:, 0] = r + big_l
    basis[:, 1] = h0[act]
    basis[:, 2:] = r + slack_rows[jstar]
    scale = float(np.abs(aa).max()) + 1.0
    rc_tol = 1e-12 * scale
    piv_tol = 1e-11 * scale

    def columns(sub: NDArray[np.float64], cols: NDArray[np.int64]) -> NDArray[np.float64]:
        """Constraint-matrix columns ``cols`` (k, c) of each game: (k, m, c)."""
        kk, cc = cols.shape
        out = np.zeros((kk, m, cc))
        is_lam = cols < r
        lam_cols = np.where(is_lam, cols, 0)
        gathered = np.take_along_axis(sub, lam_cols[:, None, :], axis=2)  # (k, L, c)
        out[:, :big_l, :] = np.where(is_lam[:, None, :], gathered, 0.0)
        out[:, big_l, :] = is_lam
        is_slack = (cols >= r) & (cols < r + big_l)
        jj = np.where(is_slack, cols - r, 0)
        rows_k, cols_c = np.nonzero(is_slack)
        out[rows_k, jj[rows_k, cols_c], cols_c] = 1.0
        is_s = cols == r + big_l
        out[:, :big_l, :] -= is_s[:, None, :]
        return out

    def refresh(sub: NDArray[np.float64], bas: NDArray[np.int64]):
        mat = columns(sub, bas)
        try:
            inv = np.linalg.inv(mat)
        except np.linalg.LinAlgError:
            inv = np.linalg.pinv(mat)
        return inv, inv[:, :, big_l].copy()

    binv, xb = refresh(aa, basis)
    idx = act
    lo = lower[act].copy()
    up = upper[act].copy()
    al = alpha_out[act].copy()

    def retire(mask: NDArray[np.bool_]) -> None:
        lower[idx[mask]] = lo[mask]
        upper[idx[mask]] = up[mask]
        alpha_out[idx[mask]] = al[mask]

    for it in range(max_iter):
        if it and it % _GAME_REFRESH == 0:
            binv, xb = refresh(aa, basis)
        y = binv[:, 0, :]
        alpha_raw = -y[:, :big_l]
        prod = np.matmul(alpha_raw[:, None, :], aa)[:, 0]  # (k, R)
        rc_lam = prod - y[:, big_l : big_l + 1]
        # primal certificate: where alpha_raw >= 0 it is a simplex point up to its sum
        total = alpha_raw.sum(axis=1)
        feasible = (alpha_raw >= 0).all(axis=1) & (total > 0)
        if feasible.any():
            safe = np.where(feasible, total, 1.0)
            lo_new = np.where(feasible, prod.min(axis=1) / safe, -np.inf)
            better = lo_new > lo
            lo = np.where(better, lo_new, lo)
            al = np.where(better[:, None], alpha_raw / safe[:, None], al)
        # dual certificate, where the basis claims an objective s below zero
        claim = xb[:, 0] < 1e-9 * scale
        if claim.any():
            c_idx = np.flatnonzero(claim)
            bas = basis[c_idx]
            lam_w = np.where(bas < r, np.clip(xb[c_idx], 0.0, None), 0.0)
            tot = lam_w.sum(axis=1, keepdims=True)
            good = tot[:, 0] > 0
            lam_w = lam_w / np.where(tot > 0, tot, 1.0)
            gathered = np.take_along_axis(aa[c_idx], np.where(bas < r, bas, 0)[:, None, :], axis=2)
            mix = np.matmul(gathered, lam_w[:, :, None])[:, :, 0].max(axis=1)
            up[c_idx] = np.where(good, np.minimum(up[c_idx], mix), up[c_idx])
        # entering column: most negative reduced cost
        rc = np.concatenate([rc_lam, alpha_raw], axis=1)
        rc[ar[:, None], basis[:, 1:]] = np.inf  # basic columns (s stays at position 0)
        q = rc.argmin(axis=1)
        optimal = rc[ar, q] >= -rc_tol
        if optimal.any():  # the final alpha of an optimal basis is the one to return
            al = np.where(optimal[:, None], _simplex_point(alpha_raw), al)
        done = (up < 0) | optimal
        if stop_on_lower:
            done |= lo >= 0
        if np.any(done):
            retire(done)
            keep = ~done
            idx, aa, basis, binv, xb, lo, up, al, q = (
                v[keep] for v in (idx, aa, basis, binv, xb, lo, up, al, q))
            k = len(idx)
            ar = np.arange(k)
            if k == 0:
                break
        col = np.zeros((k, m))
        lam = q < r
        col[lam, :big_l] = aa[ar[lam], :, q[lam]]
        col[lam, big_l] = 1.0
        col[ar[~lam], q[~lam] - r] = 1.0
        d = np.matmul(binv, col[:, :, None])[:, :, 0]
        ratio = np.where(d[:, 1:] > piv_tol, np.clip(xb[:, 1:], 0.0, None) / np.where(
            d[:, 1:] > piv_tol, d[:, 1:], 1.0), np.inf)
        rpos = ratio.argmin(axis=1) + 1
        stuck = ~np.isfinite(ratio[ar, rpos - 1])
        if np.any(stuck):  # unbounded in floating point: keep the bounds found
            retire(stuck)
            keep = ~stuck
            idx, aa, basis, binv, xb, lo, up, al, q, d, rpos = (
                v[keep] for v in (idx, aa, basis, binv, xb, lo, up, al, q, d, rpos))
            k = len(idx)
            ar = np.arange(k)
            if k == 0:
                break
        piv = d[ar, rpos]
        row = binv[ar, rpos] / piv[:, None]
        xr = xb[ar, rpos] / piv
        binv -= d[:, :, None] * row[:, None, :]
        binv[ar, rpos] = row
        xb -= d * xr[:, None]
        xb[ar, rpos] = xr
        basis[ar, rpos] = q
    if len(idx):
        retire(np.ones(len(idx), dtype=bool))
    return lower, upper, alpha_out


def game_bounds(
    blocks: NDArray[np.float64], max_iter: int = _GAME_ITER
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Certified bounds on the values of many small matrix games, by a batched simplex.

    The value is ``v_b = max_{alpha in simplex} min_h (alpha A_b)_h`` (eqs. 30-34
    with the bounds moved into ``A``). The simplex works on its dual,
    ``min s : A lambda <= s 1, lambda in simplex`` (``L + 1`` rows, the basis is
    ``(L+1) x (L+1)``), for all games at once; a game leaves the batch as soon
    as its bounds have the same sign. With many columns it works on a few at a
    time (column generation): the restricted game's ``lambda`` bounds the full
    game from above, its ``alpha``, evaluated on every column, bounds it from
    below, and the columns ``alpha`` fails worst join the working set.

    Parameters
    ----------
    blocks : ndarray, shape (B, L, R)
        ``A[b, j, h]``: extreme ``j`` against constraint ``h``, threshold
        already subtracted.
    max_iter : int
        Pivots per game and round before giving up (the bounds found so far
        are kept).

    Returns
    -------
    lower, upper : ndarray, shape (B,)
        ``lower = min_h (alpha A)_h`` at the best simplex point ``alpha`` met,
        ``upper = max_j (A lambda)_j`` at the best facet mixture ``lambda``
        met; both evaluated from ``A`` itself, so ``lower <= v <= upper`` up
        to the rounding of one dot product. A game with ``lower >= 0`` has
        value ``>= 0``; one with ``upper < 0`` has value ``< 0``.
    """
    a = np.ascontiguousarray(blocks, dtype=np.float64)
    nb, big_l, r = a.shape
    if nb == 0:
        return np.full(0, -np.inf), np.full(0, np.inf)
    if big_l > 2:
        # cheap accepts first: midpoints of neighbouring extremes and the centre
        fixed = np.zeros((big_l + 1, big_l))
        for j in range(big_l):
            fixed[j, j] = fixed[j, (j + 1) % big_l] = 0.5
        fixed[big_l] = 1.0 / big_l
        best = np.matmul(fixed, a).min(axis=2).max(axis=1)  # (B,)
        easy = best >= 0
        if easy.any():
            lower = np.full(nb, -np.inf)
            upper = np.full(nb, np.inf)
            lower[easy] = best[easy]
            rest = np.flatnonzero(~easy)
            if len(rest):
                lo, up = game_bounds_core(a[rest], max_iter)
                lower[rest], upper[rest] = lo, up
            return lower, upper
    return game_bounds_core(a, max_iter)


def game_bounds_core(
    a: NDArray[np.float64], max_iter: int = _GAME_ITER
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`game_bounds` without the fixed simplex points tried first."""
    nb, big_l, r = a.shape
    if big_l == 1 or r <= _GAME_DIRECT:
        lower, upper, _ = _simplex_game(a, max_iter, True)
        return lower, upper
    ar = np.arange(nb)
    # start: for each extreme its worst column, and the best single column for lambda
    vmin_cols = a.argmin(axis=2)  # (B, L)
    lower = a[ar[:, None], np.arange(big_l)[None, :], vmin_cols].max(axis=1)
    colmax = a.max(axis=1)
    h0 = colmax.argmin(axis=1)
    upper = colmax[ar, h0]
    work = np.concatenate([vmin_cols, h0[:, None]], axis=1)
    idx = np.flatnonzero((lower < 0) & (upper >= 0))
    work = work[idx]
    for _ in range(_GAME_ROUNDS):
        if not len(idx):
            break
        sub = a[idx]
        restricted = np.take_along_axis(sub, work[:, None, :], axis=2)  # (k, L, w)
        _, up_w, alpha = _simplex_game(restricted, max_iter, False)
        upper[idx] = np.minimum(upper[idx], up_w)  # a mixture of real columns
        vals = np.matmul(alpha[:, None, :], sub)[:, 0]  # (k, R)
        lower[idx] = np.maximum(lower[idx], vals.min(axis=1))
        keep = (lower[idx] < 0) & (upper[idx] >= 0)
        idx, work, vals = idx[keep], work[keep], vals[keep]
        if not len(idx):
            break
        add = min(_GAME_ADD, r)
        new = np.argpartition(vals, add - 1, axis=1)[:, :add]
        work = np.concatenate([work, new], axis=1)
        if work.shape[1] >= r:  # the working set is as big as the game: solve it whole
            lo, up, _ = _simplex_game(a[idx], max_iter, True)
            lower[idx] = np.maximum(lower[idx], lo)
            upper[idx] = np.minimum(upper[idx], up)
            break
    return lower, upper


# --------------------------------------------------------------------------- constraints


@dataclass(frozen=True, eq=False)
class ConstraintSet:
    """The facets of one contact, ordered group by group for fast reductions.

    Attributes
    ----------
    normals : ndarray, shape (U, D)
        The union of the contact's ``rho_{n,l}``.
    bounds : ndarray, shape (U,)
        ``b_h`` (acceptance bounds).
    groups : list of ndarray of int
        Positions of each group's facets among the U rows.
    ordered_normals : ndarray, shape (R, D)
        ``normals`` of every group, one group after another (``R = sum R_g``).
    ordered_bounds : ndarray, shape (R,)
    starts : ndarray of int, shape (G,)
        Where each group begins among the R rows.
    """

    normals: NDArray[np.float64]
    bounds: NDArray[np.float64]
    groups: list[NDArray[np.int64]]
    ordered_normals: NDArray[np.float64]
    ordered_bounds: NDArray[np.float64]
    starts: NDArray[np.int64]

    @classmethod
    def of(cls, normals: NDArray[np.float64], bounds: NDArray[np.float64],
           groups: list[NDArray[np.int64]]) -> ConstraintSet:
        normals = np.ascontiguousarray(normals, dtype=np.float64)
        bounds = np.ascontiguousarray(bounds, dtype=np.float64)
        order = np.concatenate(groups) if groups else np.zeros(0, dtype=np.int64)
        sizes = [len(g) for g in groups]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if groups else \
            np.zeros(0, dtype=np.int64)
        return cls(normals, bounds, list(groups), np.ascontiguousarray(normals[order]),
                   bounds[order], starts)

    def block(self, g: int) -> slice:
        """Rows of group ``g`` among the ordered rows."""
        start = int(self.starts[g])
        return slice(start, start + len(self.groups[g]))


def component_major(wrenches: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(S, L, D)`` -> contiguous ``(D, L, S)``."""
    return np.ascontiguousarray(np.transpose(wrenches, (2, 1, 0)))


def _products(normals: NDArray[np.float64], yt: NDArray[np.float64]) -> NDArray[np.float64]:
    """``P[h, j, s] = n_h . Y_j(c_s)`` for component-major ``yt`` (D, L, S): (H, L, S)."""
    d, big_l, s = yt.shape
    return np.matmul(normals, yt.reshape(d, big_l * s)).reshape(len(normals), big_l, s)


# --------------------------------------------------------------------------- screening


def screening_facets(
    wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    threshold: float = 0.0,
    seed: int = 0,
) -> NDArray[np.int64]:
    """A few facets that, between them, reject most candidates, in greedy order.

    Rejection by any one facet is an exact certificate (no convex combination
    of extremes beats the best extreme), so which facets are screened changes
    only the speed, never the decision. They are picked greedily (set cover)
    on a random subset of the candidates; the first rejects the most.

    Parameters
    ----------
    wrenches : ndarray, shape (S, L, D)
    normals : ndarray, shape (U, D)
    bounds : ndarray, shape (U,)
    threshold : float
    seed : int
        Seed of the subset.

    Returns
    -------
    ndarray of int
        Row indices into ``normals``, most useful first (at most 32).
    """
    s = len(wrenches)
    rng = np.random.default_rng(seed)
    train = wrenches[rng.choice(s, size=min(s, _TRAIN), replace=False)]
    with single_threaded_blas():
        best = _products(normals, component_major(train)).max(axis=1) - bounds[:, None]
    return greedy_cover((best < threshold).T)


def greedy_cover(rejects: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Columns of ``rejects`` (T, U) that cover most rows, greedily, most useful first."""
    chosen: list[int] = []
    open_ = rejects.any(axis=1)
    target = max(1, int(open_.sum()))
    while open_.any() and len(chosen) < _SCREEN_MAX:
        gain = rejects[open_].sum(axis=0)
        h = int(np.argmax(gain))
        if gain[h] == 0:
            break
        chosen.append(h)
        open_ &= ~rejects[:, h]
        if open_.sum() <= (1 - _SCREEN_COVER) * target:
            break
    return np.array(chosen, dtype=np.int64)


def _cascade(
    yt: NDArray[np.float64],
    normals: NDArray[np.float64],
    bounds: NDArray[np.float64],
    threshold: float,
    order: NDArray[np.int64],
    corners: int = 1,
) -> NDArray[np.int64]:
    """Items (candidates, or cells of ``corners`` consecutive candidates) no screening facet rejects.

    An item is rejected by facet ``h`` when ``max_j`` is below the bound at
    every one of its candidates. Facets are applied in blocks of 1, 2, 4, ...
    with the survivors compacted in between.
    """
    d, big_l, s = yt.shape
    items = s // corners
    alive = np.arange(items)
    start, size = 0, 1
    sub = yt
    while start < len(order) and len(alive):
        block = order[start : start + size]
        best = _products(normals[block], sub).max(axis=1)  # (k, s')
        best = best.reshape(len(block), -1, corners).max(axis=2)
        keep = ~(best < (bounds[block] + threshold)[:, None]).any(axis=0)
        alive = alive[keep]
        start += size
        size *= 2
        if start < len(order) and not keep.all():
            cand = (alive[:, None] * corners + np.arange(corners)).reshape(-1)
            sub = yt[:, :, cand]
    return alive


# --------------------------------------------------------------------------- decision


def decide_membership(
    wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    epsilon: NDArray[np.float64],
    groups: list[NDArray[np.int64]],
    threshold: float,
    stats: MembershipStats | None = None,
    screen: Screen | NDArray[np.int64] | None = None,
) -> NDArray[np.bool_]:
    """Decide ``c in W_n`` for many candidates ``c`` of one contact.

    Parameters
    ----------
    wrenches : ndarray, shape (S, L, D)
        ``Y(c)`` of each candidate, rows are extremes.
    normals : ndarray, shape (U, D)
        The facets that constrain contact n (the union of its ``rho_{n,l}``).
    epsilon : ndarray, shape (U,)
        The bounds ``b_h`` a member must meet (the family's ``acceptance``).
    groups : list of ndarray of int
        For each extreme ``l`` of the example contact with nonempty
        ``rho_{n,l}``, the positions of those facets among the U rows.
    threshold : float
        Margin a candidate must reach (> 0: only shrinks).
    stats : MembershipStats, optional
        Updated with how decisions were reached.
    screen : Screen or ndarray of int, optional
        What earlier batches of this contact learned (filled in here when
        empty and the batch is large), or just first-level screening facets
        (rows of ``normals``, most useful first, e.g. from
        :func:`screening_facets`).

    Returns
    -------
    ndarray of bool, shape (S,)
    """
    wrenches = np.asarray(wrenches, dtype=np.float64)
    st = stats if stats is not None else MembershipStats()
    cs = ConstraintSet.of(normals, epsilon, groups)
    if screen is not None and not isinstance(screen, Screen):
        screen = Screen(first=np.asarray(screen, dtype=np.int64))
    with single_threaded_blas():
        return decide_prepared(component_major(wrenches), cs, threshold, st, screen)


def decide_prepared(
    yt: NDArray[np.float64],
    cs: ConstraintSet,
    threshold: float,
    stats: MembershipStats,
    screen: Screen | None = None,
) -> NDArray[np.bool_]:
    """:func:`decide_membership` on component-major wrenches ``yt`` (D, L, S).

    For callers that decide the same candidates for several contacts (one
    transposition) and keep a :class:`Screen` per contact.
    """
    st = stats
    d, big_l, s = yt.shape
    result = np.zeros(s, dtype=bool)
    if not cs.groups:
        result[:] = True
        st.candidates += s
        st.accepted_fast += s
        return result
    if s == 0:
        return result
    if screen is None:
        screen = Screen()
    st.candidates += s
    with single_threaded_blas():
        if screen.first is None and s >= _SCREEN_MIN_CANDIDATES and len(cs.bounds) > _SCREEN_MAX:
            rng = np.random.default_rng(0)
            pick = rng.choice(s, size=min(s, _TRAIN), replace=False)
            best = _products(cs.normals, yt[:, :, pick]).max(axis=1) - cs.bounds[:, None]
            screen.first = greedy_cover((best < threshold).T)
        survivors = np.arange(s)
        if screen.first is not None and len(screen.first):
            survivors = _cascade(yt, cs.normals, cs.bounds, threshold, screen.first)
        rng = np.random.default_rng(1)
        if screen.second is None and len(survivors) >= 4 * _TRAIN2 and len(cs.bounds) > _SCREEN_MAX:
            pick = survivors[rng.choice(len(survivors), size=_TRAIN2, replace=False)]
            best = _products(cs.normals, yt[:, :, pick]).max(axis=1) - cs.bounds[:, None]
            screen.second = greedy_cover((best < threshold).T)
        if screen.second is not None and len(screen.second) and len(survivors):
            survivors = survivors[_cascade(yt[:, :, survivors], cs.normals, cs.bounds, threshold,
                                           screen.second)]
        lp_parts = []
        if screen.guess is None and big_l > 1 and len(survivors) >= 4 * _GUESS_VOTES:
            # learn each group's usual extreme on a few survivors, then use it on the rest
            first = np.zeros(len(survivors), dtype=bool)
            size = min(_TRAIN2, len(survivors) // 4)
            first[rng.choice(len(survivors), size=size, replace=False)] = True
            lp_parts.append(_decide_candidates(yt, survivors[first], cs, threshold, result, st,
                                               screen))
            survivors = survivors[~first]
        lp_parts.append(_decide_candidates(yt, survivors, cs, threshold, result, st, screen))
    lp_cand = np.concatenate(lp_parts)
    accepted = int(result.sum())
    lp_acc = int(result[lp_cand].sum())
    st.lp += len(lp_cand)
    st.lp_accepted += lp_acc
    st.accepted_fast += accepted - lp_acc
    st.rejected_fast += s - accepted - (len(lp_cand) - lp_acc)
    return result


def _decide_candidates(
    yt: NDArray[np.float64],
    rows_in: NDArray[np.int64],
    cs: ConstraintSet,
    threshold: float,
    result: NDArray[np.bool_],
    st: MembershipStats,
    screen: Screen,
) -> NDArray[np.int64]:
    """Stages 2-4 for candidates ``rows_in``; sets ``result``, returns those that needed an LP.

    With ``screen.guess``, each group is first tried with its usual extreme
    alone; candidates certified that way skip the full ``(R, L)`` products.
    """
    dim, big_l, _ = yt.shape
    r_tot = len(cs.ordered_bounds)
    if screen.guess is not None and len(rows_in):
        # stage 2a: the extreme that usually certifies each group, alone (R values, not L R)
        chunk = max(1, int(_CHUNK_BYTES // (8 * r_tot)))
        certified = np.zeros(len(rows_in), dtype=bool)
        for start in range(0, len(rows_in), chunk):
            rows = rows_in[start : start + chunk]
            ok = np.ones(len(rows), dtype=bool)
            for g, j in enumerate(screen.guess):
                blk = cs.block(g)
                pg = np.matmul(cs.ordered_normals[blk], yt[:, j, rows])
                pg -= (cs.ordered_bounds[blk] + threshold)[:, None]
                ok &= pg.min(axis=0) >= 0
                if not ok.any():
                    break
            certified[start : start + chunk] = ok
        result[rows_in[certified]] = True
        rows_in = rows_in[~certified]
    chunk = max(1, int(_CHUNK_BYTES // (8 * big_l * r_tot)))
    pending: list[list[tuple[NDArray[np.int64], NDArray[np.float64]]]] = [[] for _ in cs.groups]
    bnd = cs.ordered_bounds[:, None, None] + threshold
    votes = np.zeros((len(cs.groups), big_l), dtype=np.int64)
    for start in range(0, len(rows_in), chunk):
        rows = rows_in[start : start + chunk]
        p = _products(cs.ordered_normals, yt[:, :, rows])  # (R, L, s)
        p -= bnd
        alive = ~(p.max(axis=1) < 0).any(axis=0)
        if not alive.all():
            rows, p = rows[alive], p[:, :, alive]
        if not len(rows):
            continue
        # best vertex per group: max_j min_{h in group} P[h, j]
        per_j = np.minimum.reduceat(p, cs.starts, axis=0)  # (G, L, s)
        vert = per_j.max(axis=1)  # (G, s)
        ok = vert >= 0
        all_ok = ok.all(axis=0)
        result[rows[all_ok]] = True
        if screen.guess is None and big_l > 1:
            best_j = per_j[:, :, all_ok].argmax(axis=1)  # (G, a)
            for g in range(len(cs.groups)):
                votes[g] += np.bincount(best_j[g], minlength=big_l)
        for g in range(len(cs.groups)):
            und = np.flatnonzero(~all_ok & ~ok[g])
            if len(und):
                pending[g].append((rows[und], np.transpose(p[cs.block(g)][:, :, und], (2, 1, 0))))
    if screen.guess is None and big_l > 1 and votes.sum(axis=1).min() >= _GUESS_VOTES:
        screen.guess = votes.argmax(axis=1)
    lp_sets = [np.concatenate([i for i, _ in parts]) for parts in pending if parts]
    if not lp_sets:
        return np.zeros(0, dtype=np.int64)
    lp_cand = np.unique(np.concatenate(lp_sets))
    # undecided by vertices: members unless some group's game rejects them; the
    # largest groups go first, and a candidate one game rejects skips the others
    result[lp_cand] = True
    sizes = [sum(len(i) for i, _ in parts) for parts in pending]
    if sum(sizes) <= _GAME_MERGE:
        # few games: one batch for all groups (padding columns never bind: all +big)
        idx = np.concatenate([i for parts in pending for i, _ in parts])
        blocks = [b for parts in pending for _, b in parts]
        width = max(b.shape[2] for b in blocks)
        big = max(float(np.abs(b).max()) for b in blocks) + 1.0
        merged = np.full((len(idx), big_l, width), big)
        row = 0
        for b in blocks:
            merged[row : row + len(b), :, : b.shape[2]] = b
            row += len(b)
        lo, up = game_bounds(merged)
        result[idx[up < 0]] = False
        open_ = np.flatnonzero((lo < 0) & (up >= 0))
        if len(open_):
            st.highs += len(open_)
            ok = lp_margins(merged[open_]) >= 0
            result[idx[open_[~ok]]] = False
        return lp_cand
    for g in np.argsort(sizes)[::-1]:
        parts = pending[g]
        if not parts:
            continue
        idx = np.concatenate([i for i, _ in parts])
        blocks = np.concatenate([b for _, b in parts])
        still = result[idx]
        if not still.all():
            idx, blocks = idx[still], blocks[still]
        if not len(idx):
            continue
        lo, up = game_bounds(blocks)
        result[idx[up < 0]] = False
        open_ = np.flatnonzero((lo < 0) & (up >= 0))
        if len(open_):
            st.highs += len(open_)
            ok = lp_margins(blocks[open_]) >= 0
            result[idx[open_[~ok]]] = False
    return lp_cand


def _padded(blocks: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Games (b, L, R_i) stacked into one (sum b, L, max R), padded with columns that never bind."""
    width = max(b.shape[2] for b in blocks)
    big = max(float(np.abs(b).max()) for b in blocks) + 1.0
    out = np.full((sum(len(b) for b in blocks), blocks[0].shape[1], width), big)
    row = 0
    for b in blocks:
        out[row : row + len(b), :, : b.shape[2]] = b
        row += len(b)
    return out


def _interpolated(ps: list[NDArray[np.float64]], high: float) -> list[NDArray[np.bool_]]:
    """Cells certified for a group by interpolating per-corner ``alpha`` s, for several groups.

    ``p[h, j, k, c] = n_h . Y_j(x_k) - b_h`` at corner ``k`` of cell ``c`` (one
    array per group). Each corner gets its best ``alpha_k`` (the simplex point
    of its own game; the games of all groups are solved in one batch). At the
    point ``x = sum_k t_k x_k`` take ``alpha = sum_k t_k alpha_k``; then
    ``n_h . Y(x) alpha - b_h = sum_{k,m} t_k t_m Q_km`` with the symmetric
    ``Q_km = (alpha_m . p[h, :, k] + alpha_k . p[h, :, m]) / 2`` (``Y`` is affine
    on the cell and ``sum t = 1``). All ``Q_km >= high`` makes that form ``>= high``
    for every ``t >= 0``: an exact certificate for the whole cell.

    Returns
    -------
    list of ndarray of bool, shape (C_i,)
    """
    corners = [np.transpose(p, (3, 2, 1, 0)).reshape(-1, p.shape[1], p.shape[0]) for p in ps]
    _, _, alpha = _simplex_game(_padded(corners) - high, _GAME_ITER, False)
    out = []
    at = 0
    for p in ps:
        r, big_l, k, c = p.shape
        a = alpha[at : at + c * k].reshape(c, k, big_l)
        at += c * k
        # m[h, a, b, c] = alpha_b . p[h, :, a, c]
        m = np.einsum("hjac,cbj->habc", p, a)
        q = 0.5 * (m + np.transpose(m, (0, 2, 1, 3)))
        out.append((q >= high).all(axis=(0, 1, 2)))
    return out


def decide_cells(
    corner_wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    epsilon: NDArray[np.float64],
    groups: list[NDArray[np.int64]],
    threshold: float,
    margin: float,
    screen: NDArray[np.int64] | None = None,
) -> NDArray[np.int8]:
    """Decide whole planar cells at once from the wrenches at their corners.

    On a planar cell with one surface normal, ``Y(c)`` is affine in the
    position, so for a fixed ``alpha`` the margin ``(Y(c) alpha) . n_h - b_h``
    is affine and its minimum over the cell is at a corner; and
    ``max_j Y_j(c) . n_h - b_h`` is convex, so its maximum is at a corner.
    Hence:

    * reject the cell when one facet ``h`` has ``max_j Y_j . n_h - b_h <
      threshold - margin`` at every corner;
    * accept it when, for every group, one ``alpha`` (a vertex of the simplex,
      else the simplex point of :func:`game_bounds` on the corners' constraints
      together) reaches ``threshold + margin`` at every corner.

    ``margin > 0`` (a multiple of the rounding error) makes every point of a
    decided cell get the same answer from :func:`decide_membership`.

    Parameters
    ----------
    corner_wrenches : ndarray, shape (C, K, L, D)
        ``Y`` at the ``K`` corners of each of ``C`` cells.
    normals, epsilon, groups, threshold
        As for :func:`decide_membership`.
    margin : float
        Extra margin, > 0.
    screen : ndarray of int, optional
        Screening facets (rows of ``normals``), most useful first.

    Returns
    -------
    ndarray of int8, shape (C,)
        ``1`` accepted, ``-1`` rejected, ``0`` undecided.
    """
    w = np.asarray(corner_wrenches, dtype=np.float64)
    c, k, big_l, dim = w.shape
    status = np.zeros(c, dtype=np.int8)
    if not groups:
        status[:] = 1
        return status
    if c == 0:
        return status
    cs = ConstraintSet.of(normals, epsilon, groups)
    low = threshold - margin
    high = threshold + margin
    with single_threaded_blas():
        y4 = np.ascontiguousarray(np.transpose(w, (3, 2, 1, 0)))  # (D, L, K, C)
        alive = np.arange(c)
        if screen is not None and len(screen):
            start, size = 0, 2
            while start < len(screen) and len(alive):
                block = screen[start : start + size]
                sub = y4[:, :, :, alive].reshape(dim, big_l, -1)
                best = _products(cs.normals[block], sub).max(axis=1)  # (b, K * s)
                best = best.reshape(len(block), k, -1).max(axis=1)
                rej = (best < (cs.bounds[block] + low)[:, None]).any(axis=0)
                status[alive[rej]] = -1
                alive = alive[~rej]
                start += size
                size *= 2
        r_tot = len(cs.ordered_bounds)
        chunk = max(1, int(_CHUNK_BYTES // (8 * k * big_l * r_tot)))
        for start in range(0, len(alive), chunk):
            rows = alive[start : start + chunk]
            sub = y4[:, :, :, rows].reshape(dim, big_l, -1)
            p = _products(cs.ordered_normals, sub)  # (R, L, K * s)
            p -= cs.ordered_bounds[:, None, None]
            rej = (p.reshape(r_tot, big_l * k, len(rows)).max(axis=1) < low).any(axis=0)
            p = p.reshape(r_tot, big_l, k, len(rows))
            status[rows[rej]] = -1
            if rej.any():
                rows, p = rows[~rej], p[:, :, :, ~rej]
            if not len(rows):
                continue
            # a vertex j per group that holds at every corner
            vert = np.minimum.reduceat(p, cs.starts, axis=0).min(axis=2).max(axis=1)  # (G, s)
            ok = vert >= high
            todo = [(g, np.flatnonzero(~ok[g])) for g in range(len(cs.groups))]
            todo = [(g, und) for g, und in todo if len(und)]
            if todo:
                pgs = [p[cs.block(g)][:, :, :, und] for g, und in todo]  # (R_g, L, K, u)
                goods = _interpolated(pgs, high)
                # the rest: one alpha for all corners, their constraints side by side
                blocks, where = [], []
                for i, (pg, good) in enumerate(zip(pgs, goods, strict=True)):
                    rest = np.flatnonzero(~good)
                    if len(rest):
                        blocks.append(np.transpose(pg[:, :, :, rest], (3, 1, 2, 0)).reshape(
                            len(rest), big_l, -1))
                        where.append((i, rest))
                if blocks:
                    lo, _ = game_bounds(_padded(blocks) - high)
                    at = 0
                    for i, rest in where:
                        goods[i][rest] = lo[at : at + len(rest)] >= 0
                        at += len(rest)
                for (g, und), good in zip(todo, goods, strict=True):
                    ok[g, und] = good
            status[rows[ok.all(axis=0)]] = 1
    return status

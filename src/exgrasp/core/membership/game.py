"""The matrix game of a candidate, by LP and by a batched dense simplex method (eqs. 30-35).

:func:`lp_margins` solves the games exactly with HiGHS; :func:`game_bounds` runs many
small games at once in numpy and returns certified lower and upper bounds on their
values.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.optimize import linprog

from ...errors import SolverError
from ...tol import TOL

GAME_ITER = 60
GAME_REFRESH = 12
GAME_DIRECT = 24
GAME_ROUNDS = 12
GAME_ADD = 6
GAME_MERGE = 1500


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

    Raises
    ------
    SolverError
        HiGHS stopped without a solution (the LP is feasible and bounded, so
        this is a solver failure, never an answer).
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
    if res.x is None:  # feasible and bounded by construction: only a solver failure gets here
        raise SolverError(
            f"lp_margins: HiGHS failed on {b} games of {big_l} x {r} (status {res.status}: "
            f"{' '.join(str(res.message).split())[:160]})"
        )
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


def simplex_game(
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
    rc_tol = TOL.game_reduced_cost * scale
    piv_tol = TOL.game_pivot * scale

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
        if it and it % GAME_REFRESH == 0:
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
        claim = xb[:, 0] < TOL.game_claim * scale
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
    blocks: NDArray[np.float64], max_iter: int = GAME_ITER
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
    a: NDArray[np.float64], max_iter: int = GAME_ITER
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`game_bounds` without the fixed simplex points tried first."""
    nb, big_l, r = a.shape
    if big_l == 1 or r <= GAME_DIRECT:
        lower, upper, _ = simplex_game(a, max_iter, True)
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
    for _ in range(GAME_ROUNDS):
        if not len(idx):
            break
        sub = a[idx]
        restricted = np.take_along_axis(sub, work[:, None, :], axis=2)  # (k, L, w)
        _, up_w, alpha = simplex_game(restricted, max_iter, False)
        upper[idx] = np.minimum(upper[idx], up_w)  # a mixture of real columns
        vals = np.matmul(alpha[:, None, :], sub)[:, 0]  # (k, R)
        lower[idx] = np.maximum(lower[idx], vals.min(axis=1))
        keep = (lower[idx] < 0) & (upper[idx] >= 0)
        idx, work, vals = idx[keep], work[keep], vals[keep]
        if not len(idx):
            break
        add = min(GAME_ADD, r)
        new = np.argpartition(vals, add - 1, axis=1)[:, :add]
        work = np.concatenate([work, new], axis=1)
        if work.shape[1] >= r:  # the working set is as big as the game: solve it whole
            lo, up, _ = simplex_game(a[idx], max_iter, True)
            lower[idx] = np.maximum(lower[idx], lo)
            upper[idx] = np.minimum(upper[idx], up)
            break
    return lower, upper

"""Deciding region membership for many candidates at once (eqs. 8, 30-35).

We decide the margin form ``max_alpha min_h (Y(c) alpha . n_h - b_h) >= thr``
where ``b_h`` are the family's acceptance bounds (``eps_h`` plus a positive
tolerance, see ``Family.acceptance``):

1. exact reject: some facet ``h`` with ``max_j Y_j(c) . n_h - b_h < thr`` (no
   convex combination beats the best extreme). A few screening facets, picked
   greedily on a subset, reject most candidates before all facets are tried;
2. exact accept: some single extreme ``j`` meets every constraint (a vertex of
   the simplex is a certificate);
3. otherwise a linear program (eqs. 30-34), solved for all undecided candidates
   at once as one block-diagonal HiGHS problem; an accept counts only if the
   returned ``alpha``, projected onto the simplex, meets every constraint when
   re-evaluated in numpy.

The frictionless case (``L = 1``) is always decided by step 1 or 2 (eq. 35).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.optimize import linprog

_CHUNK_BYTES = 32 * 2**20
_TRAIN = 512
_SCREEN_MAX = 24
_SCREEN_COVER = 0.995


@dataclass
class MembershipStats:
    """How the decisions were reached (for reports and benchmarks)."""

    candidates: int = 0
    rejected_fast: int = 0
    accepted_fast: int = 0
    lp: int = 0
    lp_accepted: int = 0

    def add(self, other: MembershipStats) -> None:
        for k in ("candidates", "rejected_fast", "accepted_fast", "lp", "lp_accepted"):
            setattr(self, k, getattr(self, k) + getattr(other, k))


def _lp_margins(blocks: NDArray[np.float64]) -> NDArray[np.float64]:
    """Certified ``max_alpha min_h (A alpha)_h`` lower bounds for each block.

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


def _screen_facets(
    wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    epsilon: NDArray[np.float64],
    threshold: float,
    rng_seed: int = 0,
) -> NDArray[np.int64]:
    """A few facets that, between them, reject most candidates.

    Rejection by any one facet is an exact certificate (no convex combination
    of extremes beats the best extreme), so which facets are screened changes
    only the speed, never the decision. They are picked greedily (set cover) on
    a random subset of the candidates.
    """
    s = len(wrenches)
    rng = np.random.default_rng(rng_seed)
    train = wrenches[rng.choice(s, size=min(s, _TRAIN), replace=False)]
    best = np.matmul(train, normals.T).max(axis=1) - epsilon  # (T, U)
    rejects = best < threshold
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
    return np.array(sorted(chosen), dtype=np.int64)


def decide_membership(
    wrenches: NDArray[np.float64],
    normals: NDArray[np.float64],
    epsilon: NDArray[np.float64],
    groups: list[NDArray[np.int64]],
    threshold: float,
    stats: MembershipStats | None = None,
) -> NDArray[np.bool_]:
    """Decide ``c in W_n`` for many candidates ``c`` of one contact.

    Parameters
    ----------
    wrenches : ndarray, shape (S, L, D)
        ``Y(c)`` of each candidate, rows are extremes.
    normals : ndarray, shape (U, D)
        The facets that constrain contact n (the union of its ``rho_{n,l}``).
    epsilon : ndarray, shape (U,)
    groups : list of ndarray of int
        For each extreme ``l`` of the example contact with nonempty
        ``rho_{n,l}``, the positions of those facets among the U rows.
    threshold : float
        Margin a candidate must reach (> 0: only shrinks).
    stats : MembershipStats, optional
        Updated with how decisions were reached.

    Returns
    -------
    ndarray of bool, shape (S,)
    """
    s, big_l, _ = wrenches.shape
    st = stats if stats is not None else MembershipStats()
    st.candidates += s
    result = np.ones(s, dtype=bool)
    if not groups or s == 0:
        return result
    # stage 1: exact rejection by a few screening facets, for all candidates
    if s > 2 * _TRAIN and len(epsilon) > _SCREEN_MAX:
        screen = _screen_facets(wrenches, normals, epsilon, threshold)
        if len(screen):
            chunk = max(1, int(_CHUNK_BYTES // (8 * big_l * len(screen))))
            for start in range(0, s, chunk):
                stop = min(s, start + chunk)
                best = np.matmul(wrenches[start:stop], normals[screen].T).max(axis=1)
                result[start:stop] = ~(best - epsilon[screen] < threshold).any(axis=1)
    survivors = np.flatnonzero(result)
    # stage 2: every facet, for the survivors
    chunk = max(1, int(_CHUNK_BYTES // (8 * big_l * max(1, len(epsilon)))))
    pending: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = []
    for start in range(0, len(survivors), chunk):
        rows = survivors[start : start + chunk]
        # P[s, j, u] = Y_j(c_s) . n_u - eps_u
        p = np.matmul(wrenches[rows], normals.T)
        p -= epsilon
        alive = ~(p.max(axis=1) < threshold).any(axis=1)
        undecided = np.zeros((len(rows), len(groups)), dtype=bool)
        for g, cols in enumerate(groups):
            a = p[:, :, cols]
            accept = (a.min(axis=2) >= threshold).any(axis=1)
            undecided[:, g] = alive & ~accept
        for g, cols in enumerate(groups):
            idx = np.flatnonzero(undecided[:, g])
            if len(idx):
                pending.append((g, rows[idx], p[idx][:, :, cols]))
        result[rows] = alive
    fast_rejected = int((~result).sum())
    st.rejected_fast += fast_rejected
    if pending:
        lp_cand = np.unique(np.concatenate([i for _, i, _ in pending]))
        st.lp += len(lp_cand)
        for g in range(len(groups)):
            parts = [(i, b) for gg, i, b in pending if gg == g]
            if not parts:
                continue
            idx = np.concatenate([i for i, _ in parts])
            blocks = np.concatenate([b for _, b in parts])
            ok = _lp_margins(blocks) >= threshold
            result[idx[~ok]] = False
        st.lp_accepted += int(result[lp_cand].sum())
        st.accepted_fast += s - fast_rejected - len(lp_cand)
    else:
        st.accepted_fast += s - fast_rejected
    return result

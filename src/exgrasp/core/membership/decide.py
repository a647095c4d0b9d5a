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

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError
from .blas import single_threaded_blas
from .cells_kernel import certify_cells
from .game import GAME_ITER, GAME_MERGE, game_bounds, lp_margins, simplex_game
from .kernel import GameCache, decide_candidates, kernel_enabled
from .screen import (
    GUESS_VOTES,
    RECENT,
    SCREEN_MAX,
    SCREEN_MIN_CANDIDATES,
    TRAIN,
    TRAIN2,
    ConstraintSet,
    JointConstraints,
    Screen,
    cascade,
    component_major,
    greedy_cover,
    products,
)
from .threads import kernel_threads, run_all, split_evenly

_CHUNK_BYTES = 2 * 2**20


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
    if groups:
        check_groups_cover(len(normals), groups)
    cs = ConstraintSet.of(normals, epsilon, groups)
    if screen is not None and not isinstance(screen, Screen):
        screen = Screen(first=np.asarray(screen, dtype=np.int64))
    with single_threaded_blas():
        return decide_prepared(component_major(wrenches), cs, threshold, st, screen)


def check_groups_cover(rows: int, groups: list[NDArray[np.int64]]) -> None:
    """:func:`decide_membership`'s precondition: the groups index all ``rows`` facets.

    Screening may reject a candidate by any row of ``normals``, so a row that bounds
    no group would reject members. Raises :class:`~exgrasp.errors.InputError` naming
    the rows.
    """
    order = np.concatenate(groups)
    if order.size and (order.min() < 0 or order.max() >= rows):
        raise InputError(f"groups: row indices must lie in [0, {rows}), got "
                         f"{int(order.min())}..{int(order.max())}")
    covered = np.zeros(rows, dtype=bool)
    covered[order] = True
    if not covered.all():
        missing = np.flatnonzero(~covered)
        raise InputError(f"groups: rows {missing[:5].tolist()} of normals are in no group; pass "
                         "the union of the groups' facets (Family.constraints does)")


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
    if kernel_enabled():  # no screen training: the kernel's own early exits are cheaper
        lp_cand = _decide_compiled(yt, cs, threshold, result, st, screen)
        _count(st, result, lp_cand, s)
        return result
    with single_threaded_blas():
        if screen.first is None and s >= SCREEN_MIN_CANDIDATES and len(cs.bounds) > SCREEN_MAX:
            rng = np.random.default_rng(0)
            pick = rng.choice(s, size=min(s, TRAIN), replace=False)
            best = products(cs.normals, yt[:, :, pick]).max(axis=1) - cs.bounds[:, None]
            screen.first = greedy_cover((best < threshold).T)
        survivors = np.arange(s)
        if screen.first is not None and len(screen.first):
            survivors = cascade(yt, cs.normals, cs.bounds, threshold, screen.first)
        rng = np.random.default_rng(1)
        if screen.second is None and len(survivors) >= 4 * TRAIN2 and len(cs.bounds) > SCREEN_MAX:
            pick = survivors[rng.choice(len(survivors), size=TRAIN2, replace=False)]
            best = products(cs.normals, yt[:, :, pick]).max(axis=1) - cs.bounds[:, None]
            screen.second = greedy_cover((best < threshold).T)
        if screen.second is not None and len(screen.second) and len(survivors):
            survivors = survivors[cascade(yt[:, :, survivors], cs.normals, cs.bounds, threshold,
                                           screen.second)]
        lp_parts = []
        if screen.guess is None and big_l > 1 and len(survivors) >= 4 * GUESS_VOTES:
            # learn each group's usual extreme on a few survivors, then use it on the rest
            first = np.zeros(len(survivors), dtype=bool)
            size = min(TRAIN2, len(survivors) // 4)
            first[rng.choice(len(survivors), size=size, replace=False)] = True
            lp_parts.append(_decide_candidates(yt, survivors[first], cs, threshold, result, st,
                                               screen))
            survivors = survivors[~first]
        lp_parts.append(_decide_candidates(yt, survivors, cs, threshold, result, st, screen))
    _count(st, result, np.concatenate(lp_parts), s)
    return result


def _count(st: MembershipStats, result: NDArray[np.bool_], lp_cand: NDArray[np.int64],
           s: int) -> None:
    accepted = int(result.sum())
    lp_acc = int(result[lp_cand].sum())
    st.lp += len(lp_cand)
    st.lp_accepted += lp_acc
    st.accepted_fast += accepted - lp_acc
    st.rejected_fast += s - accepted - (len(lp_cand) - lp_acc)


def _decide_compiled(
    yt: NDArray[np.float64],
    cs: ConstraintSet,
    threshold: float,
    result: NDArray[np.bool_],
    st: MembershipStats,
    screen: Screen,
) -> NDArray[np.int64]:
    """Stages 1-2 and the games by the compiled kernel (:mod:`.kernel`); the games it leaves
    open as the numpy path decides them. Returns the candidates that needed games."""
    picked, bnd, ends, hint = _kernel_setup(cs, threshold, yt.shape[1], yt.shape[0], screen)
    status, need = decide_candidates(yt, np.arange(yt.shape[2]), cs.normals[picked],
                                     cs.bounds[picked] + threshold, cs.ordered_normals, bnd,
                                     cs.starts, ends, hint, screen.recent, screen.games,
                                     normals_t=cs.ordered_normals_t, low=cs.ordered_normals_t32,
                                     low_bounds=cs.ordered_bounds_32 if threshold == 0.0 else None)
    result[status > 0] = True
    _open_games(yt, cs.ordered_normals, bnd, cs.starts, ends, np.arange(yt.shape[2]), need,
                result, st)
    return np.flatnonzero((status == 0) | (status == 2) | (status == -2))


def _kernel_setup(
    cs: ConstraintSet, threshold: float, big_l: int, dim: int, screen: Screen
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """What the compiled loop needs from a contact's facets and its Screen: the screening
    facets picked, the bounds with ``threshold``, each group's end, and the Screen's
    hint, recent facets and game cache made to fit (the cache keyed to the bounds)."""
    first = screen.first if screen.first is not None else np.zeros(0, dtype=np.int64)
    picked = np.concatenate([first, screen.second]) if screen.second is not None else first
    if screen.guess is None or len(screen.guess) != len(cs.groups):
        screen.guess = np.zeros(len(cs.groups), dtype=np.int64)
    screen.guess = np.ascontiguousarray(screen.guess, dtype=np.int64)
    bnd = cs.ordered_bounds + threshold
    ends = cs.starts + np.array([len(g) for g in cs.groups], dtype=np.int64)
    if screen.recent is None or int(screen.recent.max()) >= len(bnd):  # e.g. another contact's
        screen.recent = np.full(RECENT, -1, dtype=np.int64)
    key = hash(bnd.tobytes())  # kept facet mixtures hold for the bounds they were learnt with
    if screen.games is None or not screen.games.fits(len(cs.groups), big_l, dim, key):
        screen.games = GameCache.empty(len(cs.groups), big_l, dim, key)
    return picked, bnd, ends, screen.guess


def _open_games(yt: NDArray[np.float64], normals: NDArray[np.float64], bnd: NDArray[np.float64],
                starts: NDArray[np.int64], ends: NDArray[np.int64], cols: NDArray[np.int64],
                need: NDArray[np.bool_], result: NDArray[np.bool_], st: MembershipStats) -> None:
    """The games the kernel left open (``need[q, g]`` for candidate ``cols[q]``, a column of
    ``yt``; group ``g`` is rows ``starts[g]:ends[g]`` of ``normals`` and ``bnd``), as the
    numpy path plays them; sets ``result`` (indexed by column)."""
    pending: list[list[tuple[NDArray[np.int64], NDArray[np.float64]]]] = [[] for _ in starts]
    for g in range(len(starts)):
        und = cols[np.flatnonzero(need[:, g])]
        if len(und):
            blk = slice(int(starts[g]), int(ends[g]))
            p = products(normals[blk], yt[:, :, und])  # (R_g, L, u)
            p -= bnd[blk, None, None]
            pending[g].append((und, np.transpose(p, (2, 1, 0))))
    if any(pending):
        _resolve_games(pending, result, st, yt.shape[1])


def grow_all_prepared(
    yt: NDArray[np.float64],
    joint: JointConstraints,
    threshold: float,
    stats: MembershipStats,
    indptr: NDArray[np.int64],
    indices: NDArray[np.int64],
    seeds: NDArray[np.int64],
    known: list[NDArray[np.int8] | None] | None = None,
    max_pivots: int | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Each contact's member component holding its seed, grown breadth-first by the kernel.

    The answer of :func:`exgrasp.regions.grow.grow_component` with
    :func:`decide_prepared` as its decisions, for every contact ``n`` (its facets: the
    rows of ``joint`` for ``n``): the connected component of the members that holds
    ``seeds[n]``, over the graph ``indptr``/``indices`` (CSR, symmetric). All contacts
    share the candidates ``yt`` and the graph, and the kernel grows them one after
    another in one call (:func:`~.kernel.grow_all_candidates`), or, on
    :func:`~.threads.kernel_threads` threads, one call per contiguous range of contacts
    at the same time, each on its own rows of the state (the same answer): only the
    members and their neighbours are decided, one candidate at a time in breadth-first
    order, by the loop of :func:`decide_prepared`'s kernel. Games the kernel leaves open
    are played by the numpy path, and growth goes on from the members among them. Needs
    the kernel (:func:`kernel_enabled`).

    Parameters
    ----------
    yt : ndarray, shape (D, L, S)
        Component-major wrenches of every candidate (graph node).
    joint : JointConstraints
        The N contacts' facets and bounds.
    seeds : ndarray of int, shape (N,)
        Each contact's seed; -1 for none (its component is empty).
    known : list of (ndarray of int8, shape (S,), or None), optional
        Per contact, decisions made already (-1 undecided, 0 outside, 1 member).
    max_pivots : int, optional
        The kernel's simplex pivots per game (tests use 0).

    Returns
    -------
    members : ndarray of bool, shape (N, S)
        All False for a contact whose seed is -1 or not a member.
    decided : ndarray of int, shape (N,)
        Candidates decided per contact.
    """
    from .kernel import GAME_PIVOTS, JointGrowth, bounds_up, grow_all_candidates

    d, big_l, s = yt.shape
    n = len(joint.groups)
    growth = JointGrowth.empty(n, s, joint.starts.shape[1], big_l, d, RECENT)
    n_start = np.zeros(n, dtype=np.int64)
    for c in range(n):
        if known is not None and known[c] is not None:
            growth.states[c] = known[c]
        seed = int(seeds[c])
        if seed >= 0 and growth.states[c, seed] != 0:
            growth.queues[c, 0] = seed
            n_start[c] = 1
    bnd = joint.bounds + threshold
    low_bounds = joint.bounds_32 if threshold == 0.0 else bounds_up(bnd, joint.normals_t)
    pivots = GAME_PIVOTS if max_pivots is None else max_pivots
    ok_open = 0
    opened = np.zeros(n, dtype=np.int64)  # open candidates seen so far, per contact

    def grow(a: int, b: int) -> NDArray[np.bool_]:  # contacts a:b, on their own rows
        return grow_all_candidates(
            yt, n_start[a:b], indptr, indices, joint.normals, joint.normals_t, bnd,
            joint.starts[a:b], joint.ends[a:b], growth.rows(a, b), pivots, joint.normals_t32,
            low_bounds)

    with single_threaded_blas():
        while n_start.any():
            # contacts side by side on the kernel's threads (the same answer on one)
            parts = [r for r in split_evenly(n, kernel_threads()) if n_start[r[0]:r[1]].any()]
            growth.counts[:] = 0  # this round's, also for the ranges not called
            if len(parts) > 1:
                needs = run_all([functools.partial(grow, a, b) for a, b in parts])
                need = np.zeros((n, s, joint.starts.shape[1]), dtype=np.bool_)
                for (a, b), part in zip(parts, needs, strict=True):
                    need[a:b] = part
            else:
                need = grow(0, n)
            n_start[:] = 0
            for c in np.flatnonzero(growth.hist[:, 2] > opened):  # contacts left with games
                opened[c] = growth.hist[c, 2]
                open_ = np.flatnonzero(growth.statuses[c, : growth.counts[c]] == 0)
                # the games the kernel left open, played by the numpy path
                rows = growth.queues[c, open_]
                g = int(joint.groups[c])
                result = np.zeros(s, dtype=bool)
                _open_games(yt, joint.normals, bnd, joint.starts[c, :g], joint.ends[c, :g], rows,
                            need[c, open_, :g], result, stats)
                ok = result[rows]
                growth.states[c, rows] = ok.astype(np.int8)
                growth.members[c, rows[ok]] = True
                ok_open += int(ok.sum())
                new = rows[ok]  # members found by the games: their neighbours grow next
                growth.queues[c, : len(new)] = new
                n_start[c] = len(new)
    h = growth.hist
    decided = h[:, :5].sum(axis=1)
    stats.candidates += int(decided.sum())
    stats.lp += int(h[:, 0].sum() + h[:, 2].sum() + h[:, 4].sum())
    stats.lp_accepted += int(h[:, 4].sum()) + ok_open
    stats.accepted_fast += int(h[:, 3].sum())
    stats.rejected_fast += int(h[:, 1].sum())
    return growth.members, decided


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
        p = products(cs.ordered_normals, yt[:, :, rows])  # (R, L, s)
        p -= bnd
        # a facet no extreme meets rejects (exact); the max over the extremes as L - 1
        # contiguous maxima (twice as fast as a reduction over the middle axis)
        best = p[:, 0].copy()
        for j in range(1, big_l):
            np.maximum(best, p[:, j], out=best)
        dead = (best < 0).any(axis=0)
        # best vertex per group: max_j min_{h in group} P[h, j]. A dead candidate fails
        # the group of its rejecting facet, so it is never accepted; it is kept (not
        # compacted away, a copy of P) and only kept out of the games
        per_j = np.minimum.reduceat(p, cs.starts, axis=0)  # (G, L, s)
        vert = per_j.max(axis=1)  # (G, s)
        ok = vert >= 0
        ok[:, dead] = True  # no game for a rejected candidate
        all_ok = ok.all(axis=0) & ~dead
        result[rows[all_ok]] = True
        if screen.guess is None and big_l > 1:
            best_j = per_j[:, :, all_ok].argmax(axis=1)  # (G, a)
            for g in range(len(cs.groups)):
                votes[g] += np.bincount(best_j[g], minlength=big_l)
        for g in range(len(cs.groups)):
            und = np.flatnonzero(~all_ok & ~ok[g])
            if len(und):
                pending[g].append((rows[und], np.transpose(p[cs.block(g)][:, :, und], (2, 1, 0))))
    if screen.guess is None and big_l > 1 and votes.sum(axis=1).min() >= GUESS_VOTES:
        screen.guess = votes.argmax(axis=1)
    return _resolve_games(pending, result, st, big_l)


def _resolve_games(
    pending: list[list[tuple[NDArray[np.int64], NDArray[np.float64]]]],
    result: NDArray[np.bool_],
    st: MembershipStats,
    big_l: int,
) -> NDArray[np.int64]:
    """Stages 3-4: the games of the candidates no vertex certifies; returns those candidates.

    ``pending[g]`` holds pairs ``(rows, blocks)``: candidates and their games
    ``(u, L, R_g)`` for group ``g`` (bounds and threshold already subtracted).
    """
    lp_sets = [np.concatenate([i for i, _ in parts]) for parts in pending if parts]
    if not lp_sets:
        return np.zeros(0, dtype=np.int64)
    lp_cand = np.unique(np.concatenate(lp_sets))
    # undecided by vertices: members unless some group's game rejects them; the
    # largest groups go first, and a candidate one game rejects skips the others
    result[lp_cand] = True
    sizes = [sum(len(i) for i, _ in parts) for parts in pending]
    if sum(sizes) <= GAME_MERGE:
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
    _, _, alpha = simplex_game(_padded(corners) - high, GAME_ITER, False)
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
    if kernel_enabled():
        # vertex and reject certificates compiled, with early exits (:mod:`.cells_kernel`);
        # the cells they leave go through the numpy path below (games)
        ends = cs.starts + np.array([len(g) for g in cs.groups], dtype=np.int64)
        status, _ = certify_cells(w, cs.ordered_normals, cs.ordered_bounds, cs.starts, ends,
                                  low, high, np.zeros(len(cs.groups), dtype=np.int64))
        open_ = np.flatnonzero(status == 0)
        if len(open_):
            status[open_] = _decide_cells_numpy(w[open_], cs, low, high, None)
        return status
    return _decide_cells_numpy(w, cs, low, high, screen)


def _decide_cells_numpy(
    w: NDArray[np.float64], cs: ConstraintSet, low: float, high: float,
    screen: NDArray[np.int64] | None,
) -> NDArray[np.int8]:
    """:func:`decide_cells` in numpy: cells ``w`` (C, K, L, D), bounds ``low`` / ``high``."""
    c, k, big_l, dim = w.shape
    status = np.zeros(c, dtype=np.int8)
    with single_threaded_blas():
        y4 = np.ascontiguousarray(np.transpose(w, (3, 2, 1, 0)))  # (D, L, K, C)
        alive = np.arange(c)
        if screen is not None and len(screen):
            start, size = 0, 2
            while start < len(screen) and len(alive):
                block = screen[start : start + size]
                sub = y4[:, :, :, alive].reshape(dim, big_l, -1)
                best = products(cs.normals[block], sub).max(axis=1)  # (b, K * s)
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
            p = products(cs.ordered_normals, sub)  # (R, L, K * s)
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

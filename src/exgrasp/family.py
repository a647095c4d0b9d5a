"""Grasp families ``W(G, eps)``: epsilon by goal (section 7) and membership (eqs. 7-8, 30-35).

A family is built once from an example grasp and a task and never changes. A
candidate contact ``c`` belongs to region ``n`` iff for every extreme ``l`` of
contact ``n`` with nonempty ``rho_{n,l}`` there is ``alpha`` in the simplex with
``(Y(c) alpha) . n_h >= eps_h`` for all ``h in rho_{n,l}``. We decide the margin
form ``max_alpha min_h (Y(c) alpha . n_h - eps_h) >= thr`` (``thr`` a positive
multiple of ``TOL.membership``, so floating point can only shrink regions):

1. exact reject: some facet ``h`` with ``max_j Y_j(c) . n_h - eps_h < thr``
   (no convex combination can do better than the best extreme);
2. exact accept: some single extreme ``j`` meets every constraint (a vertex of
   the simplex is a certificate);
3. otherwise a linear program (eqs. 30-34), solved for all undecided candidates
   at once as one block-diagonal HiGHS problem; an accept counts only if the
   returned ``alpha``, projected onto the simplex, meets every constraint when
   re-evaluated in numpy.

The frictionless case (``L = 1``) is always decided by step 1 or 2 (eq. 35).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import sparse
from scipy.optimize import linprog

from .contact import contact_wrenches
from .errors import DegenerateExampleError, InputError
from .grasp import Grasp
from .hull import Hull
from .quality import quality_from_hull
from .task import Task
from .tol import TOL

GOALS: tuple[str, ...] = ("quality", "any-task", "closure")

_CHUNK_BYTES = 32 * 2**20
_TRAIN = 512
_SCREEN_MAX = 24
_SCREEN_COVER = 0.995


# --------------------------------------------------------------------------- epsilon


def epsilon_quality(
    normals: ArrayLike, task: Task, beta: float, example_quality: float
) -> NDArray[np.float64]:
    """Eq. 16: ``eps_h = beta Q(G) max(0, max_k s_k . n_h)``."""
    sigma = task.support(normals)
    sigma = np.where(sigma > TOL.zero_offset * task.scale, sigma, 0.0)
    return beta * example_quality * sigma


def epsilon_any_task(offsets: ArrayLike, beta: float) -> NDArray[np.float64]:
    """Eq. 18: ``eps_h = beta d_h``, good for every task."""
    return beta * np.asarray(offsets, dtype=np.float64)


def epsilon_closure(offsets: ArrayLike, margin: float | None = None) -> NDArray[np.float64]:
    """Eqs. 14 and 27: a small ``eps > 0`` on every facet, 0 on ``rho_zero``.

    ``margin`` defaults to ``TOL.closure_margin`` times the smallest positive
    ``d_h``; it must not exceed any ``d_h``.
    """
    d = np.asarray(offsets, dtype=np.float64)
    positive = d > 0
    if margin is None:
        margin = TOL.closure_margin * float(d[positive].min()) if np.any(positive) else 0.0
    return np.where(positive, float(margin), 0.0)


# --------------------------------------------------------------------------- membership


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


# --------------------------------------------------------------------------- family


@dataclass(frozen=True, eq=False)
class Family:
    """``W(G, eps)`` built from one example grasp (section 5).

    Attributes
    ----------
    example : Grasp
    task : Task
    goal : {"quality", "any-task", "closure"}
    beta : float
    hull : Hull
        ``CH_orig`` with the zero wrench (Lemma 1).
    epsilon : ndarray, shape (H,)
    rho : tuple of tuple of ndarray
        ``rho[n][l]``: facets through extreme ``l`` of contact ``n`` (eq. 5).
    example_quality : float
        ``Q(G)`` for ``task`` (eq. 15).
    guaranteed_quality : float
        ``min_h eps_h / sigma_T(n_h)``: every grasp of the family has at least
        this quality for ``task``; equals ``beta Q(G)`` for the quality goals.
    timings : dict
        Seconds spent on ``hull`` and ``epsilon``.
    """

    example: Grasp
    task: Task
    goal: str
    beta: float
    hull: Hull
    epsilon: NDArray[np.float64]
    rho: tuple[tuple[NDArray[np.int64], ...], ...]
    example_quality: float
    guaranteed_quality: float
    timings: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        acc = self.acceptance
        acc.flags.writeable = False
        object.__setattr__(self, "_acceptance", acc)

    @classmethod
    def build(
        cls,
        example: Grasp,
        task: Task,
        goal: str = "quality",
        beta: float = 0.8,
        closure_margin: float | None = None,
    ) -> Family:
        """Hull, incidence sets and epsilon for ``goal`` (section 7).

        Raises
        ------
        InputError
            Unknown goal or ``beta <= 0``.
        DegenerateExampleError
            The wrenches do not span the wrench space, or (eq. 28) the task
            pushes along a facet through the origin, so the example cannot
            perform it.
        """
        if goal not in GOALS:
            raise InputError(f"goal: expected one of {', '.join(GOALS)}, got {goal!r}")
        if not isinstance(beta, (int, float)) or not np.isfinite(beta) or beta <= 0:
            raise InputError(f"beta: expected a number > 0, got {beta!r}")
        t0 = time.perf_counter()
        wrenches, owner, extreme = example.extremes()
        if task.dim != wrenches.shape[1]:
            raise InputError(
                f"task: wrench dimension {task.dim} does not match the grasp's {wrenches.shape[1]}"
            )
        hull = Hull.of(wrenches)
        inc = hull.incidence()
        rho = tuple(
            tuple(inc[i] for i in np.flatnonzero(owner == n)) for n in range(example.n_contacts)
        )
        del extreme
        t1 = time.perf_counter()
        q = quality_from_hull(hull.normals, hull.offsets, task)
        sigma = task.support(hull.normals)
        blocked = hull.zero_facets[sigma[hull.zero_facets] > TOL.zero_offset * task.scale]
        if goal == "quality":
            if len(blocked):
                raise DegenerateExampleError(
                    "the example cannot perform the task (eq. 28): "
                    f"{len(blocked)} hull facet(s) through the origin face the task "
                    f"(largest task component {float(sigma[blocked].max()):.3g} along one); "
                    "the example is not force-closure and the task asks for wrenches it "
                    "cannot apply"
                )
            if not np.isfinite(q):
                raise InputError("task: every task wrench is zero; there is nothing to guarantee")
            eps = epsilon_quality(hull.normals, task, float(beta), q)
        elif goal == "any-task":
            eps = epsilon_any_task(hull.offsets, float(beta))
        else:
            eps = epsilon_closure(hull.offsets, closure_margin)
            if np.any(eps > hull.offsets + TOL.zero_offset * hull.scale):
                raise InputError(
                    f"epsilon: the closure margin {closure_margin!r} exceeds the smallest "
                    f"facet distance {float(hull.offsets[hull.offsets > 0].min()):.6g}"
                )
        eps.flags.writeable = False
        guaranteed = quality_from_hull(hull.normals, eps, task)
        if goal == "closure" and len(blocked):
            guaranteed = 0.0
        t2 = time.perf_counter()
        return cls(example, task, goal, float(beta), hull, eps, rho, q, guaranteed,
                   {"hull": t1 - t0, "epsilon": t2 - t1})

    @property
    def n_contacts(self) -> int:
        return self.example.n_contacts

    @property
    def acceptance(self) -> NDArray[np.float64]:
        """The bounds a candidate must meet: ``(Y(c) alpha) . n_h >= acceptance_h``, shape (H,).

        ``acceptance_h = eps_h + TOL.membership * scale``: floating point can only
        shrink regions. One exception keeps the guarantee exact while letting
        regions whose wrenches lie ON a facet through the origin exist (three
        frictionless contacts on one face span such a facet, fig. 14): for the
        ``quality`` goal, on a facet with ``eps_h = 0`` where the task has
        strictly negative support ``sigma_h < 0``, the bound is relaxed to
        ``-min(TOL.zero_facet_slack * scale, beta Q(G) |sigma_h| / 2)``. Any
        ``eps'_h >= beta Q(G) sigma_h`` still gives ``CH_eps' >= beta Q(G) T``
        (Proposition 2 does not need ``eps >= 0``), so ``Q(C) >= beta Q(G)``
        holds exactly.
        """
        scale = self.hull.scale
        bound = self.epsilon + TOL.membership * scale
        if self.goal == "quality" and np.isfinite(self.example_quality):
            sigma = self.task.support(self.hull.normals)
            slack = self.beta * self.example_quality * np.abs(sigma) / 2.0
            relax = (self.epsilon == 0) & (sigma < -TOL.zero_offset * self.task.scale)
            bound = np.where(relax, -np.minimum(TOL.zero_facet_slack * scale, slack), bound)
        return bound

    def constraints(self, n: int) -> tuple[NDArray[np.int64], list[NDArray[np.int64]]]:
        """Facets of contact ``n`` and, per extreme with nonempty ``rho``, their positions."""
        sets = [r for r in self.rho[n] if len(r)]
        if not sets:
            return np.zeros(0, dtype=np.int64), []
        union = np.unique(np.concatenate(sets))
        return union, [np.searchsorted(union, r) for r in sets]

    def candidate_wrenches(
        self, n: int, positions: ArrayLike, normals: ArrayLike
    ) -> NDArray[np.float64]:
        """``Y(c)`` of candidates for contact ``n`` (its model), shape (S, L, D)."""
        return contact_wrenches(positions, normals, self.example.models[n],
                                self.example.center_of_mass, self.example.torque_scale)

    def contains(
        self,
        n: int,
        positions: ArrayLike,
        normals: ArrayLike,
        stats: MembershipStats | None = None,
    ) -> NDArray[np.bool_]:
        """Whether contacts at ``positions`` with outward ``normals`` lie in ``W_n``.

        Parameters
        ----------
        n : int
            Contact index of the example.
        positions, normals : array_like, shape (S, 3)
            In the example's frame (the object's centre of mass moved to the
            example's ``center_of_mass``).

        Returns
        -------
        ndarray of bool, shape (S,)
        """
        y = self.candidate_wrenches(n, positions, normals)
        return self.contains_wrenches(n, y, stats)

    def contains_wrenches(
        self, n: int, wrenches: NDArray[np.float64], stats: MembershipStats | None = None
    ) -> NDArray[np.bool_]:
        """Membership in ``W_n`` of candidates given by their extremes ``(S, L, D)``."""
        union, groups = self.constraints(n)
        return decide_membership(
            np.ascontiguousarray(wrenches), self.hull.normals[union], self._acceptance[union],
            groups, 0.0, stats,
        )

    def margin(self, n: int, wrenches: NDArray[np.float64]) -> NDArray[np.float64]:
        """Certified margin ``min_l max_alpha min_h (Y alpha . n_h - acceptance_h)``, by LP.

        ``>= 0`` exactly for members.

        Slow (one LP per candidate and extreme); for tests and diagnostics.
        """
        union, groups = self.constraints(n)
        if not groups:
            return np.full(len(wrenches), np.inf)
        p = np.matmul(wrenches, self.hull.normals[union].T) - self._acceptance[union]
        return np.min([_lp_margins(p[:, :, cols]) for cols in groups], axis=0)

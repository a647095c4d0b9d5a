"""Grasp families ``W(G, eps)``: epsilon by goal (section 7), incidence and membership.

A family is built once from an example grasp and a task and never changes. A
candidate contact ``c`` belongs to region ``n`` iff for every extreme ``l`` of
contact ``n`` with nonempty ``rho_{n,l}`` there is ``alpha`` in the simplex with
``(Y(c) alpha) . n_h >= eps_h`` for all ``h in rho_{n,l}`` (eqs. 7-8); the
decision itself lives in :mod:`exgrasp.membership`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateExampleError, InputError
from ..tol import TOL
from .epsilon_kernel import epsilon_compiled, quality_goal
from .grasplike import GraspLike
from .hull import Hull
from .membership.blas import single_threaded_blas
from .membership.decide import MembershipStats, decide_membership
from .membership.game import lp_margins
from .task import Task

GOALS: tuple[str, ...] = ("quality", "any-task", "closure")



# --------------------------------------------------------------------------- epsilon


def _read_only(a: ArrayLike, dtype: type = np.int64) -> NDArray:
    """A read-only copy of an array of ``dtype`` (or the array itself when it is a read-only
    view of that dtype of a read-only array, which nobody can make writable again)."""
    if (type(a) is np.ndarray and a.dtype == dtype and not a.flags.writeable
            and type(a.base) is np.ndarray and not a.base.flags.writeable):
        return a
    out = np.array(a, dtype=dtype)
    out.flags.writeable = False
    return out


def _read_only_sets(rho: tuple) -> tuple[tuple[NDArray[np.int64], ...], ...]:
    """``rho`` with every set :func:`_read_only`; the base of the last view found read-only
    is not looked at again (build's sets are views of one array)."""
    out = []
    checked = None
    for per_contact in rho:
        sets = []
        for r in per_contact:
            if (type(r) is np.ndarray and r.base is not None and r.base is checked
                    and r.dtype == np.int64 and not r.flags.writeable):
                sets.append(r)
                continue
            r = _read_only(r)
            sets.append(r)
            if r.base is not None:
                checked = r.base  # a read-only ndarray: _read_only kept a view of it
        out.append(tuple(sets))
    return tuple(out)


def _task_support(task: Task, normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """``task.support(normals)`` as a read-only view that :func:`_read_only` keeps: frozen in
    place when it is ``Task.support``'s own (a fresh array every call, held by nobody else),
    else a copy (a subclass might return an array it keeps)."""
    sigma = task.support(normals)
    if type(task).support is not Task.support or type(sigma) is not np.ndarray:
        sigma = np.array(sigma, dtype=np.float64)
    sigma.flags.writeable = False
    return sigma.view()


def _check_quality_goal(blocked: int, blocked_max: float, q: float) -> None:
    """The quality goal's refusals: ``blocked`` facets through the origin face the task (eq.
    28; the largest support on one, ``blocked_max``), or no facet does (``q`` infinite)."""
    if blocked:
        raise DegenerateExampleError(
            "the example cannot perform the task (eq. 28): "
            f"{blocked} hull facet(s) through the origin face the task "
            f"(largest task component {blocked_max:.3g} along one); "
            "the example is not force-closure and the task asks for wrenches it "
            "cannot apply"
        )
    if not np.isfinite(q):
        raise InputError("task: every task wrench is zero; there is nothing to guarantee")


def _quality_at(offsets: NDArray[np.float64], sigma_push: NDArray[np.float64],
                push: NDArray[np.int64]) -> float:
    """:func:`~exgrasp.core.quality.quality_from_support` given the facets ``push`` the task
    pushes against and the task's support on them, ``sigma_push`` (the same numbers)."""
    if not len(push):
        return float("inf")
    return float(np.min(np.maximum(offsets.take(push), 0.0) / sigma_push))


def epsilon_quality(
    normals: ArrayLike, task: Task, beta: float, example_quality: float
) -> NDArray[np.float64]:
    """Eq. 16: ``eps_h = beta Q(G) max(0, max_k s_k . n_h)``."""
    return epsilon_from_support(task.support(normals), task.scale, beta, example_quality)


def epsilon_from_support(
    sigma: ArrayLike, task_scale: float, beta: float, example_quality: float
) -> NDArray[np.float64]:
    """Eq. 16 from the task's support ``sigma_T(n_h)``, shape (H,) (see :func:`epsilon_quality`)."""
    s = np.asarray(sigma, dtype=np.float64)
    s = np.where(s > TOL.zero_offset * task_scale, s, 0.0)
    return beta * example_quality * s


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


# --------------------------------------------------------------------------- family


@dataclass(frozen=True, eq=False)
class Family:
    """``W(G, eps)`` built from one example grasp (section 5).

    Attributes
    ----------
    example : GraspLike
        A :class:`~exgrasp.core.grasp.Grasp` or a planar grasp: anything that
        offers :class:`~exgrasp.core.grasplike.GraspLike`.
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
    task_support : ndarray, shape (H,)
        ``sigma_T(n_h)``, the task's support on each facet normal (computed
        from ``task`` and ``hull`` when not given; read-only).
    """

    example: GraspLike
    task: Task
    goal: str
    beta: float
    hull: Hull
    epsilon: NDArray[np.float64]
    rho: tuple[tuple[NDArray[np.int64], ...], ...]
    example_quality: float
    guaranteed_quality: float
    timings: dict = field(default_factory=dict)
    task_support: NDArray[np.float64] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        sigma = self.task.support(self.hull.normals) if self.task_support is None else self.task_support
        object.__setattr__(self, "task_support", _read_only(sigma, np.float64))
        object.__setattr__(self, "rho", _read_only_sets(self.rho))
        acc = self.acceptance_bounds()
        acc.flags.writeable = False
        object.__setattr__(self, "_acceptance", acc)

    @classmethod
    def build(
        cls,
        example: GraspLike,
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
        with single_threaded_blas():  # the products here are tiny: threads only cost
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
            members: list[list[NDArray[np.int64]]] = [[] for _ in range(example.n_contacts)]
            for i, n in enumerate(np.asarray(owner).tolist()):  # extremes by contact, in order
                if 0 <= n < len(members):
                    members[n].append(inc[i])
            rho = tuple(map(tuple, members))
            del extreme
            t1 = time.perf_counter()
            sigma = _task_support(task, hull.normals)  # once: quality, epsilon, acceptance
            task_scale = task.scale
            compiled = None
            if goal == "quality" and epsilon_compiled():  # the same numbers in one pass
                compiled = quality_goal(hull.offsets, sigma, TOL.zero_offset * task_scale,
                                        TOL.zero_offset * hull.scale, float(beta))
            if compiled is not None:
                q, eps, guaranteed, n_blocked, blocked_max = compiled
                _check_quality_goal(n_blocked, blocked_max, q)
                eps.flags.writeable = False
                t2 = time.perf_counter()
                return cls(example, task, goal, float(beta), hull, eps, rho, q, guaranteed,
                           {"hull": t1 - t0, "epsilon": t2 - t1}, sigma)
            # the facets the task pushes against, once: quality_from_support's test (and
            # epsilon_from_support's), with its numbers
            pushing = sigma > TOL.zero_offset * task_scale
            push = np.flatnonzero(pushing)
            sigma_push = sigma.take(push)
            q = _quality_at(hull.offsets, sigma_push, push)
            zero = hull.zero_facets
            blocked = zero[pushing.take(zero)]
            if goal == "quality":
                _check_quality_goal(len(blocked),
                                    float(sigma[blocked].max()) if len(blocked) else 0.0, q)
                eps = float(beta) * q * np.where(pushing, sigma, 0.0)  # epsilon_from_support
            elif goal == "any-task":
                eps = epsilon_any_task(hull.offsets, float(beta))
            else:
                if closure_margin is not None and not (
                    isinstance(closure_margin, (int, float)) and np.isfinite(closure_margin)
                    and closure_margin > 0
                ):
                    raise InputError(
                        f"epsilon: expected a finite number > 0, got {closure_margin!r}"
                    )
                eps = epsilon_closure(hull.offsets, closure_margin)
                if np.any(eps > hull.offsets + TOL.zero_offset * hull.scale):
                    raise InputError(
                        f"epsilon: the closure margin {closure_margin!r} exceeds the smallest "
                        f"facet distance {float(hull.offsets[hull.offsets > 0].min()):.6g}"
                    )
            eps.flags.writeable = False
            guaranteed = _quality_at(eps, sigma_push, push)  # quality_from_support(eps, sigma)
            if goal == "closure" and len(blocked):
                guaranteed = 0.0
            t2 = time.perf_counter()
            return cls(example, task, goal, float(beta), hull, eps, rho, q, guaranteed,
                       {"hull": t1 - t0, "epsilon": t2 - t1}, sigma)

    @property
    def n_contacts(self) -> int:
        return self.example.n_contacts

    @property
    def acceptance(self) -> NDArray[np.float64]:
        """The bounds a candidate must meet: ``(Y(c) alpha) . n_h >= acceptance_h``, shape (H,),
        read-only: :meth:`acceptance_bounds`, computed once when the family is made."""
        return self._acceptance  # type: ignore[attr-defined]

    def acceptance_bounds(self) -> NDArray[np.float64]:
        """The bounds a candidate must meet: ``(Y(c) alpha) . n_h >= acceptance_h``, shape (H,),
        computed anew (a writable array; :attr:`acceptance` is the family's own copy).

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
            sigma = self.task_support
            relax = self.epsilon == 0
            relax &= sigma < -TOL.zero_offset * self.task.scale
            at = np.flatnonzero(relax)
            if len(at):
                slack = self.beta * self.example_quality * np.abs(sigma[at]) / 2.0
                bound[at] = -np.minimum(TOL.zero_facet_slack * scale, slack)
        return bound

    def constraints(self, n: int) -> tuple[NDArray[np.int64], list[NDArray[np.int64]]]:
        """Facets of contact ``n`` and, per extreme with nonempty ``rho``, their positions."""
        sets = [r for r in self.rho[n] if len(r)]
        if not sets:
            return np.zeros(0, dtype=np.int64), []
        # the sorted union by a mark per facet, and each facet's place in it by a lookup
        # table (what np.unique and np.searchsorted give, at a fraction of their cost)
        mark = np.zeros(self.hull.n_facets, dtype=bool)
        for r in sets:
            mark[r] = True
        union = np.flatnonzero(mark)
        place = np.empty(len(mark), dtype=np.int64)
        place[union] = np.arange(len(union), dtype=np.int64)
        return union, [place[r] for r in sets]

    def candidate_wrenches(
        self, n: int, positions: ArrayLike, normals: ArrayLike
    ) -> NDArray[np.float64]:
        """``Y(c)`` of candidates for contact ``n`` (its model), shape (S, L, D)."""
        return self.example.candidate_wrenches(n, positions, normals)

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
        if len(wrenches) == 0:
            return np.zeros(0)
        p = np.matmul(wrenches, self.hull.normals[union].T) - self._acceptance[union]
        step = 32  # small block-diagonal LPs: HiGHS slows down on very large ones
        return np.min([
            np.concatenate([lp_margins(p[i : i + step][:, :, cols])
                            for i in range(0, len(p), step)])
            for cols in groups
        ], axis=0)

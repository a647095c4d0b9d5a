"""Constraints of a contact and the screening that rejects most candidates cheaply.

A few screening facets, picked greedily (set cover, :func:`greedy_cover`) on a subset
(:func:`screening_facets`), are applied as a cascade with compaction (:func:`cascade`):
a facet whose best extreme already fails rejects the candidate exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .blas import single_threaded_blas
from .kernel import GameCache, gather_rows

TRAIN = 256
TRAIN2 = 128
GUESS_VOTES = 16
SCREEN_MAX = 32
SCREEN_COVER = 0.998
SCREEN_MIN_CANDIDATES = 256
RECENT = 8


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
    recent : ndarray of int or None
        The compiled kernel's latest rejecting facets (rows of the ordered
        facets, ``-1`` for none), most recent first.
    games : GameCache or None
        The compiled kernel's guesses for the games (each group's last
        certifying mixture, the latest rejecting facet mixtures).
    """

    first: NDArray[np.int64] | None = None
    second: NDArray[np.int64] | None = None
    guess: NDArray[np.int64] | None = None
    recent: NDArray[np.int64] | None = None
    games: GameCache | None = None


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
    ordered_normals_t : ndarray, shape (D, R)
        ``ordered_normals`` component major (contiguous), for the compiled kernel.
    ordered_normals_t32 : ndarray of float32, shape (D, R)
        The same rounded to float32, for the kernel's float32 test.
    ordered_bounds_32 : ndarray of float32, shape (R,)
        ``ordered_bounds`` rounded up to float32 (:func:`~.kernel.bounds_up`), for the
        kernel's float32 test with a threshold of 0.
    """

    normals: NDArray[np.float64]
    bounds: NDArray[np.float64]
    groups: list[NDArray[np.int64]]
    ordered_normals: NDArray[np.float64]
    ordered_bounds: NDArray[np.float64]
    starts: NDArray[np.int64]
    ordered_normals_t: NDArray[np.float64]
    ordered_normals_t32: NDArray[np.float32]
    ordered_bounds_32: NDArray[np.float32]

    @classmethod
    def of(cls, normals: NDArray[np.float64], bounds: NDArray[np.float64],
           groups: list[NDArray[np.int64]]) -> ConstraintSet:
        normals = np.ascontiguousarray(normals, dtype=np.float64)
        bounds = np.ascontiguousarray(bounds, dtype=np.float64)
        order = np.concatenate(groups) if groups else np.zeros(0, dtype=np.int64)
        sizes = [len(g) for g in groups]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if groups else \
            np.zeros(0, dtype=np.int64)
        ordered, ordered_t, low, ordered_b, low_b = gather_rows(normals, bounds, order)
        return cls(normals, bounds, list(groups), ordered, ordered_b, starts, ordered_t, low,
                   low_b)

    def block(self, g: int) -> slice:
        """Rows of group ``g`` among the ordered rows."""
        start = int(self.starts[g])
        return slice(start, start + len(self.groups[g]))


@dataclass(frozen=True, eq=False)
class JointConstraints:
    """Every contact's facets in one array, contact after contact and group after group.

    Contact ``n``'s rows are those of its :class:`ConstraintSet` (``ordered_normals``):
    the facets of each extreme with nonempty ``rho_{n,l}`` in turn. For the compiled
    growth of all contacts in one call (:func:`~.decide.grow_all_prepared`).

    Attributes
    ----------
    normals : ndarray, shape (R, D)
    normals_t : ndarray, shape (D, R)
        ``normals`` component major (contiguous).
    normals_t32 : ndarray of float32, shape (D, R)
        The same rounded to float32, for the kernel's float32 test.
    bounds : ndarray, shape (R,)
        ``b_h`` (acceptance bounds).
    bounds_32 : ndarray of float32, shape (R,)
        ``bounds`` rounded up to float32 (:func:`~.kernel.bounds_up`), for the kernel's
        float32 test with a threshold of 0.
    starts, ends : ndarray of int, shape (N, G)
        Rows ``starts[n, g]:ends[n, g]`` are contact ``n``'s group ``g``; ``G`` is the most
        groups of any contact, and a contact with fewer has empty groups after its own
        (``starts == ends``, at the end of its rows).
    groups : ndarray of int, shape (N,)
        How many groups each contact has.
    """

    normals: NDArray[np.float64]
    normals_t: NDArray[np.float64]
    normals_t32: NDArray[np.float32]
    bounds: NDArray[np.float64]
    bounds_32: NDArray[np.float32]
    starts: NDArray[np.int64]
    ends: NDArray[np.int64]
    groups: NDArray[np.int64]

    @classmethod
    def of(cls, normals: NDArray[np.float64], bounds: NDArray[np.float64],
           rho: list[list[NDArray[np.int64]]]) -> JointConstraints:
        """From the facets ``normals`` (H, D), their ``bounds`` (H,) and each contact's
        ``rho[n][l]`` (facet indices per extreme; empty ones are left out)."""
        sets = [[r for r in per if len(r)] for per in rho]
        width = max([1] + [len(g) for g in sets])
        first: list[list[int]] = []
        last: list[list[int]] = []
        row = 0
        for g in sets:  # plain lists: a few dozen groups
            first.append([])
            last.append([])
            for r in g:
                first[-1].append(row)
                row += len(r)
                last[-1].append(row)
            first[-1] += [row] * (width - len(g))
            last[-1] += [row] * (width - len(g))
        flat = [r for g in sets for r in g]
        rows = np.concatenate(flat) if flat else np.zeros(0, dtype=np.int64)
        ordered, ordered_t, low, ordered_b, low_b = gather_rows(normals, bounds, rows)
        return cls(ordered, ordered_t, low, ordered_b, low_b, np.array(first, dtype=np.int64),
                   np.array(last, dtype=np.int64),
                   np.array([len(g) for g in sets], dtype=np.int64))



def component_major(wrenches: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(S, L, D)`` -> contiguous ``(D, L, S)``."""
    return np.ascontiguousarray(np.transpose(wrenches, (2, 1, 0)))


def products(normals: NDArray[np.float64], yt: NDArray[np.float64]) -> NDArray[np.float64]:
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
    train = wrenches[rng.choice(s, size=min(s, TRAIN), replace=False)]
    with single_threaded_blas():
        best = products(normals, component_major(train)).max(axis=1) - bounds[:, None]
    return greedy_cover((best < threshold).T)


def greedy_cover(rejects: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Columns of ``rejects`` (T, U) that cover most rows, greedily, most useful first."""
    chosen: list[int] = []
    open_ = rejects.any(axis=1)
    target = max(1, int(open_.sum()))
    while open_.any() and len(chosen) < SCREEN_MAX:
        gain = rejects[open_].sum(axis=0)
        h = int(np.argmax(gain))
        if gain[h] == 0:
            break
        chosen.append(h)
        open_ &= ~rejects[:, h]
        if open_.sum() <= (1 - SCREEN_COVER) * target:
            break
    return np.array(chosen, dtype=np.int64)


def cascade(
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
        best = products(normals[block], sub).max(axis=1)  # (k, s')
        best = best.reshape(len(block), -1, corners).max(axis=2)
        keep = ~(best < (bounds[block] + threshold)[:, None]).any(axis=0)
        alive = alive[keep]
        start += size
        size *= 2
        if start < len(order) and not keep.all():
            cand = (alive[:, None] * corners + np.arange(corners)).reshape(-1)
            sub = yt[:, :, cand]
    return alive

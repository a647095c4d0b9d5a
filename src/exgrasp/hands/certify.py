"""Certifying a hand grasp from the contacts MuJoCo reports.

For every example contact ``n`` (of link ``L_n``), the actual contacts of
``L_n`` that touch (signed distance at most ``PHYSICS.touch``)
are tested with the family's exact membership test (``Family.contains``, run on
facet tables prepared once per fit, :func:`contact_tables`); one
member is enough: one member is reported for region ``n`` (see below), with
a certified margin: the best of a few simplex points' (:func:`vertex_margin`,
:func:`simplex_margins`: the vertices, then edge midpoints and the centre; a lower bound
on the LP margin) when that is ``>= 0``, else the LP's (``Family.margin``). MuJoCo may report up
to four points per geom pair: they are not merged here, each is tested on its
own as a contact (a point on the object with MuJoCo's outward normal), so the
certificate rests on contacts MuJoCo reported, never on an average. The member
reported is the deepest whose simplex-point bound is ``>= 0`` (no LP), else the
deepest, with the LP's margin. Two
example contacts on one link may be certified by the same actual contact.

Every other touching contact only adds wrenches: the hull only grows, so
``Q(C) >= beta Q(G)`` holds for the whole contact set. ``Q(C)`` recomputed on
the touching contacts (each with the contact model of its link's example
contact, or of contact 0 for links the example does not use) is reported too,
on a subset (:func:`quality_subset`): the certified contacts, then every other
contact unless one already kept on the same link lies within
``PHYSICS.quality_merge`` of it with a normal within :data:`QUALITY_MERGE_COS`.
The dropped ones are near-duplicates (MuJoCo's several points of one geom
pair); since the hull only grows, the reported ``quality`` is a lower bound on
Q of all touching contacts and still at least ``beta Q(G)``. It only speeds up
the computation (many contacts on CoACD pieces); the certificate never uses it.
For a polytope task (the gravity task) the reported Q is one LP
(:func:`~exgrasp.hands.quality.quality_block_lp`, Definition 5 directly: 3-5 ms
where the 6-D hull took 4-60 ms), for a ball task the hull (eq. 15).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import DegenerateExampleError
from .quality import quality_block_lp
from .scene import Contacts
from .upstream import PHYSICS, Family, decide_membership, quality

QUALITY_MERGE_COS = 0.95
"""... if their outward normals also agree to this cosine (about 18 degrees)."""
SIMPLEX_TRIES = 8
"""When no member's simplex vertex certifies it, the deepest this many members are tried
on the simplex's edge midpoints and centre before the LP."""


@dataclass(frozen=True)
class Certificate:
    """A certified hand grasp's contacts.

    Attributes
    ----------
    chosen : ndarray of int, shape (N,)
        Index into ``contacts`` of the actual contact certified in region ``n``.
    margins : ndarray, shape (N,)
        Certified LP margin of each chosen contact (``>= 0``).
    contacts : Contacts
        Every touching hand-object contact.
    quality : float
        ``Q(C)`` recomputed on ``contacts[quality_kept]`` (a lower bound on Q of all of
        ``contacts``, at least ``guaranteed``).
    guaranteed : float
        ``beta Q(G)`` (the family's guaranteed quality).
    """

    chosen: NDArray[np.int64]
    margins: NDArray[np.float64]
    contacts: Contacts
    quality: float
    guaranteed: float
    quality_kept: NDArray[np.int64] | None = None
    """Indices of ``contacts`` the reported ``quality`` used (None: all)."""


def contact_wrench_set(family: Family, links: tuple[str, ...], contacts: Contacts) -> NDArray[np.float64]:
    """Wrench extremes (M, 6) of ``contacts``, each with its link's example contact model
    (contact 0's for links the example does not use), in the order of ``contacts``."""
    if not len(contacts):
        return np.zeros((0, 6))
    model = np.array([links.index(lk) if lk in links else 0 for lk in contacts.links])
    blocks: list[NDArray[np.float64]] = [np.zeros((0, 6))] * len(contacts)
    for n in np.unique(model):
        idx = np.flatnonzero(model == n)
        y = family.candidate_wrenches(int(n), contacts.points[idx], contacts.normals[idx])
        for i, yk in zip(idx, y, strict=True):
            blocks[i] = yk
    return np.concatenate(blocks, axis=0)


def model_groups(family: Family) -> NDArray[np.int64]:
    """Per example contact, the first example contact with the same contact model, shape (N,):
    contacts of one model share their candidate wrenches, so they are computed once
    (:func:`wrench_table`)."""
    models = getattr(family.example, "models", None)
    if models is None:
        return np.arange(family.n_contacts, dtype=np.int64)
    return np.array([next(k for k in range(n + 1) if models[k] == models[n])
                     for n in range(family.n_contacts)], dtype=np.int64)


def wrench_table(family: Family, contacts: Contacts, groups: NDArray[np.int64],
                 needed: NDArray[np.int64] | None = None) -> dict[int, NDArray[np.float64]]:
    """Candidate wrenches (C, L, D) of every contact in ``contacts`` under each contact model
    ``g`` of ``groups`` (:func:`model_groups`; only those in ``needed`` when given), one
    ``Family.candidate_wrenches`` call per model. Row ``i`` equals the wrenches of contact
    ``i`` alone (the computation is row by row), so slicing the table changes no number."""
    keys = np.unique(groups if needed is None else groups[needed])
    return {int(g): family.candidate_wrenches(int(g), contacts.points, contacts.normals)
            for g in keys}


def quality_subset(contacts: Contacts, first: NDArray[np.int64]) -> NDArray[np.int64]:
    """Indices (sorted) of the contacts kept for the reported Q: ``first``, then greedily every
    contact with no kept contact of its link within ``PHYSICS.quality_merge`` and
    :data:`QUALITY_MERGE_COS` (see the module docstring). A subset: Q on it is a lower bound."""
    kept = [int(i) for i in dict.fromkeys(np.asarray(first, dtype=np.int64).tolist())]
    order = np.argsort(contacts.distances, kind="stable")  # deepest first
    for i in order:
        i = int(i)
        if i in kept:
            continue
        same = [k for k in kept if contacts.links[k] == contacts.links[i]]
        if same:
            near = np.linalg.norm(contacts.points[same] - contacts.points[i], axis=1) < PHYSICS.quality_merge
            alike = contacts.normals[same] @ contacts.normals[i] > QUALITY_MERGE_COS
            if np.any(near & alike):
                continue
        kept.append(i)
    return np.array(sorted(kept), dtype=np.int64)


def simplex_points(size: int) -> NDArray[np.float64]:
    """Points of the probability simplex in R^size, shape (S, size): its vertices, the
    midpoints of its edges and its centre (each row >= 0, summing to 1)."""
    eye = np.eye(size)
    i, j = np.triu_indices(size, 1)
    return np.vstack([eye, (eye[i] + eye[j]) / 2.0, np.full((1, size), 1.0 / size)])


def vertex_margin(family: Family, n: int, wrenches: NDArray[np.float64],
                  acceptance: NDArray[np.float64]) -> float:
    """A certified lower bound on ``Family.margin`` for one candidate, shape (L, D) extremes.

    For each group (extreme ``l`` of the example contact with nonempty ``rho``) the best
    of a few points ``alpha`` of the simplex (:func:`simplex_points`: vertices, edge
    midpoints, centre), ``max_alpha min_h (Y alpha . n_h - acceptance_h)``; the minimum
    over the groups. Every such ``alpha`` is feasible in the margin's LP, so this never
    exceeds the LP margin; the midpoints and the centre certify members that no single
    extreme does alone (it then spares the LP).
    """
    union, groups = family.constraints(n)
    if not groups:
        return float("inf")
    p = wrenches @ family.hull.normals[union].T - acceptance[union]  # (L, |union|)
    p = simplex_points(len(p)) @ p  # (S, |union|): Y alpha . n_h - acceptance_h, linear in alpha
    return float(min(p[:, cols].min(axis=1).max() for cols in groups))


@dataclass(frozen=True)
class ContactTable:
    """The facets that constrain one example contact, prepared once per fit.

    ``normals`` (U, D) and ``bounds`` (U,): the union of its ``rho_{n,l}`` and the
    family's acceptance there; ``groups``: per extreme with nonempty ``rho``, positions in
    the union; ``order``/``starts``: the groups concatenated, and where each begins (for
    one ``minimum.reduceat``); ``ordered_normals`` (len(order), D) and ``ordered_bounds``:
    ``normals[order]`` and ``bounds[order]``, contiguous (one product gives every group's
    columns in place).
    """

    normals: NDArray[np.float64]
    bounds: NDArray[np.float64]
    groups: tuple[NDArray[np.int64], ...]
    order: NDArray[np.int64]
    starts: NDArray[np.int64]
    ordered_normals: NDArray[np.float64]
    ordered_bounds: NDArray[np.float64]


def contact_tables(family: Family, acceptance: NDArray[np.float64] | None = None
                   ) -> tuple[ContactTable, ...]:
    """One :class:`ContactTable` per example contact (``acceptance``: ``family.acceptance``)."""
    acc = family.acceptance if acceptance is None else acceptance
    out = []
    for n in range(family.n_contacts):
        union, groups = family.constraints(n)
        sizes = [len(g) for g in groups]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if groups \
            else np.zeros(0, dtype=np.int64)
        order = np.concatenate(groups) if groups else np.zeros(0, dtype=np.int64)
        normals = np.ascontiguousarray(family.hull.normals[union])
        bounds = np.ascontiguousarray(acc[union])
        out.append(ContactTable(normals, bounds, tuple(groups), order, starts,
                                np.ascontiguousarray(normals[order]),
                                np.ascontiguousarray(bounds[order])))
    return tuple(out)


def simplex_margins(family: Family, n: int, wrenches: NDArray[np.float64],
                    acceptance: NDArray[np.float64], points: NDArray[np.float64] | None = None,
                    *, table: ContactTable | None = None) -> NDArray[np.float64]:
    """Certified lower bounds on ``Family.margin`` of many candidates, ``wrenches`` (C, L, D)
    -> (C,): per group the best of the simplex points ``points`` (S, L) (default: the L
    vertices), the minimum over the groups (see :func:`vertex_margin`). ``table``: contact
    ``n``'s :class:`ContactTable` (built from ``family`` and ``acceptance`` when None)."""
    if table is None:
        table = contact_tables(family, acceptance)[n]
    if not table.groups:
        return np.full(len(wrenches), np.inf)
    if len(wrenches) == 0:
        return np.zeros(0)
    y = np.asarray(wrenches, dtype=np.float64)
    if points is not None:
        # Y alpha . n_h - a_h = sum_l alpha_l (y_l . n_h - a_h): the simplex points' wrenches
        y = np.matmul(points, y)  # (C, S, D)
    c, s, dim = y.shape
    # one (C S, D) x (D, |order|) product: every group's facets in place, no gather
    p = y.reshape(c * s, dim) @ table.ordered_normals.T
    p -= table.ordered_bounds
    per_group = np.minimum.reduceat(p.reshape(c, s, -1), table.starts, axis=2)  # (C, S, G)
    return per_group.max(axis=1).min(axis=1)


def reported_quality(family: Family, wrenches: NDArray[np.float64]) -> float:
    """``Q`` of the wrench extremes (M, 6) for the family's task: one LP
    (:func:`~exgrasp.hands.quality.quality_block_lp`) for a polytope task, else the hull."""
    task = family.task
    if task.kind == "polytope" and task.points is not None:
        return quality_block_lp(wrenches, task.points)
    try:
        return float(quality(wrenches, task))
    except DegenerateExampleError:  # pragma: no cover - a superset of a certified grasp spans
        return 0.0


def certify(family: Family, links: tuple[str, ...], contacts: Contacts,
            acceptance: NDArray[np.float64] | None = None, *,
            exact_quality: bool = False,
            tables: tuple[ContactTable, ...] | None = None,
            model_groups_of: NDArray[np.int64] | None = None) -> Certificate | str:
    """A :class:`Certificate`, or the reason there is none (a short text).

    ``acceptance``: ``family.acceptance``, computed once by the caller for speed.
    ``exact_quality``: the reported Q on every touching contact (no subset; slower).
    ``tables``: :func:`contact_tables` of the family, prepared once by the caller for speed.
    ``model_groups_of``: :func:`model_groups` of the family, likewise. The candidate wrenches
    of all touching contacts are computed once per contact model (:func:`wrench_table`) and
    serve both the membership tests and the reported Q.
    Membership is the family's exact test (``decide_membership`` on the facets and bounds
    of ``Family.contains_wrenches``).
    """
    if acceptance is None:
        acceptance = family.acceptance
    if tables is None:
        tables = contact_tables(family, acceptance)
    touching = contacts.select(contacts.distances <= PHYSICS.touch)
    candidates = []
    for link in links:
        idx = np.flatnonzero(np.array([lk == link for lk in touching.links], dtype=bool))
        if len(idx) == 0:
            return "a labelled link does not touch"
        candidates.append(idx)
    groups = model_groups(family) if model_groups_of is None else model_groups_of
    # the model each touching contact gets in the reported Q: its link's example contact's
    quality_model = np.array([groups[links.index(lk)] if lk in links else groups[0]
                              for lk in touching.links], dtype=np.int64)
    table = wrench_table(family, touching, groups, np.concatenate([groups, quality_model]))
    wrenches_of, members_of = [], []
    for n, idx in enumerate(candidates):
        y = table[int(groups[n])][idx]  # (C, L, D)
        t = tables[n]
        inside = decide_membership(np.ascontiguousarray(y), t.normals, t.bounds, list(t.groups), 0.0)
        if not inside.any():
            return "a contact lies outside its region"
        order = np.argsort(touching.distances[idx[inside]], kind="stable")  # deepest first
        members_of.append(idx[inside][order])
        wrenches_of.append(y[inside][order])
    chosen, margins = [], []
    for n, (members, y) in enumerate(zip(members_of, wrenches_of, strict=True)):
        # LPs only once every region has a member, and only when no simplex point certifies
        t = tables[n]
        bound = simplex_margins(family, n, y, acceptance, table=t)  # the vertices: cheapest
        if not np.any(bound >= 0):  # edge midpoints and centre, for the deepest few
            bound = simplex_margins(family, n, y[:SIMPLEX_TRIES], acceptance,
                                    simplex_points(y.shape[1]), table=t)
        k = int(np.flatnonzero(bound >= 0)[0]) if np.any(bound >= 0) else 0
        best, margin = int(members[k]), float(bound[k])
        if margin < 0:  # no simplex point certifies any member: the LP (one per group), deepest
            margin = float(family.margin(n, y[:1])[0])
        if not margin >= 0:  # pragma: no cover - membership and LP disagree: a bug
            return "membership and its LP margin disagree"
        chosen.append(best)
        margins.append(margin)
    chosen_idx = np.array(chosen, dtype=np.int64)
    kept = (np.arange(len(touching), dtype=np.int64) if exact_quality
            else quality_subset(touching, chosen_idx))
    blocks = [table[int(quality_model[i])][i] for i in kept]  # contact_wrench_set on kept
    q = reported_quality(family, np.concatenate(blocks, axis=0) if blocks else np.zeros((0, 6)))
    return Certificate(chosen_idx, np.array(margins), touching, float(q),
                       float(family.guaranteed_quality), kept)

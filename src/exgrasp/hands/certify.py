"""Certifying a hand grasp from the contacts MuJoCo reports.

For every example contact ``n`` (of link ``L_n``), the actual contacts of
``L_n`` that touch (signed distance at most :data:`~exgrasp.hands.kinematics.TOUCH`)
are tested with the family's exact membership test (``Family.contains``); one
member is enough: the deepest member is the one reported for region ``n``, with
a certified margin: the best simplex vertex's (:func:`vertex_margin`, a lower bound
on the LP margin) when that is ``>= 0``, else the LP's (``Family.margin``). MuJoCo may report up
to four points per geom pair: they are not merged here, each is tested on its
own as a contact (a point on the object with MuJoCo's outward normal), so the
certificate rests on contacts MuJoCo reported, never on an average. Two
example contacts on one link may be certified by the same actual contact.

Every other touching contact only adds wrenches: the hull only grows, so
``Q(C) >= beta Q(G)`` holds for the whole contact set; ``Q(C)`` recomputed on
all touching contacts (each with the contact model of its link's example
contact, or of contact 0 for links the example does not use) is reported too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import DegenerateExampleError
from .kinematics import TOUCH
from .scene import Contacts
from .upstream import Family, quality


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
        ``Q(C)`` recomputed on all of ``contacts``.
    guaranteed : float
        ``beta Q(G)`` (the family's guaranteed quality).
    """

    chosen: NDArray[np.int64]
    margins: NDArray[np.float64]
    contacts: Contacts
    quality: float
    guaranteed: float


def contact_wrench_set(family: Family, links: tuple[str, ...], contacts: Contacts) -> NDArray[np.float64]:
    """Wrench extremes (M, 6) of ``contacts``, each with its link's example contact model."""
    blocks = []
    for k in range(len(contacts)):
        n = links.index(contacts.links[k]) if contacts.links[k] in links else 0
        blocks.append(family.candidate_wrenches(n, contacts.points[k : k + 1],
                                                contacts.normals[k : k + 1])[0])
    return np.concatenate(blocks, axis=0) if blocks else np.zeros((0, 6))


def vertex_margin(family: Family, n: int, wrenches: NDArray[np.float64],
                  acceptance: NDArray[np.float64]) -> float:
    """A certified lower bound on ``Family.margin`` for one candidate, shape (L, D) extremes.

    For each group (extreme ``l`` of the example contact with nonempty ``rho``) the best
    vertex of the simplex, ``max_j min_h (Y_j . n_h - acceptance_h)``; the minimum over the
    groups. Every vertex is a feasible ``alpha``, so this never exceeds the LP margin.
    """
    union, groups = family.constraints(n)
    if not groups:
        return float("inf")
    p = wrenches @ family.hull.normals[union].T - acceptance[union]  # (L, |union|)
    return float(min(p[:, cols].min(axis=1).max() for cols in groups))


def certify(family: Family, links: tuple[str, ...], contacts: Contacts,
            acceptance: NDArray[np.float64] | None = None) -> Certificate | str:
    """A :class:`Certificate`, or the reason there is none (a short text).

    ``acceptance``: ``family.acceptance``, computed once by the caller for speed.
    """
    if acceptance is None:
        acceptance = family.acceptance
    touching = contacts.select(contacts.distances <= TOUCH)
    candidates = []
    for link in links:
        idx = np.flatnonzero(np.array([lk == link for lk in touching.links], dtype=bool))
        if len(idx) == 0:
            return "a labelled link does not touch"
        candidates.append(idx)
    members_of = []
    for n, idx in enumerate(candidates):
        inside = family.contains(n, touching.points[idx], touching.normals[idx])
        if not inside.any():
            return "a contact lies outside its region"
        members_of.append(idx[inside])
    chosen, margins = [], []
    for n, members in enumerate(members_of):  # LPs only once every region has a member
        best = int(members[np.argmin(touching.distances[members])])  # the deepest member
        y = family.candidate_wrenches(n, touching.points[best : best + 1],
                                      touching.normals[best : best + 1])
        margin = vertex_margin(family, n, y[0], acceptance)
        if margin < 0:  # no vertex certifies it alone: the LP (one per group)
            margin = float(family.margin(n, y)[0])
        if not margin >= 0:  # pragma: no cover - membership and LP disagree: a bug
            return "membership and its LP margin disagree"
        chosen.append(best)
        margins.append(margin)
    try:
        q = quality(contact_wrench_set(family, links, touching), family.task)
    except DegenerateExampleError:  # pragma: no cover - a superset of a certified grasp spans
        q = 0.0
    return Certificate(np.array(chosen, dtype=np.int64), np.array(margins), touching, float(q),
                       float(family.guaranteed_quality))

"""A default example of any hand: close from a small set of pre-grasps, keep the best.

``hand example --close`` without a pose tries every pre-grasp of
:func:`pregrasp_candidates` (deterministic: the hand on each side ``+x, -x, +y,
-y, +z, -z`` of the object's bounding box about its centre of mass, palm toward
the centre of mass, at each wrist roll of :data:`ROLLS` about the approach axis,
joints at rest), closes each in MuJoCo as :func:`~exgrasp.hands.example.hand_example`
does (wrist along the palm normal until it touches, then the fingers), and keeps
the best by this rule, in order:

1. the candidate closed (it touched the object, its wrenches gave a hull);
2. penetration at most ``PHYSICS.penetration`` (1 mm, :mod:`exgrasp.tol`) and no
   self-collision (at most ``PHYSICS.self_penetration``);
3. force closure (Proposition 1, :func:`exgrasp.core.quality.assess` on the
   grasp's wrench extremes);
4. fewer *off-face* contacts: contacts whose outward normal (MuJoCo's) is more
   than :data:`OFF_FACE_DEG` from the normal of the mesh triangle closest to the
   contact point (contacts on an edge or a rim, with a normal between two faces).
   The regions are made of surface samples carrying their face's normal, so such
   a contact's region is often empty (no sample is a member) and ``hand fit``
   then finds nothing (docs/hands.md, "Default pre-grasp");
5. the highest ``Q(G)`` for the unit ball task (eq. 15);
6. more links touching, then more contacts;
7. the earlier candidate (the order of :func:`pregrasp_candidates`).

The standoff is not varied: the approach moves the wrist until the hand touches,
so the starting distance only sets where the approach starts.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DegenerateExampleError, ExgraspWarning, InputError
from .example import (
    AXES,
    PREGRASP_STANDOFF,
    HandExample,
    example_summary,
    hand_example,
    pregrasp_pose,
    shortest_axis,
)
from .model import Hand
from .scene import Pose, build_scene
from .upstream import PHYSICS, ObjectMesh, assess, ball_task, closest_points

OFF_FACE_DEG = 20.0
"""A contact whose normal is farther than this (degrees) from its closest triangle's is off-face."""
ROLLS = (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)
"""Wrist rolls (rad) about the approach axis tried for each side."""


@dataclass(frozen=True)
class Candidate:
    """One pre-grasp: the side ``axis`` (one of ``AXES``), the ``roll`` (rad) and the wrist pose."""

    index: int
    axis: str
    roll: float
    wrist: Pose

    @property
    def label(self) -> str:
        return f"{self.axis} roll {math.degrees(self.roll):.0f} deg"


@dataclass(frozen=True)
class Outcome:
    """What closing from one candidate gave.

    ``failure`` is None when it closed to an example; then ``force_closure``,
    ``quality`` (``Q(G)``, unit ball task), ``contacts``, ``links`` and
    ``off_face`` (counts, see the module docstring) are measured.
    """

    candidate: Candidate
    failure: str | None
    force_closure: bool = False
    quality: float = 0.0
    contacts: int = 0
    links: int = 0
    off_face: int = 0
    penetration: float = 0.0
    self_penetration: float = 0.0

    @property
    def physical(self) -> bool:
        return (self.penetration <= PHYSICS.penetration
                and self.self_penetration <= PHYSICS.self_penetration)

    def rank(self) -> tuple[bool, bool, bool, int, float, int, int, int]:
        """The sort key of the module docstring's rule (larger is better)."""
        return (self.failure is None, self.physical, self.force_closure, -self.off_face,
                self.quality, self.links, self.contacts, -self.candidate.index)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"candidate": self.candidate.label, "axis": self.candidate.axis,
                               "roll": self.candidate.roll}
        if self.failure is not None:
            return out | {"failure": self.failure}
        return out | {"force_closure": self.force_closure, "quality": self.quality,
                      "contacts": self.contacts, "links": self.links, "off_face": self.off_face,
                      "penetration": self.penetration}


@dataclass(frozen=True)
class PregraspSearch:
    """The chosen example, its outcome and every outcome, in candidate order."""

    example: HandExample
    chosen: Outcome
    outcomes: tuple[Outcome, ...]

    def summary(self) -> dict[str, Any]:
        """:func:`~exgrasp.hands.example.example_summary` plus a ``pregrasp`` entry."""
        c = self.chosen
        return example_summary(self.example) | {"pregrasp": {
            "chosen": c.candidate.label, "axis": c.candidate.axis, "roll": c.candidate.roll,
            "tried": len(self.outcomes),
            "force_closure_candidates": sum(o.force_closure and o.physical for o in self.outcomes),
            "force_closure": c.force_closure, "quality": c.quality,
            "candidates": [o.to_dict() for o in self.outcomes],
            "off_face": c.off_face,
            "rule": "force closure, then fewer off-face contacts, then the highest Q(G) (unit "
                    "ball task), then more links and contacts touching, among candidates within "
                    "1 mm penetration"}}


def pregrasp_candidates(hand: Hand, obj: ObjectMesh, *, axes: tuple[str, ...] = AXES,
                        rolls: tuple[float, ...] = ROLLS,
                        standoff: float = PREGRASP_STANDOFF) -> tuple[Candidate, ...]:
    """The pre-grasps tried, side by side then roll by roll (``len(axes) * len(rolls)``)."""
    scene = build_scene(hand, obj)
    out = []
    for axis in axes:
        for roll in rolls:
            wrist = pregrasp_pose(scene, obj, axis, float(roll), standoff)
            out.append(Candidate(len(out), axis, float(roll), wrist))
    return tuple(out)


def off_face_angles(obj: ObjectMesh, points: Any, normals: Any) -> Any:
    """Angle (degrees, shape (N,)) between each normal (N, 3) and the normal of the mesh
    triangle closest to its point (N, 3, m)."""
    _, _, face = closest_points(obj.vertices, obj.faces, points)
    cos = np.einsum("ij,ij->i", obj.face_normals[face], np.asarray(normals, dtype=np.float64))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def off_face_count(obj: ObjectMesh, ex: HandExample) -> int:
    """Contacts of ``ex`` more than :data:`OFF_FACE_DEG` off their closest triangle's normal."""
    return int(np.count_nonzero(off_face_angles(obj, ex.contacts.points, ex.contacts.normals)
                                > OFF_FACE_DEG))


def close_candidate(hand: Hand, obj: ObjectMesh, cand: Candidate, *, friction: float = 0.6,
                    edges: int = 6) -> tuple[Outcome, HandExample | None, list[warnings.WarningMessage]]:
    """Close ``hand`` from ``cand``; its outcome, example (None on failure) and warnings."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ex = hand_example(hand, obj, wrist=cand.wrist, close=True, friction=friction,
                              edges=edges)
        except InputError as exc:  # the hand closed without touching
            return Outcome(cand, str(exc)), None, list(caught)
        try:
            report = assess(ex.grasp.extremes()[0], ball_task())
        except DegenerateExampleError as exc:
            return Outcome(cand, f"no hull: {exc}"), None, list(caught)
    outcome = Outcome(cand, None, bool(report.force_closure), float(report.quality),
                      len(ex.contacts), len(set(ex.contacts.links)), off_face_count(obj, ex),
                      ex.penetration, ex.self_penetration)
    return outcome, ex, list(caught)


def search_pregrasp(hand: Hand, obj: ObjectMesh, *, axes: tuple[str, ...] = AXES,
                    rolls: tuple[float, ...] = ROLLS, friction: float = 0.6,
                    edges: int = 6) -> PregraspSearch:
    """Close from every candidate and keep the best (the rule of the module docstring).

    The chosen candidate's warnings (scale, penetration) are re-issued; when no
    candidate is force-closure an :class:`~exgrasp.errors.ExgraspWarning` says so.

    Raises
    ------
    InputError
        No candidate touches the object.
    """
    results = [close_candidate(hand, obj, c, friction=friction, edges=edges)
               for c in pregrasp_candidates(hand, obj, axes=axes, rolls=rolls)]
    outcomes = tuple(r[0] for r in results)
    best = max(range(len(results)), key=lambda i: outcomes[i].rank())
    chosen, ex, caught = results[best]
    if ex is None:
        raise InputError(f"hand example: no default pre-grasp of {hand.source} touches "
                         f"{obj.source} ({len(outcomes)} tried: {chosen.failure}); pass --pose")
    for w in caught:
        warnings.warn(w.message, w.category, stacklevel=2)
    if not (chosen.force_closure and chosen.physical):
        warnings.warn(f"no default pre-grasp of {hand.source} on {obj.source} gives a "
                      f"force-closure example ({len(outcomes)} tried, best {chosen.candidate.label}: "
                      f"{chosen.links} links, Q = {chosen.quality:.3g}); pass --pose",
                      ExgraspWarning, stacklevel=2)
    return PregraspSearch(ex, chosen, outcomes)


def pregrasp_example(hand: Hand, obj: ObjectMesh, approach: str | None = None, *,
                     friction: float = 0.6, edges: int = 6) -> PregraspSearch:
    """``hand example --close`` without a pose: the search, or one candidate.

    ``approach`` None tries every candidate; ``"shortest"`` the single
    :func:`~exgrasp.hands.example.default_pregrasp` (the shortest bounding-box axis,
    ``+`` side, roll 0); an axis of ``AXES`` that side at roll 0.

    Raises
    ------
    InputError
        ``approach`` not None, ``"shortest"`` or one of ``AXES``; no candidate touches.
    """
    if approach is None:
        return search_pregrasp(hand, obj, friction=friction, edges=edges)
    if approach != "shortest" and approach not in AXES:
        raise InputError(f"--approach: expected shortest or one of {', '.join(AXES)}, "
                         f"got {approach!r}")
    axis = shortest_axis(obj) if approach == "shortest" else approach
    return search_pregrasp(hand, obj, axes=(axis,), rolls=(0.0,), friction=friction, edges=edges)

"""Contact regions of a planar family on a polygon outline, and the ``exgrasp.regions2d/1`` file.

Method (section 8.1 in the plane): candidates are evenly spaced along the
outline (:func:`~exgrasp.outline.sample_outline`); each is tested against
every region with :meth:`Family.contains`, so membership is decided by the same
exact-certificate engine as in 3-D. Runs of consecutive member samples form
the region's arcs; each end of an arc is then refined by bisection between the
last member sample and the first non-member one (about 40 halvings, to
``1e-12`` of the perimeter), every refined end point itself a decided member.
Arc lengths are thus exact at the ends; between two samples inside a run, a
non-member gap narrower than the spacing could go unseen, as with any sampling.
Grasps are drawn only from the decided member samples.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.family import Family
from ..core.membership.decide import MembershipStats
from ..errors import InputError
from ..planar.model import PlanarGrasp
from ..planar.outline import Outline, sample_outline
from ..tol import TOL
from . import draw
from .base import MemberSets
from .draw import RegionPoints
from .file import PLANAR_MEMBERSHIP_FIELDS, contact_head, family_fields, input_provenance, run_fields

PLANAR_REGIONS_FORMAT = "exgrasp.regions2d/1"
_BATCH = 50_000


def place_outline(outline: Outline, family: Family) -> Outline:
    """The outline moved so that its centre of mass is the example's ``center_of_mass``."""
    return outline.translated(np.asarray(family.example.center_of_mass) - outline.center_of_mass)


def runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Maximal circular runs of True in ``mask``: ``(first, count)`` pairs, first in ``[0, S)``.

    A mask that is all True is one run starting at 0.
    """
    m = np.asarray(mask, dtype=bool)
    s = len(m)
    if not m.any():
        return []
    if m.all():
        return [(0, s)]
    starts = np.flatnonzero(m & ~np.roll(m, 1))
    out = []
    for a in starts:
        k = 0
        while m[(a + k) % s]:
            k += 1
        out.append((int(a), int(k)))
    return out


@dataclass(frozen=True, eq=False)
class PlanarRegions(MemberSets):
    """Contact regions of a planar family on one outline.

    Attributes
    ----------
    family : Family
        Built from a :class:`~exgrasp.planar.PlanarGrasp`.
    outline : Outline
        In the example's frame.
    s : ndarray, shape (S,)
        Arc lengths of the candidates (counter-clockwise from vertex 0).
    positions, normals : ndarray, shape (S, 2)
    spacing : float
        Arc length each candidate stands for (perimeter / S).
    members : ndarray of bool, shape (N, S)
    arcs : tuple of ndarray, each shape (k_n, 2)
        Per contact, its arcs as ``[start, length]`` rows (``start`` in
        ``[0, perimeter)``; an arc may run past arc length 0).
    params, timings : dict
    stats : MembershipStats
    """

    family: Family
    outline: Outline
    s: NDArray[np.float64]
    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    spacing: float
    members: NDArray[np.bool_]
    arcs: tuple[NDArray[np.float64], ...]
    params: dict
    timings: dict
    stats: MembershipStats = field(default_factory=MembershipStats)

    @property
    def n_contacts(self) -> int:
        return self.members.shape[0]

    @property
    def lengths(self) -> NDArray[np.float64]:
        """Total arc length of every region, shape (N,) (length units)."""
        return np.array([float(a[:, 1].sum()) if len(a) else 0.0 for a in self.arcs])

    @property
    def sampled_lengths(self) -> NDArray[np.float64]:
        """Member count times the spacing, shape (N,): the length without refinement."""
        return self.members.sum(axis=1) * self.spacing

    @property
    def fractions(self) -> NDArray[np.float64]:
        """Region length over the perimeter, shape (N,)."""
        return self.lengths / self.outline.perimeter

    def arc_points(
        self, n: int, step: float | None = None
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Each arc of region ``n`` as a polyline along the outline, with offset directions.

        Returns
        -------
        list of (points, directions)
            ``points`` (k, 2) on the boundary, the polygon's vertices inside the
            arc included; ``directions`` (k, 2) the outward edge normal there,
            or at a vertex the miter vector (``(n_a + n_b) / (1 + n_a . n_b)``,
            length capped at 3), so that ``points + r * directions`` is the
            boundary offset outward by ``r``.
        """
        out = []
        line = self.outline
        step = step or line.perimeter / 2000.0
        cum = np.concatenate([[0.0], np.cumsum(line.edge_lengths)])
        per = line.perimeter
        normals = line.edge_normals
        for start, length in self.arcs[n]:
            ts = np.linspace(start, start + length, max(2, int(math.ceil(length / step)) + 1))
            k = np.arange(-1, 3)[:, None] * per + cum[None, :-1]
            corners = k[(k > start) & (k < start + length)]
            ts = np.unique(np.concatenate([ts, corners]))
            pos, nor = line.point_at(ts)
            at_corner = np.isin(ts, corners)
            if np.any(at_corner):
                e = line.edge_at(ts[at_corner])
                a, b = normals[(e - 1) % line.n_vertices], normals[e]
                m = (a + b) / np.maximum(1.0 + np.sum(a * b, axis=1), 1e-12)[:, None]
                length_m = np.linalg.norm(m, axis=1)
                m *= (np.minimum(length_m, 3.0) / np.maximum(length_m, 1e-300))[:, None]
                nor = nor.copy()
                nor[at_corner] = m
            out.append((pos, nor))
        return out


def _contains(family: Family, n: int, outline: Outline, s: NDArray[np.float64],
              stats: MembershipStats | None) -> NDArray[np.bool_]:
    pos, nor = outline.point_at(s)
    return family.contains(n, pos, nor, stats)


def _refine(family: Family, n: int, outline: Outline, inside: NDArray[np.float64],
            outside: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Bisect between member arc lengths ``inside`` and non-member ``outside``; return members."""
    lo, hi = inside.copy(), outside.copy()
    if len(lo) == 0:
        return lo
    steps = int(math.ceil(math.log2(max(float(np.abs(hi - lo).max()), tol) / tol))) + 1
    for _ in range(min(steps, 80)):
        mid = 0.5 * (lo + hi)
        ok = _contains(family, n, outline, mid, None)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return lo


def compute_planar_regions(
    family: Family,
    outline: Outline,
    samples: int = 20000,
    refine: bool = True,
    progress: Callable[[int], None] | None = None,
) -> PlanarRegions:
    """Regions of a planar ``family`` on ``outline`` (moved to the example's frame).

    Parameters
    ----------
    family : Family
        Built from a :class:`~exgrasp.planar.PlanarGrasp`.
    outline : Outline
        In its own frame.
    samples : int
        Candidates evenly spaced along the outline.
    refine : bool
        Bisect the ends of every arc (exact arc lengths).
    progress : callable, optional
        Called with the number of candidate decisions done (out of ``N * samples``).
    """
    if not isinstance(family.example, PlanarGrasp):
        raise InputError("planar regions: the family's example is not a planar grasp (exgrasp.grasp2d/1)")
    t0 = time.perf_counter()
    placed = place_outline(outline, family)
    pos, nor, s = sample_outline(placed, samples)
    spacing = placed.perimeter / len(s)
    n_contacts = family.n_contacts
    members = np.zeros((n_contacts, len(s)), dtype=bool)
    stats = MembershipStats()
    done = 0
    for n in range(n_contacts):
        for start in range(0, len(s), _BATCH):
            stop = min(len(s), start + _BATCH)
            members[n, start:stop] = family.contains(n, pos[start:stop], nor[start:stop], stats)
            done += stop - start
            if progress is not None:
                progress(done)
    tol = TOL.refine * placed.perimeter
    arcs = []
    for n in range(n_contacts):
        rs = runs(members[n])
        if not rs:
            arcs.append(np.zeros((0, 2)))
            continue
        if len(rs) == 1 and rs[0][1] == len(s):
            arcs.append(np.array([[0.0, placed.perimeter]]))
            continue
        first = np.array([s[a] for a, _ in rs])
        last = np.array([s[(a + k - 1) % len(s)] + (placed.perimeter if a + k - 1 >= len(s) else 0.0)
                         for a, k in rs])
        if refine:  # both ends of every arc in one bisection
            both = _refine(family, n, placed, np.concatenate([first, last]),
                           np.concatenate([first - spacing, last + spacing]), tol)
            begin, end = both[: len(first)], both[len(first):]
        else:
            begin, end = first - spacing / 2, last + spacing / 2
        arcs.append(np.stack([np.mod(begin, placed.perimeter), end - begin], axis=1))
    for a in (s, pos, nor, members, *arcs):
        a.flags.writeable = False
    elapsed = time.perf_counter() - t0
    timings = dict(family.timings)
    timings["regions"] = elapsed
    timings["total"] = timings.get("hull", 0.0) + timings.get("epsilon", 0.0) + elapsed
    params = {"samples": int(len(s)), "refine": bool(refine), "spacing": float(spacing)}
    return PlanarRegions(family, placed, s, pos, nor, float(spacing), members, tuple(arcs), params,
                         timings, stats)


# --------------------------------------------------------------------------- drawing grasps


PlanarRegionPoints = RegionPoints
"""The member candidates of one planar region: positions (k, 2), normals (k, 2) (no weights)."""


def region_points(regions: PlanarRegions) -> tuple[RegionPoints, ...]:
    """Each region's member candidates (:func:`exgrasp.regions.draw.region_points`)."""
    return draw.region_points(regions)


def draw_planar_grasps(
    example: PlanarGrasp, regions: Sequence[RegionPoints], count: int, seed: int | None = 0
) -> list[PlanarGrasp]:
    """``count`` grasps with one contact drawn uniformly among each region's members.

    :func:`exgrasp.regions.draw.draw_grasps`: the members are evenly spaced along
    the outline, so this is uniform in length.

    Raises
    ------
    InputError
        When a region is empty.
    """
    return draw.draw_grasps(example, regions, count, seed)


# --------------------------------------------------------------------------- JSON


def planar_regions_to_dict(
    regions: PlanarRegions, *, example_source: str = "", task_source: str = "",
    object_source: str | None = None,
) -> dict[str, Any]:
    """The ``exgrasp.regions2d/1`` JSON form (see ``docs/figures.md``).

    The blocks shared with ``exgrasp.regions/1`` come from :mod:`exgrasp.regions.file`;
    planar are ``dim``, the outline, ``epsilon``, ``spacing`` and each region's arcs.
    """
    from ..formats.planar import planar_grasp_to_dict

    fam = regions.family
    out_line = regions.outline
    src = object_source if object_source is not None else out_line.source
    contacts = []
    for n in range(regions.n_contacts):
        pos, nor = regions.points(n)
        s = regions.s[regions.members[n]]
        arcs = []
        for start, length in regions.arcs[n]:
            a, _ = out_line.point_at([start])
            b, _ = out_line.point_at([start + length])
            arcs.append({"start": float(start), "length": float(length), "from": a[0].tolist(),
                         "to": b[0].tolist()})
        contacts.append({
            **contact_head(n, "length", regions.lengths[n], regions.fractions[n]),
            "arcs": arcs,
            "samples": np.round(np.hstack([pos, nor, s[:, None]]), 12).tolist(),
        })
    return {
        "format": PLANAR_REGIONS_FORMAT,
        "dim": int(fam.example.dim),
        "object": {"source": src, "center_of_mass": out_line.center_of_mass.tolist(),
                   "perimeter": out_line.perimeter, "area": out_line.area,
                   "vertices": out_line.vertices.tolist()},
        **family_fields(fam, planar_grasp_to_dict(fam.example), epsilon=True),
        **run_fields(regions, "sample", len(regions.s), {"spacing": float(regions.spacing)},
                     PLANAR_MEMBERSHIP_FIELDS),
        "provenance": input_provenance(example_source, task_source, src, object_name=False),
        "contacts": contacts,
    }


@dataclass(frozen=True)
class PlanarRegionsFile:
    """What a ``regions2d`` file holds that drawing and checking grasps need."""

    source: str
    example: PlanarGrasp
    task: Any
    goal: str
    beta: float
    example_quality: float
    guaranteed_quality: float
    regions: tuple[PlanarRegionPoints, ...]
    arcs: tuple[NDArray[np.float64], ...]
    data: dict


def planar_regions_from_dict(data: Any, source: str = "<regions2d>") -> PlanarRegionsFile:
    """Validate and read back an ``exgrasp.regions2d/1`` document.

    With the validators of ``exgrasp.regions/1`` (:mod:`exgrasp.formats.regions`) for
    the head, the outcome, the contact list and the sample rows ``[x, y, nx, ny, s]``;
    planar are the arcs.
    """
    from ..formats.fields import Ctx, as_number, as_object
    from ..formats.planar import planar_grasp_from_dict, planar_task_from_dict
    from ..formats.regions import check_head, contact_entries, parse_outcome, sample_rows

    ctx = Ctx(source)
    obj = as_object(ctx, data)
    check_head(ctx, obj, PLANAR_REGIONS_FORMAT)
    example = planar_grasp_from_dict(obj["example"], f"{source}: example")
    task = planar_task_from_dict(obj["task"], example.dim, f"{source}: task")
    outcome = parse_outcome(ctx, obj)
    regions, arcs = [], []
    for ci, c in contact_entries(ctx, obj, example.n_contacts, "length"):
        arr = sample_rows(ci.at("samples"), c.get("samples"), 2, ("s",))
        regions.append(RegionPoints(arr[:, :2], arr[:, 2:4]))
        actx = ci.at("arcs")
        raw = c.get("arcs", [])
        if not isinstance(raw, list):
            raise actx.fail("a list of arcs", raw)
        rows = []
        for k, a in enumerate(raw):
            a = as_object(actx.at(k), a)
            rows.append([as_number(actx.at(k).at("start"), a.get("start"), minimum=0.0),
                         as_number(actx.at(k).at("length"), a.get("length"), minimum=0.0)])
        arcs.append(np.array(rows, dtype=np.float64).reshape(-1, 2))
    return PlanarRegionsFile(source, example, task, outcome["goal"], outcome["beta"],
                             outcome["example_quality"], outcome["guaranteed_quality"],
                             tuple(regions), tuple(arcs), obj)


def load_planar_regions(path: str) -> PlanarRegionsFile:
    """Read a ``regions2d`` file (``path`` or ``path/regions.json``)."""
    from ..formats.jsonfile import read_json

    if os.path.isdir(path):
        path = os.path.join(path, "regions.json")
    return planar_regions_from_dict(read_json(path), path)


def is_planar_regions_file(path: str) -> bool:
    """Whether ``path`` (or ``path/regions.json``) is an ``exgrasp.regions2d/1`` file."""
    from ..formats.jsonfile import json_format

    if os.path.isdir(path):
        path = os.path.join(path, "regions.json")
    return json_format(path) == PLANAR_REGIONS_FORMAT

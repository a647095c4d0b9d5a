"""The ``regions.json`` result file: writing it, and reading it back to draw grasps.

The blocks that the 3-D file ``exgrasp.regions/1`` and the planar file
``exgrasp.regions2d/1`` (:mod:`exgrasp.regions.planar`) both write are made
here, once: the inputs' provenance (:func:`input_provenance`), the family
(:func:`family_fields`), the run (:func:`run_fields`, with the membership
counters of :func:`membership_fields`) and the head of each contact's entry
(:func:`contact_head`). Each file adds only what its dimension has: the
object and the region points (samples, patches) in 3-D; the outline and the
arcs in the plane.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import __version__
from ..core.family import Family, MembershipStats
from ..core.grasp import Grasp
from ..core.task import Task
from ..errors import InputError
from ..formats.grasp import grasp_to_dict
from ..formats.jsonfile import read_json
from ..formats.regions import REGIONS_FORMAT, parse_regions
from . import Regions
from .draw import RegionPoints


def file_sha256(path: str) -> str | None:
    """SHA-256 of a file, or None for built-ins and missing files."""
    if path.startswith("builtin:") or not os.path.isfile(path):
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _canonical_sha256(data: Any) -> str:
    """SHA-256 of the canonical JSON text of ``data`` (sorted keys, no spaces)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _versions() -> dict[str, str]:
    import platform

    import scipy

    out = {"exgrasp": __version__, "python": platform.python_version(), "numpy": np.__version__,
           "scipy": scipy.__version__}
    try:
        import trimesh

        out["trimesh"] = trimesh.__version__
    except ImportError:  # pragma: no cover - trimesh is a core dependency
        pass
    return out


MEMBERSHIP_FIELDS: tuple[str, ...] = ("candidates", "rejected_fast", "accepted_fast", "lp",
                                      "lp_accepted", "highs", "by_cells")
"""The :class:`~exgrasp.core.membership.decide.MembershipStats` counters a file records, in order."""

PLANAR_MEMBERSHIP_FIELDS: tuple[str, ...] = MEMBERSHIP_FIELDS[:5]
"""Those of the planar file (``exgrasp.regions2d/1``)."""


def input_provenance(
    example_source: str, task_source: str, object_source: str,
    content: dict[str, str] | None = None, *, object_name: bool = True,
) -> dict[str, Any]:
    """The inputs of a run: names as given and SHA-256 of their files (null for built-ins).

    Keys in order: ``exgrasp_version``, then per input (example, object, task)
    its name, ``*_sha256`` and, when ``content`` maps the input to it,
    ``*_content_sha256``. ``object_name=False`` leaves out the object's name
    (the planar file records it under ``object.source`` only).
    """
    out: dict[str, Any] = {"exgrasp_version": __version__}
    for kind, source in (("example", example_source), ("object", object_source),
                         ("task", task_source)):
        if kind != "object" or object_name:
            out[kind] = source
        out[f"{kind}_sha256"] = file_sha256(source) if source else None
        if content is not None and kind in content:
            out[f"{kind}_content_sha256"] = content[kind]
    return out


def provenance(regions: Regions, example_source: str, task_source: str,
               object_source: str) -> dict[str, Any]:
    """What is needed to reproduce a regions result.

    Input names as given and their SHA-256 (``*_sha256``: of the file's bytes,
    null for built-ins), SHA-256 of the inputs as read (``*_content_sha256``:
    of the canonical JSON of the grasp and task, of the mesh's vertex and face
    arrays; these identify built-ins too), package versions, every parameter
    of the run (goal, beta, closure margin, method, samples, seed, candidate
    placement) and the tolerances in force (:data:`exgrasp.tol.TOL`).
    """
    from dataclasses import asdict

    from ..tol import TOL

    fam = regions.family
    obj = regions.object
    mesh = hashlib.sha256()
    mesh.update(np.ascontiguousarray(obj.vertices - obj.center_of_mass, dtype="<f8").tobytes())
    mesh.update(np.ascontiguousarray(obj.faces, dtype="<i8").tobytes())
    params: dict[str, Any] = {"goal": fam.goal, "beta": fam.beta, "method": regions.method}
    if fam.goal == "closure":
        positive = fam.epsilon[fam.epsilon > 0]
        params["epsilon"] = float(positive.max()) if len(positive) else 0.0
    params.update({k: v for k, v in regions.params.items()})
    content = {"example": _canonical_sha256(grasp_to_dict(fam.example)),
               "object": mesh.hexdigest(), "task": _canonical_sha256(fam.task.to_dict())}
    return {
        **input_provenance(example_source, task_source, object_source, content),
        "parameters": params,
        "tolerances": asdict(TOL),
        "versions": _versions(),
    }


def finite_or_none(x: float) -> float | None:
    """``x`` as a float, or None (JSON null) when it is not finite."""
    return float(x) if np.isfinite(x) else None


def family_fields(family: Family, example: dict[str, Any], *, epsilon: bool = False
                  ) -> dict[str, Any]:
    """The family's block: ``example`` (its JSON form, given), ``task``, ``goal``, ``beta``,
    (``epsilon``, the bounds (H,), when asked), ``example_quality``, ``guaranteed_quality``
    (null when not finite), ``force_closure`` and ``facets``, in this order."""
    out: dict[str, Any] = {"example": example, "task": family.task.to_dict(),
                           "goal": family.goal, "beta": family.beta}
    if epsilon:
        out["epsilon"] = family.epsilon.tolist()
    out.update({
        "example_quality": finite_or_none(family.example_quality),
        "guaranteed_quality": finite_or_none(family.guaranteed_quality),
        "force_closure": bool(family.hull.force_closure),
        "facets": int(family.hull.n_facets),
    })
    return out


def membership_fields(stats: MembershipStats, names: tuple[str, ...] = MEMBERSHIP_FIELDS
                      ) -> dict[str, int]:
    """The membership counters ``names`` of ``stats`` (how candidates were decided)."""
    return {name: getattr(stats, name) for name in names}


def run_fields(
    regions: Any, method: str, samples: int, placement: dict[str, Any],
    membership: tuple[str, ...] = MEMBERSHIP_FIELDS,
) -> dict[str, Any]:
    """The run's block: ``method``, ``samples``, the candidate ``placement`` fields (``seed``;
    ``spacing`` in the plane), ``params``, ``empty_regions``, ``timings`` and ``membership``.

    ``regions``: a :class:`~exgrasp.regions.Regions` or a planar result (both have
    ``params``, ``timings``, ``stats`` and ``empty``)."""
    return {
        "method": method,
        "samples": int(samples),
        **placement,
        "params": {k: v for k, v in regions.params.items()},
        "empty_regions": regions.empty,
        "timings": {k: float(v) for k, v in regions.timings.items()},
        "membership": membership_fields(regions.stats, membership),
    }


def contact_head(n: int, measure: str, value: float, fraction: float) -> dict[str, Any]:
    """The head of contact ``n``'s entry: ``index``, its region's size under ``measure``
    (``area``; ``length`` in the plane) and the ``fraction`` of the object it covers."""
    return {"index": n, measure: float(value), "fraction": float(fraction)}


def regions_to_dict(
    regions: Regions, *, example_source: str = "", task_source: str = "",
    object_source: str | None = None,
) -> dict[str, Any]:
    """The ``exgrasp.regions/1`` JSON form."""
    fam = regions.family
    obj = regions.object
    src = object_source if object_source is not None else obj.source
    object_entry: dict[str, Any] = {
        "source": src,
        "center_of_mass": obj.center_of_mass.tolist(),
        "area": float(obj.area),
        "faces": int(len(obj.faces)),
        "watertight": bool(obj.watertight),
    }
    contacts = []
    for n in range(regions.n_contacts):
        entry = contact_head(n, "area", regions.areas[n], regions.fractions[n])
        if regions.method == "sample" or "patches" not in regions.extra:
            pos, nor = regions.points(n)
            # not rounded: the file holds exactly the contacts that were certified
            entry["samples"] = np.hstack([pos, nor]).tolist()
            if regions.params.get("at") == "vertices":
                entry["weights"] = regions.weights[regions.members[n]].tolist()
        if "patches" in regions.extra:
            # method project: the polygons, and points drawn area-uniformly from them
            # (every one inside a certified patch) for `exgrasp sample` / `verify`
            entry["patches"] = regions.extra["patches"][n]
            pos, nor = regions.points(n)
            entry["points"] = np.hstack([pos, nor]).tolist()
            if "hull_areas" in regions.extra:
                entry["hull_area"] = float(regions.extra["hull_areas"][n])
        contacts.append(entry)
    if regions.translation_from_mesh is not None:
        # every position here = the same point in the mesh file's own coordinates + this
        object_entry["translation_from_mesh"] = [float(x) for x in regions.translation_from_mesh]
    out: dict[str, Any] = {
        "format": REGIONS_FORMAT,
        "object": object_entry,
        **family_fields(fam, grasp_to_dict(fam.example)),
        **run_fields(regions, regions.method,
                     int(regions.params.get("samples", len(regions.positions))),
                     {"seed": int(regions.params.get("seed", 0))}),
        "provenance": provenance(regions, example_source, task_source, src),
        "contacts": contacts,
    }
    return out


def save_regions(
    regions: Regions, path: str, *, example_source: str = "", task_source: str = "",
    object_source: str | None = None,
) -> str:
    """Write ``regions`` as ``exgrasp.regions/1`` to ``path`` (a file, or a directory that
    gets ``regions.json``), atomically and respecting the umask; returns the file written.

    The ``*_source`` names go into ``provenance`` (as ``exgrasp regions`` records its
    arguments); :func:`load_regions` reads the file back.
    """
    from ..formats.atomic import write_atomic
    from ..formats.jsonfile import dumps

    if os.path.isdir(path):
        path = os.path.join(path, "regions.json")
    doc = regions_to_dict(regions, example_source=example_source, task_source=task_source,
                          object_source=object_source)
    write_atomic(path, dumps(doc))
    return path


@dataclass(frozen=True)
class RegionsFile:
    """What a ``regions.json`` holds that drawing and verifying grasps need."""

    source: str
    example: Grasp
    task: Task
    goal: str
    beta: float
    example_quality: float
    guaranteed_quality: float
    regions: tuple[RegionPoints, ...]
    data: dict


def regions_from_dict(data: Any, source: str = "<regions>") -> RegionsFile:
    """Validate (schema ``regions``, see :func:`exgrasp.io.parse_regions`) and read back a
    ``regions.json`` document."""
    parsed = parse_regions(data, source)
    regions = tuple(RegionPoints(p, n, w) for p, n, w in parsed["regions"])
    return RegionsFile(source, parsed["example"], parsed["task"], parsed["goal"], parsed["beta"],
                       parsed["example_quality"], parsed["guaranteed_quality"], regions, data)


def load_regions(path: str) -> RegionsFile:
    """Read ``regions.json`` from ``path``."""
    if os.path.isdir(path):
        path = os.path.join(path, "regions.json")
    return regions_from_dict(read_json(path), path)


__all__ = ["RegionsFile", "load_regions", "regions_from_dict", "regions_to_dict", "save_regions",
           "InputError", "contact_head", "family_fields", "input_provenance", "membership_fields",
           "run_fields"]

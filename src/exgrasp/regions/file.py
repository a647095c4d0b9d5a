"""The ``regions.json`` result file: writing it, and reading it back to draw grasps."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import __version__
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
    return {
        "exgrasp_version": __version__,
        "example": example_source,
        "example_sha256": file_sha256(example_source) if example_source else None,
        "example_content_sha256": _canonical_sha256(grasp_to_dict(fam.example)),
        "object": object_source,
        "object_sha256": file_sha256(object_source),
        "object_content_sha256": mesh.hexdigest(),
        "task": task_source,
        "task_sha256": file_sha256(task_source) if task_source else None,
        "task_content_sha256": _canonical_sha256(fam.task.to_dict()),
        "parameters": params,
        "tolerances": asdict(TOL),
        "versions": _versions(),
    }


def finite_or_none(x: float) -> float | None:
    """``x`` as a float, or None (JSON null) when it is not finite."""
    return float(x) if np.isfinite(x) else None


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
        entry: dict[str, Any] = {
            "index": n,
            "area": float(regions.areas[n]),
            "fraction": float(regions.fractions[n]),
        }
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
        "example": grasp_to_dict(fam.example),
        "task": fam.task.to_dict(),
        "goal": fam.goal,
        "beta": fam.beta,
        "example_quality": finite_or_none(fam.example_quality),
        "guaranteed_quality": finite_or_none(fam.guaranteed_quality),
        "force_closure": bool(fam.hull.force_closure),
        "facets": int(fam.hull.n_facets),
        "method": regions.method,
        "samples": int(regions.params.get("samples", len(regions.positions))),
        "seed": int(regions.params.get("seed", 0)),
        "params": {k: v for k, v in regions.params.items()},
        "empty_regions": regions.empty,
        "timings": {k: float(v) for k, v in regions.timings.items()},
        "membership": {
            "candidates": regions.stats.candidates,
            "rejected_fast": regions.stats.rejected_fast,
            "accepted_fast": regions.stats.accepted_fast,
            "lp": regions.stats.lp,
            "lp_accepted": regions.stats.lp_accepted,
            "highs": regions.stats.highs,
            "by_cells": regions.stats.by_cells,
        },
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
           "InputError"]

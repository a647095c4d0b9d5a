"""The ``regions.json`` result file: writing it, and reading it back to draw grasps."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import __version__
from .draw import RegionPoints
from .errors import InputError
from .grasp import Grasp
from .io import (
    REGIONS_FORMAT,
    _Ctx,
    _number,
    _object,
    grasp_from_dict,
    grasp_to_dict,
    read_json,
    task_from_dict,
)
from .regions import Regions
from .task import Task


def file_sha256(path: str) -> str | None:
    """SHA-256 of a file, or None for built-ins and missing files."""
    if path.startswith("builtin:") or not os.path.isfile(path):
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def regions_to_dict(
    regions: Regions, *, example_source: str = "", task_source: str = "",
    object_source: str | None = None,
) -> dict[str, Any]:
    """The ``exgrasp.regions/1`` JSON form."""
    fam = regions.family
    obj = regions.object
    src = object_source if object_source is not None else obj.source
    contacts = []
    for n in range(regions.n_contacts):
        entry: dict[str, Any] = {
            "index": n,
            "area": float(regions.areas[n]),
            "fraction": float(regions.fractions[n]),
        }
        if regions.method == "sample" or "patches" not in regions.extra:
            pos, nor = regions.points(n)
            entry["samples"] = np.round(np.hstack([pos, nor]), 12).tolist()
            if regions.params.get("at") == "vertices":
                entry["weights"] = regions.weights[regions.members[n]].tolist()
        if "patches" in regions.extra:
            entry["patches"] = regions.extra["patches"][n]
        contacts.append(entry)
    out: dict[str, Any] = {
        "format": REGIONS_FORMAT,
        "object": {
            "source": src,
            "center_of_mass": obj.center_of_mass.tolist(),
            "area": float(obj.area),
            "faces": int(len(obj.faces)),
            "watertight": bool(obj.watertight),
        },
        "example": grasp_to_dict(fam.example),
        "task": fam.task.to_dict(),
        "goal": fam.goal,
        "beta": fam.beta,
        "example_quality": _finite(fam.example_quality),
        "guaranteed_quality": _finite(fam.guaranteed_quality),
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
        },
        "provenance": {
            "exgrasp_version": __version__,
            "example": example_source,
            "example_sha256": file_sha256(example_source) if example_source else None,
            "object_sha256": file_sha256(src),
            "task": task_source,
            "task_sha256": file_sha256(task_source) if task_source else None,
        },
        "contacts": contacts,
    }
    return out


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
    """Validate and read back a ``regions.json`` document."""
    ctx = _Ctx(source)
    obj = _object(ctx, data)
    fmt = obj.get("format")
    if fmt != REGIONS_FORMAT:
        raise ctx.at("format").fail(f'"{REGIONS_FORMAT}"', fmt)
    for key in ("example", "task", "goal", "beta", "contacts"):
        if key not in obj:
            raise ctx.at(key).fail("a value (required field is missing)", None)
    example = grasp_from_dict(obj["example"], f"{source}: example")
    task = task_from_dict(obj["task"], f"{source}: task")
    beta = _number(ctx.at("beta"), obj["beta"], minimum=0.0, exclusive=True)
    gq = obj.get("guaranteed_quality")
    gq = 0.0 if gq is None else _number(ctx.at("guaranteed_quality"), gq, minimum=0.0)
    eq = obj.get("example_quality")
    eq = float("inf") if eq is None else _number(ctx.at("example_quality"), eq, minimum=0.0)
    contacts = obj["contacts"]
    cctx = ctx.at("contacts")
    if not isinstance(contacts, list) or len(contacts) != example.n_contacts:
        raise cctx.fail(f"a list of {example.n_contacts} regions (one per example contact)",
                        contacts if not isinstance(contacts, list) else f"{len(contacts)} items")
    regions = []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = _object(ci, c)
        samples = c.get("samples")
        if samples is None and "patches" in c:
            samples = c.get("points", [])
        sctx = ci.at("samples")
        if not isinstance(samples, list):
            raise sctx.fail("a list of [x, y, z, nx, ny, nz] rows", samples)
        try:
            arr = np.array(samples, dtype=np.float64).reshape(-1, 6)
        except (ValueError, TypeError):
            raise sctx.fail("a list of [x, y, z, nx, ny, nz] rows", samples) from None
        if not np.all(np.isfinite(arr)):
            raise sctx.fail("finite numbers", "non-finite value")
        norms = np.linalg.norm(arr[:, 3:], axis=1)
        if np.any(norms == 0):
            raise sctx.fail("nonzero normals", "a zero normal")
        weights = c.get("weights")
        w = None
        if weights is not None:
            w = np.array(weights, dtype=np.float64)
            if w.shape != (len(arr),) or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise ci.at("weights").fail("one finite weight >= 0 per sample", weights)
        regions.append(RegionPoints(arr[:, :3], arr[:, 3:] / norms[:, None], w))
    goal = obj["goal"]
    if not isinstance(goal, str):
        raise ctx.at("goal").fail("a string", goal)
    return RegionsFile(source, example, task, goal, beta, eq, gq, tuple(regions), obj)


def load_regions(path: str) -> RegionsFile:
    """Read ``regions.json`` from ``path``."""
    if os.path.isdir(path):
        path = os.path.join(path, "regions.json")
    return regions_from_dict(read_json(path), path)


__all__ = ["RegionsFile", "load_regions", "regions_from_dict", "regions_to_dict", "InputError"]

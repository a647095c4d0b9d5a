"""Validation of the regions format ``exgrasp.regions/1`` (read and written by :mod:`exgrasp.regions.file`).

A few conditions that JSON Schema cannot express (one region per example
contact, one weight per sample) are checked here only. Unknown ``format``
versions are refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .fields import MAX_REAL, MISSING, Ctx, as_number, as_object, bounded, is_number, norms
from .grasp import parse_grasp
from .task import parse_task

REGIONS_FORMAT = "exgrasp.regions/1"

GOAL_NAMES = ("quality", "any-task", "closure")


# --------------------------------------------------------------------------- regions


def _samples(ctx: Ctx, value: Any) -> NDArray[np.float64]:
    """Rows ``[x, y, z, nx, ny, nz]`` with finite coordinates and nonzero normals, shape (k, 6)."""
    expected = "a list of [x, y, z, nx, ny, nz] rows of finite numbers"
    if not isinstance(value, list):
        raise ctx.fail(expected, value)
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 6 or not all(bounded(v) for v in row):
            raise ctx.at(i).fail("[x, y, z, nx, ny, nz]: 6 finite numbers", row)
    arr = np.array(value, dtype=np.float64).reshape(-1, 6)
    lengths = norms(arr[:, 3:])
    zero = np.flatnonzero(~(lengths > 0))
    if len(zero):
        raise ctx.at(int(zero[0])).fail("a nonzero normal (last three numbers)", value[zero[0]])
    arr[:, 3:] /= lengths[:, None]
    return arr


_REGIONS_REQUIRED = ("format", "example", "task", "goal", "beta", "contacts")
_REGIONS_FIELDS = {"force_closure": "bool", "facets": "count", "samples": "count", "seed": "count",
                   "method": "name", "object": "object", "params": "object", "timings": "object",
                   "membership": "object", "provenance": "object"}
_OBJECT_FIELDS = {"source": "string", "center_of_mass": "real3", "area": "real>=0",
                  "faces": "count", "watertight": "bool", "translation_from_mesh": "real3"}
_PROVENANCE_FIELDS = {
    "exgrasp_version": "string", "example": "string", "example_sha256": "string|null",
    "example_content_sha256": "string", "object": "string", "object_sha256": "string|null",
    "object_content_sha256": "string", "task": "string", "task_sha256": "string|null",
    "task_content_sha256": "string", "parameters": "object", "tolerances": "object",
    "versions": "object",
}
_KINDS = {
    "bool": "true or false", "count": "an integer >= 0", "name": "a string of at most 100 characters",
    "object": "a JSON object", "string": "a string", "string|null": "a string or null",
    "real>=0": "a number >= 0 and <= 1e+300", "real3": "3 numbers of magnitude <= 1e+300",
}


def _typed(ctx: Ctx, value: Any, kind: str) -> Any:
    """``value`` checked against one of the informative field kinds of the regions format."""
    if kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "count":
        ok = (is_number(value) and value >= 0
              and (isinstance(value, int) or float(value).is_integer()))
    elif kind == "name":
        ok = isinstance(value, str) and len(value) <= 100
    elif kind == "object":
        ok = isinstance(value, dict)
    elif kind == "string":
        ok = isinstance(value, str)
    elif kind == "string|null":
        ok = value is None or isinstance(value, str)
    elif kind == "real>=0":
        ok = is_number(value) and 0 <= value <= MAX_REAL
    else:  # real3
        ok = (isinstance(value, list) and len(value) == 3
              and all(is_number(v) and abs(v) <= MAX_REAL for v in value))
    if not ok:
        raise ctx.fail(_KINDS[kind], value)
    return float(value) if kind == "real>=0" else value


def _fields(ctx: Ctx, obj: dict, kinds: dict[str, str]) -> None:
    for key, kind in kinds.items():
        if key in obj:
            _typed(ctx.at(key), obj[key], kind)


def parse_regions(data: Any, source: str = "<regions>") -> dict[str, Any]:
    """Validate an ``exgrasp.regions/1`` document (schema ``regions``) and parse what drawing needs.

    Returns
    -------
    dict
        ``example`` (Grasp), ``task`` (Task), ``goal`` (str), ``beta``,
        ``example_quality`` (``inf`` when absent or null), ``guaranteed_quality``
        (0 when absent or null), ``regions``: list of ``(positions (k, 3),
        unit normals (k, 3), weights (k,) or None)``, one per example contact.
    """
    ctx = Ctx(source)
    obj = as_object(ctx, data)
    fmt = obj.get("format", MISSING)
    if fmt != REGIONS_FORMAT:
        raise ctx.at("format").fail(f'"{REGIONS_FORMAT}"', fmt)
    for key in _REGIONS_REQUIRED:
        if key not in obj:
            raise ctx.at(key).fail("a value (required field)", MISSING)
    example = parse_grasp(obj["example"], ctx.at("example"))
    task = parse_task(obj["task"], ctx.at("task"))
    goal = obj["goal"]
    if goal not in GOAL_NAMES:
        raise ctx.at("goal").fail(f"one of {', '.join(GOAL_NAMES)}", goal)
    beta = as_number(ctx.at("beta"), obj["beta"], minimum=0.0, exclusive=True)
    out: dict[str, Any] = {"example": example, "task": task, "goal": goal, "beta": beta}
    for key, default in (("example_quality", float("inf")), ("guaranteed_quality", 0.0)):
        value = obj.get(key)
        out[key] = default if value is None else _typed(ctx.at(key), value, "real>=0")
    _fields(ctx, obj, _REGIONS_FIELDS)
    if isinstance(obj.get("object"), dict):
        _fields(ctx.at("object"), obj["object"], _OBJECT_FIELDS)
    if isinstance(obj.get("provenance"), dict):
        _fields(ctx.at("provenance"), obj["provenance"], _PROVENANCE_FIELDS)
    if "empty_regions" in obj:
        er = obj["empty_regions"]
        ectx = ctx.at("empty_regions")
        if not isinstance(er, list):
            raise ectx.fail("a list of contact indices", er)
        for i, v in enumerate(er):
            as_number(ectx.at(i), v, minimum=0, maximum=example.n_contacts - 1, integer=True)
    contacts = obj["contacts"]
    cctx = ctx.at("contacts")
    if not isinstance(contacts, list):
        raise cctx.fail("a list of regions, one per example contact", contacts)
    if len(contacts) != example.n_contacts:
        raise cctx.fail(f"{example.n_contacts} regions (one per example contact)",
                        f"{len(contacts)} regions")
    regions = []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = as_object(ci, c)
        for key in ("index",):
            if key in c and as_number(ci.at(key), c[key], minimum=0, integer=True) != i:
                raise ci.at(key).fail(f"{i} (regions are listed in contact order)", c[key])
        _fields(ci, c, {"area": "real>=0", "fraction": "real>=0", "empty_reason": "string"})
        if "samples" in c:
            arr = _samples(ci.at("samples"), c["samples"])
        elif "patches" in c:
            arr = _samples(ci.at("points"), c.get("points", []))
        else:
            raise ci.at("samples").fail("a list of [x, y, z, nx, ny, nz] rows", MISSING)
        w = None
        if c.get("weights") is not None:
            weights = c["weights"]
            wctx = ci.at("weights")
            if (not isinstance(weights, list) or len(weights) != len(arr)
                    or not all(is_number(v) for v in weights)):
                raise wctx.fail(f"{len(arr)} numbers >= 0 (one weight per sample)", weights)
            bad = [i for i, v in enumerate(weights) if not (bounded(v) and v >= 0)]
            if bad:
                raise wctx.at(bad[0]).fail("a finite weight >= 0", weights[bad[0]])
            w = np.array(weights, dtype=np.float64)
            if len(w) and not w.sum() > 0:
                raise wctx.fail("weights that are not all zero", "all zero")
        regions.append((arr[:, :3], arr[:, 3:], w))
    out["regions"] = regions
    return out



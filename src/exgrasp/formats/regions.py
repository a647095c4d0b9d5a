"""Validation of the regions format ``exgrasp.regions/1`` (read and written by :mod:`exgrasp.regions.file`).

The parts both regions files share (the head, the family's outcome, the contact
list and the region points' rows) are public here and used by the planar reader
(:func:`exgrasp.regions.planar.planar_regions_from_dict`) too.

A few conditions that JSON Schema cannot express (one region per example
contact, one weight per sample) are checked here only. Unknown ``format``
versions are refused.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..tol import LIMITS
from .fields import MISSING, Ctx, as_number, as_object, bounded, is_number, norms
from .grasp import parse_grasp
from .task import parse_task

REGIONS_FORMAT = "exgrasp.regions/1"

GOAL_NAMES = ("quality", "any-task", "closure")


# --------------------------------------------------------------------------- regions


def sample_rows(ctx: Ctx, value: Any, dim: int = 3, extra: tuple[str, ...] = ()) -> NDArray[np.float64]:
    """Rows of a region's points: position and normal in ``dim`` = 3 or 2 dimensions, then the
    ``extra`` columns (the planar file's arc length ``s``); finite, normals nonzero (made unit).

    Shape (k, 2 dim + len(extra)): ``[x, y, z, nx, ny, nz]`` in 3-D, ``[x, y, nx, ny, s]``
    in the plane.
    """
    axes = "xyz"[:dim]
    names = [*axes, *(f"n{a}" for a in axes), *extra]
    row_text = f"[{', '.join(names)}]"
    width = len(names)
    expected = f"a list of {row_text} rows of finite numbers"
    if not isinstance(value, list):
        raise ctx.fail(expected, value)
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != width or not all(bounded(v) for v in row):
            raise ctx.at(i).fail(f"{row_text}: {width} finite numbers", row)
    arr = np.array(value, dtype=np.float64).reshape(-1, width)
    lengths = norms(arr[:, dim:2 * dim])
    zero = np.flatnonzero(~(lengths > 0))
    if len(zero):
        where = ("last three numbers" if dim == 3 and not extra
                 else f"numbers {dim + 1} to {2 * dim}")
        raise ctx.at(int(zero[0])).fail(f"a nonzero normal ({where})", value[zero[0]])
    arr[:, dim:2 * dim] /= lengths[:, None]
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
        ok = is_number(value) and 0 <= value <= LIMITS.real
    else:  # real3
        ok = (isinstance(value, list) and len(value) == 3
              and all(is_number(v) and abs(v) <= LIMITS.real for v in value))
    if not ok:
        raise ctx.fail(_KINDS[kind], value)
    return float(value) if kind == "real>=0" else value


def _fields(ctx: Ctx, obj: dict, kinds: dict[str, str]) -> None:
    for key, kind in kinds.items():
        if key in obj:
            _typed(ctx.at(key), obj[key], kind)


def check_head(ctx: Ctx, obj: dict, fmt: str) -> None:
    """``obj`` is a regions document of format ``fmt`` with every required field present."""
    value = obj.get("format", MISSING)
    if value != fmt:
        raise ctx.at("format").fail(f'"{fmt}"', value)
    for key in _REGIONS_REQUIRED:
        if key not in obj:
            raise ctx.at(key).fail("a value (required field)", MISSING)


def parse_outcome(ctx: Ctx, obj: dict) -> dict[str, Any]:
    """``goal``, ``beta``, ``example_quality`` (``inf`` when absent or null) and
    ``guaranteed_quality`` (0 when absent or null) of a regions document, 3-D or planar."""
    goal = obj["goal"]
    if goal not in GOAL_NAMES:
        raise ctx.at("goal").fail(f"one of {', '.join(GOAL_NAMES)}", goal)
    beta = as_number(ctx.at("beta"), obj["beta"], minimum=0.0, exclusive=True)
    out: dict[str, Any] = {"goal": goal, "beta": beta}
    for key, default in (("example_quality", float("inf")), ("guaranteed_quality", 0.0)):
        value = obj.get(key)
        out[key] = default if value is None else _typed(ctx.at(key), value, "real>=0")
    return out


def contact_entries(ctx: Ctx, obj: dict, n_contacts: int, measure: str = "area"
                    ) -> Iterator[tuple[Ctx, dict]]:
    """The ``contacts`` list, one JSON object per example contact in order: yields ``(ctx, entry)``.

    Checks the ``empty_regions`` indices and the list's length first, then, as
    each entry is taken, its ``index`` and its ``measure`` (``area``; ``length``
    in the plane) and ``fraction`` (numbers >= 0).
    """
    if "empty_regions" in obj:
        er = obj["empty_regions"]
        ectx = ctx.at("empty_regions")
        if not isinstance(er, list):
            raise ectx.fail("a list of contact indices", er)
        for i, v in enumerate(er):
            as_number(ectx.at(i), v, minimum=0, maximum=n_contacts - 1, integer=True)
    contacts = obj["contacts"]
    cctx = ctx.at("contacts")
    if not isinstance(contacts, list):
        raise cctx.fail("a list of regions, one per example contact", contacts)
    if len(contacts) != n_contacts:
        raise cctx.fail(f"{n_contacts} regions (one per example contact)",
                        f"{len(contacts)} regions")
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = as_object(ci, c)
        for key in ("index",):
            if key in c and as_number(ci.at(key), c[key], minimum=0, integer=True) != i:
                raise ci.at(key).fail(f"{i} (regions are listed in contact order)", c[key])
        _fields(ci, c, {measure: "real>=0", "fraction": "real>=0", "empty_reason": "string"})
        yield ci, c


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
    check_head(ctx, obj, REGIONS_FORMAT)
    example = parse_grasp(obj["example"], ctx.at("example"))
    task = parse_task(obj["task"], ctx.at("task"))
    out: dict[str, Any] = {"example": example, "task": task, **parse_outcome(ctx, obj)}
    _fields(ctx, obj, _REGIONS_FIELDS)
    if isinstance(obj.get("object"), dict):
        _fields(ctx.at("object"), obj["object"], _OBJECT_FIELDS)
    if isinstance(obj.get("provenance"), dict):
        _fields(ctx.at("provenance"), obj["provenance"], _PROVENANCE_FIELDS)
    regions = []
    for ci, c in contact_entries(ctx, obj, example.n_contacts):
        if "samples" in c:
            arr = sample_rows(ci.at("samples"), c["samples"])
        elif "patches" in c:
            arr = sample_rows(ci.at("points"), c.get("points", []))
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

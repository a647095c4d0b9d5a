"""The task format (``type`` plus an optional ``"format": "exgrasp.task/1"``)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.task import Task, ball_task, gravity_task, polytope_task, rotation_task
from ..errors import ArgumentError, InputError
from ..tol import LIMITS, TOL
from .fields import (
    MISSING,
    TASK_DIMS,
    Ctx,
    as_list,
    as_number,
    as_object,
    as_string,
    as_vector,
    check_keys,
    norms,
)
from .jsonfile import read_json

TASK_FORMAT = "exgrasp.task/1"

TASK_TYPES = ("ball", "gravity", "rotation", "polytope")


# --------------------------------------------------------------------------- tasks


def _direction(ctx: Ctx, value: Any) -> NDArray[np.float64]:
    v = as_vector(ctx, value)
    norm = float(norms(v))
    if not norm > 0.0:
        raise ctx.fail("a direction: 3 finite numbers, not all zero", value)
    return v / norm


def parse_task(obj_in: Any, ctx: Ctx) -> Task:
    """The task at ``ctx`` (a whole file or a field of one, e.g. a regions file's ``task``)."""
    obj = as_object(ctx, obj_in)
    kind = obj.get("type", MISSING)
    if kind not in TASK_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(TASK_TYPES)}", kind)
    if "format" in obj and obj["format"] != TASK_FORMAT:
        raise ctx.at("format").fail(f'"{TASK_FORMAT}" (or no format field)', obj["format"])
    for key in ("name", "description"):
        if key in obj:
            as_string(ctx.at(key), obj[key])
    common = {"type", "format", "name", "description"}
    if kind == "ball":
        check_keys(ctx, obj, common | {"radius", "dim"})
        r = as_number(ctx.at("radius"), obj.get("radius", 1.0), minimum=1.0 / LIMITS.magnitude)
        dim = as_number(ctx.at("dim"), obj.get("dim", 6), minimum=min(TASK_DIMS),
                      maximum=max(TASK_DIMS), integer=True)
        return ball_task(r, int(dim))
    if kind == "polytope":
        check_keys(ctx, obj, common | {"wrenches"})
        w = obj.get("wrenches", MISSING)
        wctx = ctx.at("wrenches")
        as_list(wctx, w, "wrenches", LIMITS.task_wrenches)
        first = w[0]
        if not isinstance(first, list) or len(first) not in TASK_DIMS:
            raise wctx.at(0).fail(
                f"a wrench of {min(TASK_DIMS)} to {max(TASK_DIMS)} finite numbers", first
            )
        dim = len(first)
        rows = [as_vector(wctx.at(i), row, dim) for i, row in enumerate(w)]
        return polytope_task(np.array(rows))
    grav = {"up", "cone_deg", "magnitude", "samples"}
    extra = {"toward", "sweep_deg", "steps"} if kind == "rotation" else set()
    check_keys(ctx, obj, common | grav | extra)
    up = _direction(ctx.at("up"), obj.get("up", [0.0, 0.0, 1.0]))
    cone = as_number(ctx.at("cone_deg"), obj.get("cone_deg", 20.0), minimum=0.0, maximum=90.0,
                   exclusive_max=True)
    mag = as_number(ctx.at("magnitude"), obj.get("magnitude", 1.0), minimum=1.0 / LIMITS.magnitude)
    samples = as_number(ctx.at("samples"), obj.get("samples", 4), minimum=1,
                      maximum=LIMITS.task_samples, integer=True)
    if kind == "gravity":
        return gravity_task(up, cone, mag, int(samples))
    toward = _direction(ctx.at("toward"), obj.get("toward", [1.0, 0.0, 0.0]))
    sweep = as_number(ctx.at("sweep_deg"), obj.get("sweep_deg", 90.0), minimum=0.0, maximum=180.0)
    steps = as_number(ctx.at("steps"), obj.get("steps", 4), minimum=1, maximum=LIMITS.task_steps,
                    integer=True)
    if float(np.linalg.norm(np.cross(up, toward))) < TOL.parallel:
        raise ctx.at("toward").fail("a direction not parallel to up", obj.get("toward"))
    try:
        return rotation_task(up, toward, sweep, int(steps), cone, mag, int(samples))
    except InputError as exc:
        raise ctx.error(str(exc)) from None


def task_from_dict(data: Any, source: str = "<task>") -> Task:
    """Build a :class:`Task` from its JSON form (schema ``task``)."""
    return parse_task(data, Ctx(source))


def load_task(spec: str) -> Task:
    """A task from ``ball``, ``gravity``, ``rotation`` (defaults) or a JSON file path."""
    if spec in ("ball", "gravity", "rotation"):
        return task_from_dict({"type": spec}, spec)
    if spec.startswith("builtin:"):
        return load_task(spec[len("builtin:"):])
    if not os.path.exists(spec) and not spec.endswith(".json"):
        raise ArgumentError(
            "task", f"unknown task {spec!r}; expected ball, gravity, rotation or a task JSON file",
            option="--task",
        )
    return task_from_dict(read_json(spec), spec)



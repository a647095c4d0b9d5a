"""The planar formats: grasps ``exgrasp.grasp2d/1`` and planar tasks, with the 3-D field validators.

The same validators and limits as the 3-D formats (:mod:`exgrasp.formats.fields`):
at most ``LIMITS.contacts`` contacts, friction at most
``LIMITS.friction``, at most
``LIMITS.task_samples`` cone samples and
``LIMITS.task_steps`` sweep steps, at most
``LIMITS.task_wrenches`` polytope wrenches.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.task import Task, polytope_task
from ..errors import ArgumentError, InputError
from ..planar.model import (
    PLANAR_CONTACT_TYPES,
    PLANAR_DIMS,
    PLANAR_EXAMPLES,
    PLANAR_FRICTIONLESS,
    PLANAR_GRASP_FORMAT,
    PlanarContactModel,
    PlanarGrasp,
    planar_ball_task,
    planar_example,
    planar_gravity_task,
    planar_rotation_task,
)
from ..tol import LIMITS
from .fields import Ctx, as_list, as_number, as_object, as_unit_normal, as_vector, check_keys
from .jsonfile import json_format, read_json

PLANAR_TASK_TYPES = ("ball", "gravity", "rotation", "polytope")


def planar_task_from_dict(data: Any, dim: int, source: str = "<task>") -> Task:
    """A planar task from its JSON form, in wrench dimension ``dim`` (that of the grasp).

    ``{"type": "ball", "radius": r}``, ``{"type": "gravity", "up": [x, y],
    "cone_deg", "magnitude", "samples"}``, ``{"type": "rotation", ... "toward",
    "sweep_deg", "steps"}`` or ``{"type": "polytope", "wrenches": [[...dim], ...]}``.
    A ``"dim"`` field, when present, must equal the grasp's.
    """
    ctx = Ctx(source)
    obj = as_object(ctx, data)
    kind = obj.get("type")
    if kind not in PLANAR_TASK_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(PLANAR_TASK_TYPES)}", kind)
    if "dim" in obj and obj["dim"] != dim:
        raise ctx.at("dim").fail(f"{dim} (the planar grasp's wrench dimension)", obj["dim"])
    common = {"type", "format", "name", "description", "dim"}
    if kind == "ball":
        check_keys(ctx, obj, common | {"radius"})
        r = as_number(ctx.at("radius"), obj.get("radius", 1.0), minimum=1.0 / LIMITS.magnitude)
        return planar_ball_task(r, dim)
    if kind == "polytope":
        check_keys(ctx, obj, common | {"wrenches"})
        w = obj.get("wrenches")
        wctx = ctx.at("wrenches")
        as_list(wctx, w, "wrenches", LIMITS.task_wrenches)
        rows = np.array([as_vector(wctx.at(i), row, dim) for i, row in enumerate(w)])
        task = polytope_task(rows)
        return Task("polytope", dim, points=task.points, spec={**(task.spec or {}), "dim": dim})
    grav = {"up", "cone_deg", "magnitude", "samples"}
    up = _direction2(ctx.at("up"), obj.get("up", [0.0, 1.0]))
    cone = as_number(ctx.at("cone_deg"), obj.get("cone_deg", 20.0), minimum=0.0, maximum=90.0,
                     exclusive_max=True)
    mag = as_number(ctx.at("magnitude"), obj.get("magnitude", 1.0), minimum=1.0 / LIMITS.magnitude)
    samples = as_number(ctx.at("samples"), obj.get("samples", 2), minimum=1,
                        maximum=LIMITS.task_samples, integer=True)
    if kind == "gravity":
        check_keys(ctx, obj, common | grav)
    else:
        check_keys(ctx, obj, common | grav | {"toward", "sweep_deg", "steps"})
        toward = _direction2(ctx.at("toward"), obj.get("toward", [1.0, 0.0]))
        sweep = as_number(ctx.at("sweep_deg"), obj.get("sweep_deg", 90.0), minimum=0.0,
                          maximum=180.0)
        steps = as_number(ctx.at("steps"), obj.get("steps", 4), minimum=1,
                          maximum=LIMITS.task_steps, integer=True)
    try:
        if kind == "gravity":
            return planar_gravity_task(up, cone, mag, int(samples), dim)
        return planar_rotation_task(up, toward, sweep, int(steps), cone, mag, int(samples), dim)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def _direction2(ctx: Ctx, value: Any) -> NDArray[np.float64]:
    """A 2-D direction as the file gives it (2 finite numbers, not both zero), shape (2,)."""
    v = as_vector(ctx, value, 2)
    if not np.any(v != 0.0):
        raise ctx.fail("a direction: 2 finite numbers, not both zero", value)
    return v


def planar_task(spec: str | dict, dim: int) -> Task:
    """A planar task from ``ball``, ``gravity``, ``rotation`` (defaults), a dict or a JSON file."""
    if isinstance(spec, dict):
        return planar_task_from_dict(spec, dim)
    if spec.startswith("builtin:"):
        spec = spec[len("builtin:"):]
    if spec in ("ball", "gravity", "rotation"):
        return planar_task_from_dict({"type": spec}, dim, spec)
    if not os.path.exists(spec) and not spec.endswith(".json"):
        raise ArgumentError(
            "task", f"unknown task {spec!r}; expected ball, gravity, rotation or a task JSON file",
            option="--task",
        )

    return planar_task_from_dict(read_json(spec), dim, spec)


# --------------------------------------------------------------------------- JSON


def planar_contact_model_from_dict(data: Any, ctx: Any) -> PlanarContactModel:

    obj = as_object(ctx, data)
    check_keys(ctx, obj, {"type", "friction"})
    kind = obj.get("type")
    if kind not in PLANAR_CONTACT_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(PLANAR_CONTACT_TYPES)} (planar contacts)", kind)
    if kind == "frictionless":
        return PLANAR_FRICTIONLESS
    return PlanarContactModel("hard", as_number(ctx.at("friction"), obj.get("friction", 0.5), minimum=0.0,
                                                maximum=LIMITS.friction))


def planar_grasp_from_dict(data: Any, source: str = "<grasp2d>") -> PlanarGrasp:
    """Build a :class:`PlanarGrasp` from its ``exgrasp.grasp2d/1`` JSON form, validating every field."""
    ctx = Ctx(source)
    obj = as_object(ctx, data)
    if obj.get("format") != PLANAR_GRASP_FORMAT:
        raise ctx.at("format").fail(f'"{PLANAR_GRASP_FORMAT}"', obj.get("format"))
    check_keys(ctx, obj, {"format", "dim", "center_of_mass", "torque_scale", "contact_model",
                           "contacts", "name", "description", "object"})
    dim = obj.get("dim", 3)
    if dim not in PLANAR_DIMS or isinstance(dim, bool):
        raise ctx.at("dim").fail("3 (fx, fy, tau) or 2 (fx, fy: forces only)", dim)
    com = as_vector(ctx.at("center_of_mass"), obj.get("center_of_mass", [0.0, 0.0]), 2)
    ts = as_number(ctx.at("torque_scale"), obj.get("torque_scale", 1.0), minimum=1.0 / LIMITS.magnitude)
    default = None
    if "contact_model" in obj:
        default = planar_contact_model_from_dict(obj["contact_model"], ctx.at("contact_model"))
    contacts = obj.get("contacts")
    cctx = ctx.at("contacts")
    as_list(cctx, contacts, "contacts", LIMITS.contacts)
    positions, normals, models = [], [], []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = as_object(ci, c)
        check_keys(ci, c, {"position", "normal", "contact_model", "name"})
        for key in ("position", "normal"):
            if key not in c:
                raise ci.at(key).fail("2 finite numbers", None)
        positions.append(as_vector(ci.at("position"), c["position"], 2))
        normals.append(as_unit_normal(ci.at("normal"), c["normal"], n=2))
        if "contact_model" in c:
            models.append(planar_contact_model_from_dict(c["contact_model"], ci.at("contact_model")))
        elif default is not None:
            models.append(default)
        else:
            raise ci.at("contact_model").fail("a contact model (here or at the top level)", None)
    return PlanarGrasp(np.array(positions), np.array(normals), tuple(models), com, ts, int(dim))


def planar_grasp_to_dict(grasp: PlanarGrasp) -> dict:
    """The ``exgrasp.grasp2d/1`` JSON form of a planar grasp."""
    out: dict[str, Any] = {"format": PLANAR_GRASP_FORMAT, "dim": grasp.dim,
                           "center_of_mass": grasp.center_of_mass.tolist(),
                           "torque_scale": grasp.torque_scale}
    shared = len(set(grasp.models)) == 1
    if shared:
        out["contact_model"] = grasp.models[0].to_dict()
    contacts = []
    for n in range(grasp.n_contacts):
        c: dict[str, Any] = {"position": grasp.positions[n].tolist(), "normal": grasp.normals[n].tolist()}
        if not shared:
            c["contact_model"] = grasp.models[n].to_dict()
        contacts.append(c)
    out["contacts"] = contacts
    return out


def is_planar_example(spec: str) -> bool:
    """Whether ``spec`` (``builtin:NAME`` or a JSON path) names a planar grasp.

    A file counts when it is JSON whose ``format`` is ``exgrasp.grasp2d/1``;
    files that cannot be read are not planar (the 3-D loader then reports them).
    """
    if spec.startswith("builtin:"):
        return spec[len("builtin:"):] in PLANAR_EXAMPLES

    return json_format(spec) == PLANAR_GRASP_FORMAT


def load_planar_grasp(spec: str) -> PlanarGrasp:
    """A planar grasp from ``builtin:NAME`` or an ``exgrasp.grasp2d/1`` file."""
    if spec.startswith("builtin:"):
        return planar_example(spec[len("builtin:"):])

    return planar_grasp_from_dict(read_json(spec), spec)

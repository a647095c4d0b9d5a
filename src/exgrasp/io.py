"""JSON formats (grasp, task, regions) with validation, schemas, and atomic writes.

Every loader validates what it reads and raises :class:`InputError` with a
one-line message ``FILE: json.path: expected ..., got VALUE``, for example::

    example.json: contacts[3].normal: expected 3 finite numbers, got [0, 0, "a"]

The checks implement the JSON Schemas shipped in ``exgrasp/schemas/``
(``exgrasp schema NAME`` prints one) completely, without needing the
``jsonschema`` package; where that package is installed, :func:`schema_errors`
gives a second, independent opinion (the test suite requires both to agree on
the fuzz corpus). A few conditions that JSON Schema cannot express (a rotation
axis not parallel to ``up``, one region per example contact, one weight per
sample) are checked by the loaders only.

Safety: files are JSON only (no pickle, no YAML, nothing in them is executed or
imported); a file over :data:`MAX_INPUT_BYTES`, a number beyond
:data:`MAX_MAGNITUDE`, more than :data:`MAX_CONTACTS` contacts or
:data:`MAX_EDGES` pyramid edges is refused with the limit stated. Duplicate
keys in a JSON object are refused (which one was meant is ambiguous).

Formats: ``exgrasp.grasp/1``, ``exgrasp.regions/1`` and tasks (``type`` plus an
optional ``"format": "exgrasp.task/1"``). Unknown ``format`` versions are
refused.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import warnings
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .contact import CONTACT_TYPES, ContactModel
from .errors import ExgraspWarning, InputError
from .grasp import Grasp
from .task import Task, ball_task, gravity_task, polytope_task, rotation_task
from .tol import TOL

GRASP_FORMAT = "exgrasp.grasp/1"
TASK_FORMAT = "exgrasp.task/1"
REGIONS_FORMAT = "exgrasp.regions/1"
TASK_TYPES = ("ball", "gravity", "rotation", "polytope")
GOAL_NAMES = ("quality", "any-task", "closure")

MAX_INPUT_BYTES = 64 * 2**20
"""Largest JSON input file, in bytes (64 MiB)."""
MAX_MAGNITUDE = 1e12
"""Largest absolute value of a coordinate, wrench component or parameter (beyond it,
products of coordinates overflow the double-precision range the method needs)."""
MAX_REAL = 1e300
"""Largest value of an informative result field (areas, qualities) of a regions file."""
MAX_CONTACTS = 1000
"""Most contacts in one grasp."""
MAX_EDGES = 64
"""Most edges of a friction pyramid."""
MAX_FRICTION = 100.0
"""Largest Coulomb coefficient accepted."""
MAX_TASK_WRENCHES = 10_000
"""Most wrenches of a polytope task."""
MAX_TASK_SAMPLES = 1024
"""Most cone samples of a gravity or rotation task."""
MAX_TASK_STEPS = 360
"""Most sweep steps of a rotation task."""
TASK_DIMS = (2, 3, 4, 5, 6)
"""Wrench dimensions a task may have (6 for spatial grasps, 3 for planar ones)."""


# --------------------------------------------------------------------------- low level


class _Missing:
    def __repr__(self) -> str:  # pragma: no cover - never shown
        return "<missing>"


MISSING: Any = _Missing()
"""Stands for a field that is absent (messages say so)."""


def _short(value: Any, limit: int = 60) -> str:
    if value is MISSING:
        return "nothing (the field is missing)"
    if isinstance(value, str):
        text = json.dumps(value)
    else:
        try:
            text = json.dumps(value, allow_nan=True)
        except (TypeError, ValueError):
            text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_\-]{1,60}$")


class _Ctx:
    """Where a value came from: file name and JSON path, for messages."""

    def __init__(self, source: str, path: str = "") -> None:
        self.source = source
        self.path = path

    def at(self, key: str | int) -> _Ctx:
        if isinstance(key, int):
            return _Ctx(self.source, f"{self.path}[{key}]")
        if not _PLAIN_KEY.match(key):  # odd keys (spaces, newlines, dots) in JSON notation
            return _Ctx(self.source, f"{self.path}[{_short(key, 40)}]")
        return _Ctx(self.source, f"{self.path}.{key}" if self.path else key)

    @property
    def where(self) -> str:
        return f"{self.source}: {self.path}" if self.path else self.source

    def fail(self, expected: str, value: Any) -> InputError:
        return InputError(f"{self.where}: expected {expected}, got {_short(value)}")

    def error(self, message: str) -> InputError:
        return InputError(f"{self.where}: {message}")

    def warn(self, message: str) -> None:
        warnings.warn(f"{self.where}: {message}", ExgraspWarning, stacklevel=4)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text[:40]} is too large for a double")
    return value


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {json.dumps(key)[:60]} in one object")
        out[key] = value
    return out


def parse_json(text: str, source: str = "<json>") -> Any:
    """Parse JSON text strictly: no NaN/Infinity, no overflowing numbers, no duplicate keys."""
    if not text.strip():
        raise InputError(f"{source}: invalid JSON: the file is empty")
    try:
        return json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{source}: invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except RecursionError:
        raise InputError(f"{source}: invalid JSON: nested too deeply") from None
    except ValueError as exc:
        raise InputError(f"{source}: invalid JSON: {' '.join(str(exc).split())[:120]}") from None


def json_format(path: str | os.PathLike) -> str | None:
    """The ``format`` field of a JSON file, or None when it is absent or unreadable.

    For dispatch (which loader to use), never for validation: the chosen loader
    reports what is wrong with a file.
    """
    if not os.path.isfile(path):
        return None
    try:
        data = read_json(path)
    except InputError:
        return None
    fmt = data.get("format") if isinstance(data, dict) else None
    return fmt if isinstance(fmt, str) else None


def read_json(path: str | os.PathLike) -> Any:
    """Parse a JSON file, with one-line errors for missing, huge or broken files.

    At most :data:`MAX_INPUT_BYTES` are read; a UTF-8 byte-order mark is
    accepted.
    """
    p = Path(path)
    name = os.fspath(path)
    if not p.exists():
        raise InputError(f"{name}: no such file")
    if p.is_dir():
        raise InputError(f"{name}: is a directory, expected a JSON file")
    if not p.is_file():
        raise InputError(f"{name}: not a regular file")
    try:
        with p.open("rb") as fh:
            data = fh.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise InputError(f"{name}: cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(
            f"{name}: file is over {MAX_INPUT_BYTES} bytes, the limit for JSON input "
            f"({MAX_INPUT_BYTES // 2**20} MiB)"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return parse_json(text, name)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(ctx: _Ctx, value: Any, *, minimum: float | None = None, exclusive: bool = False,
            integer: bool = False, maximum: float | None = None,
            exclusive_max: bool = False) -> float:
    """A finite number (an integer if ``integer``) within the given bounds.

    Also refuses magnitudes over :data:`MAX_MAGNITUDE`.
    """
    ok = _is_number(value)
    if ok and isinstance(value, float):
        ok = math.isfinite(value) and (not integer or value.is_integer())
    if ok:
        ok = abs(value) <= MAX_MAGNITUDE
    if ok and minimum is not None:
        ok = value > minimum if exclusive else value >= minimum
    if ok and maximum is not None:
        ok = value < maximum if exclusive_max else value <= maximum
    if not ok:
        kind = "an integer" if integer else "a finite number"
        lo = hi = None
        if minimum is not None:
            lo = f"{'>' if exclusive else '>='} {minimum:g}"
        if maximum is not None:
            hi = f"{'<' if exclusive_max else '<='} {maximum:g}"
        bounds = " and ".join(b for b in (lo, hi) if b)
        if not bounds:
            bounds = f"of magnitude <= {MAX_MAGNITUDE:g}"
        raise ctx.fail(f"{kind} {bounds}", value)
    return int(value) if integer else float(value)


def _bounded(v: Any) -> bool:
    """A JSON number (not a bool) of magnitude at most :data:`MAX_MAGNITUDE` (ints of any size
    are compared exactly, never converted to float first)."""
    return _is_number(v) and abs(v) <= MAX_MAGNITUDE


def _vector(ctx: _Ctx, value: Any, n: int = 3) -> NDArray[np.float64]:
    """A list of ``n`` finite numbers of magnitude at most :data:`MAX_MAGNITUDE`."""
    if not isinstance(value, list) or len(value) != n or not all(_bounded(v) for v in value):
        raise ctx.fail(f"{n} finite numbers", value)
    return np.array(value, dtype=np.float64)


def _object(ctx: _Ctx, value: Any) -> dict:
    if not isinstance(value, dict):
        raise ctx.fail("a JSON object", value)
    return value


def _string(ctx: _Ctx, value: Any, limit: int = 10_000) -> str:
    if not isinstance(value, str) or len(value) > limit:
        raise ctx.fail(f"a string of at most {limit} characters", value)
    return value


def _check_keys(ctx: _Ctx, obj: dict, allowed: set[str]) -> None:
    for key in obj:
        if key not in allowed:
            raise ctx.at(key).error(
                f"unknown field {_short(key)}; expected one of {', '.join(sorted(allowed))}"
            )


def _norms(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean norms of the rows of ``v`` without underflow or overflow, shape (...,)."""
    big = np.abs(v).max(axis=-1, keepdims=True)
    safe = np.where(big > 0, big, 1.0)
    return big[..., 0] * np.linalg.norm(v / safe, axis=-1)


def _unit_normal(ctx: _Ctx, value: Any, what: str = "normal") -> NDArray[np.float64]:
    v = _vector(ctx, value)
    norm = float(_norms(v))
    if not norm > 0.0:
        raise ctx.fail(f"a nonzero {what} vector", value)
    if abs(norm - 1.0) > TOL.unit_normal:
        ctx.warn(f"{what} has length {norm:.6g}; normalised to unit length")
    return v / norm


# --------------------------------------------------------------------------- grasps


def contact_model_from_dict(data: Any, ctx: _Ctx) -> ContactModel:
    """A :class:`ContactModel` from ``{"type": ..., "friction": ..., "edges": ..., "torsion": ...}``.

    ``frictionless`` takes no other field, ``hard`` takes ``friction`` (default
    0.5, at most :data:`MAX_FRICTION`) and ``edges`` (default 6, 3 to
    :data:`MAX_EDGES`), ``soft`` also ``torsion`` (a length >= 0, default 0).
    """
    obj = _object(ctx, data)
    kind = obj.get("type", MISSING)
    if kind not in CONTACT_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(CONTACT_TYPES)}", kind)
    if kind == "frictionless":
        _check_keys(ctx, obj, {"type"})
        return ContactModel("frictionless", 0.0, 1)
    _check_keys(ctx, obj, {"type", "friction", "edges"} | ({"torsion"} if kind == "soft" else set()))
    friction = _number(ctx.at("friction"), obj.get("friction", 0.5), minimum=0.0,
                       maximum=MAX_FRICTION)
    edges = _number(ctx.at("edges"), obj.get("edges", 6), minimum=3, maximum=MAX_EDGES,
                    integer=True)
    torsion = 0.0
    if kind == "soft":
        torsion = _number(ctx.at("torsion"), obj.get("torsion", 0.0), minimum=0.0)
    return ContactModel(kind, friction, int(edges), torsion)


_GRASP_KEYS = {"format", "center_of_mass", "torque_scale", "contact_model", "contacts", "name",
               "description", "object", "hand"}

MAX_JOINTS = 1000
"""Most joints of a hand posture."""


def _posture(ctx: _Ctx, value: Any) -> dict[str, Any]:
    obj = _object(ctx, value)
    _check_keys(ctx, obj, {"model", "wrist", "joints"})
    out: dict[str, Any] = {}
    if "model" in obj:
        out["model"] = _string(ctx.at("model"), obj["model"])
    wctx = ctx.at("wrist")
    wrist = _object(wctx, obj.get("wrist", MISSING))
    _check_keys(wctx, wrist, {"position", "quaternion"})
    position = _vector(wctx.at("position"), wrist.get("position", MISSING))
    quat = _vector(wctx.at("quaternion"), wrist.get("quaternion", MISSING), 4)
    norm = float(_norms(quat))
    if not norm > 0.0:
        raise wctx.at("quaternion").fail("a nonzero quaternion [w, x, y, z]", wrist["quaternion"])
    if abs(norm - 1.0) > TOL.unit_normal:
        wctx.at("quaternion").warn(f"quaternion has length {norm:.6g}; normalised")
    out["wrist"] = {"position": position.tolist(), "quaternion": (quat / norm).tolist()}
    jctx = ctx.at("joints")
    joints = _object(jctx, obj.get("joints", MISSING))
    if len(joints) > MAX_JOINTS:
        raise jctx.fail(f"at most {MAX_JOINTS} joints", f"{len(joints)} joints")
    out["joints"] = {_string(jctx, k, 200): _number(jctx.at(k), v) for k, v in joints.items()}
    return out


def posture_from_dict(data: Any, source: str = "<posture>", path: str = "") -> dict[str, Any]:
    """Validate a hand posture ``{"model"?, "wrist": {"position", "quaternion"}, "joints"}``.

    ``position`` in the object's length unit, ``quaternion`` ``[w, x, y, z]``
    (normalised on reading), ``joints`` maps joint names to angles (radians)
    or slide positions. Returns the normalised dict (plain JSON types).
    """
    return _posture(_Ctx(source, path), data)


def _grasp(obj_in: Any, ctx: _Ctx) -> Grasp:
    obj = _object(ctx, obj_in)
    fmt = obj.get("format", MISSING)
    if fmt != GRASP_FORMAT:
        raise ctx.at("format").fail(f'"{GRASP_FORMAT}"', fmt)
    _check_keys(ctx, obj, _GRASP_KEYS)
    for key in ("name", "description", "object"):
        if key in obj:
            _string(ctx.at(key), obj[key])
    com = _vector(ctx.at("center_of_mass"), obj.get("center_of_mass", [0.0, 0.0, 0.0]))
    ts = _number(ctx.at("torque_scale"), obj.get("torque_scale", 1.0), minimum=1.0 / MAX_MAGNITUDE)
    default_model = None
    if "contact_model" in obj:
        default_model = contact_model_from_dict(obj["contact_model"], ctx.at("contact_model"))
    contacts = obj.get("contacts", MISSING)
    cctx = ctx.at("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise cctx.fail("a non-empty list of contacts", contacts)
    if len(contacts) > MAX_CONTACTS:
        raise cctx.fail(f"at most {MAX_CONTACTS} contacts", f"{len(contacts)} contacts")
    positions, normals, models, links = [], [], [], []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = _object(ci, c)
        _check_keys(ci, c, {"position", "normal", "contact_model", "name", "link"})
        if "name" in c:
            _string(ci.at("name"), c["name"])
        if "link" in c:
            links.append(_string(ci.at("link"), c["link"]))
        positions.append(_vector(ci.at("position"), c.get("position", MISSING)))
        normals.append(_unit_normal(ci.at("normal"), c.get("normal", MISSING)))
        if "contact_model" in c:
            models.append(contact_model_from_dict(c["contact_model"], ci.at("contact_model")))
        elif default_model is not None:
            models.append(default_model)
        else:
            raise ci.at("contact_model").fail(
                "a contact model (here or in the top-level contact_model)", MISSING
            )
    if links and len(links) != len(contacts):
        missing = next(i for i, c in enumerate(contacts) if "link" not in c)
        raise cctx.at(missing).at("link").fail(
            "a link name (every contact has one when any has)", MISSING)
    hand = _posture(ctx.at("hand"), obj["hand"]) if "hand" in obj else None
    return Grasp(np.array(positions), np.array(normals), tuple(models), com, ts,
                 tuple(links) if links else None, hand)


def grasp_from_dict(data: Any, source: str = "<grasp>") -> Grasp:
    """Build a :class:`Grasp` from its JSON form (schema ``grasp``), validating every field."""
    return _grasp(data, _Ctx(source))


def grasp_to_dict(grasp: Grasp) -> dict:
    """The ``exgrasp.grasp/1`` JSON form of a grasp."""
    models = set(grasp.models)
    out: dict[str, Any] = {
        "format": GRASP_FORMAT,
        "center_of_mass": grasp.center_of_mass.tolist(),
        "torque_scale": grasp.torque_scale,
    }
    shared = len(models) == 1
    if shared:
        out["contact_model"] = grasp.models[0].to_dict()
    contacts = []
    for n in range(grasp.n_contacts):
        c: dict[str, Any] = {"position": grasp.positions[n].tolist(),
                             "normal": grasp.normals[n].tolist()}
        if not shared:
            c["contact_model"] = grasp.models[n].to_dict()
        if grasp.links is not None:
            c["link"] = grasp.links[n]
        contacts.append(c)
    if grasp.hand is not None:
        out["hand"] = {k: (dict(v) if isinstance(v, dict) else v) for k, v in grasp.hand.items()}
    out["contacts"] = contacts
    return out


def load_grasp(spec: str) -> Grasp:
    """A grasp from a JSON file path or ``builtin:NAME``.

    Planar grasps (``exgrasp.grasp2d/1`` files and the planar built-ins of
    :mod:`exgrasp.planar`) come back as :class:`~exgrasp.planar.PlanarGrasp`.
    """
    from .planar import PLANAR_EXAMPLES, PLANAR_GRASP_FORMAT, planar_example, planar_grasp_from_dict

    if spec.startswith("builtin:"):
        from .examples import builtin_example

        name = spec[len("builtin:"):]
        if name in PLANAR_EXAMPLES:
            return planar_example(name)  # type: ignore[return-value]
        return builtin_example(name)
    data = read_json(spec)
    if isinstance(data, dict) and data.get("format") == PLANAR_GRASP_FORMAT:
        return planar_grasp_from_dict(data, spec)  # type: ignore[return-value]
    return grasp_from_dict(data, spec)


# --------------------------------------------------------------------------- tasks


def _direction(ctx: _Ctx, value: Any) -> NDArray[np.float64]:
    v = _vector(ctx, value)
    norm = float(_norms(v))
    if not norm > 0.0:
        raise ctx.fail("a direction: 3 finite numbers, not all zero", value)
    return v / norm


def _task(obj_in: Any, ctx: _Ctx) -> Task:
    obj = _object(ctx, obj_in)
    kind = obj.get("type", MISSING)
    if kind not in TASK_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(TASK_TYPES)}", kind)
    if "format" in obj and obj["format"] != TASK_FORMAT:
        raise ctx.at("format").fail(f'"{TASK_FORMAT}" (or no format field)', obj["format"])
    for key in ("name", "description"):
        if key in obj:
            _string(ctx.at(key), obj[key])
    common = {"type", "format", "name", "description"}
    if kind == "ball":
        _check_keys(ctx, obj, common | {"radius", "dim"})
        r = _number(ctx.at("radius"), obj.get("radius", 1.0), minimum=1.0 / MAX_MAGNITUDE)
        dim = _number(ctx.at("dim"), obj.get("dim", 6), minimum=min(TASK_DIMS),
                      maximum=max(TASK_DIMS), integer=True)
        return ball_task(r, int(dim))
    if kind == "polytope":
        _check_keys(ctx, obj, common | {"wrenches"})
        w = obj.get("wrenches", MISSING)
        wctx = ctx.at("wrenches")
        if not isinstance(w, list) or not w:
            raise wctx.fail("a non-empty list of wrenches", w)
        if len(w) > MAX_TASK_WRENCHES:
            raise wctx.fail(f"at most {MAX_TASK_WRENCHES} wrenches", f"{len(w)} wrenches")
        first = w[0]
        if not isinstance(first, list) or len(first) not in TASK_DIMS:
            raise wctx.at(0).fail(
                f"a wrench of {min(TASK_DIMS)} to {max(TASK_DIMS)} finite numbers", first
            )
        dim = len(first)
        rows = [_vector(wctx.at(i), row, dim) for i, row in enumerate(w)]
        return polytope_task(np.array(rows))
    grav = {"up", "cone_deg", "magnitude", "samples"}
    extra = {"toward", "sweep_deg", "steps"} if kind == "rotation" else set()
    _check_keys(ctx, obj, common | grav | extra)
    up = _direction(ctx.at("up"), obj.get("up", [0.0, 0.0, 1.0]))
    cone = _number(ctx.at("cone_deg"), obj.get("cone_deg", 20.0), minimum=0.0, maximum=90.0,
                   exclusive_max=True)
    mag = _number(ctx.at("magnitude"), obj.get("magnitude", 1.0), minimum=1.0 / MAX_MAGNITUDE)
    samples = _number(ctx.at("samples"), obj.get("samples", 4), minimum=1,
                      maximum=MAX_TASK_SAMPLES, integer=True)
    if kind == "gravity":
        return gravity_task(up, cone, mag, int(samples))
    toward = _direction(ctx.at("toward"), obj.get("toward", [1.0, 0.0, 0.0]))
    sweep = _number(ctx.at("sweep_deg"), obj.get("sweep_deg", 90.0), minimum=0.0, maximum=180.0)
    steps = _number(ctx.at("steps"), obj.get("steps", 4), minimum=1, maximum=MAX_TASK_STEPS,
                    integer=True)
    if float(np.linalg.norm(np.cross(up, toward))) < 1e-9:
        raise ctx.at("toward").fail("a direction not parallel to up", obj.get("toward"))
    try:
        return rotation_task(up, toward, sweep, int(steps), cone, mag, int(samples))
    except InputError as exc:
        raise ctx.error(str(exc)) from None


def task_from_dict(data: Any, source: str = "<task>") -> Task:
    """Build a :class:`Task` from its JSON form (schema ``task``)."""
    return _task(data, _Ctx(source))


def load_task(spec: str) -> Task:
    """A task from ``ball``, ``gravity``, ``rotation`` (defaults) or a JSON file path."""
    if spec in ("ball", "gravity", "rotation"):
        return task_from_dict({"type": spec}, spec)
    if spec.startswith("builtin:"):
        return load_task(spec[len("builtin:"):])
    if not os.path.exists(spec) and not spec.endswith(".json"):
        raise InputError(
            f"--task: unknown task {spec!r}; expected ball, gravity, rotation or a task JSON file"
        )
    return task_from_dict(read_json(spec), spec)


# --------------------------------------------------------------------------- regions


def _samples(ctx: _Ctx, value: Any) -> NDArray[np.float64]:
    """Rows ``[x, y, z, nx, ny, nz]`` with finite coordinates and nonzero normals, shape (k, 6)."""
    expected = "a list of [x, y, z, nx, ny, nz] rows of finite numbers"
    if not isinstance(value, list):
        raise ctx.fail(expected, value)
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 6 or not all(_bounded(v) for v in row):
            raise ctx.at(i).fail("[x, y, z, nx, ny, nz]: 6 finite numbers", row)
    arr = np.array(value, dtype=np.float64).reshape(-1, 6)
    norms = _norms(arr[:, 3:])
    zero = np.flatnonzero(~(norms > 0))
    if len(zero):
        raise ctx.at(int(zero[0])).fail("a nonzero normal (last three numbers)", value[zero[0]])
    arr[:, 3:] /= norms[:, None]
    return arr


_REGIONS_REQUIRED = ("format", "example", "task", "goal", "beta", "contacts")
_REGIONS_FIELDS = {"force_closure": "bool", "facets": "count", "samples": "count", "seed": "count",
                   "method": "name", "object": "object", "params": "object", "timings": "object",
                   "membership": "object", "provenance": "object"}
_OBJECT_FIELDS = {"source": "string", "center_of_mass": "real3", "area": "real>=0",
                  "faces": "count", "watertight": "bool"}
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


def _typed(ctx: _Ctx, value: Any, kind: str) -> Any:
    """``value`` checked against one of the informative field kinds of the regions format."""
    if kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "count":
        ok = (_is_number(value) and value >= 0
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
        ok = _is_number(value) and 0 <= value <= MAX_REAL
    else:  # real3
        ok = (isinstance(value, list) and len(value) == 3
              and all(_is_number(v) and abs(v) <= MAX_REAL for v in value))
    if not ok:
        raise ctx.fail(_KINDS[kind], value)
    return float(value) if kind == "real>=0" else value


def _fields(ctx: _Ctx, obj: dict, kinds: dict[str, str]) -> None:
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
    ctx = _Ctx(source)
    obj = _object(ctx, data)
    fmt = obj.get("format", MISSING)
    if fmt != REGIONS_FORMAT:
        raise ctx.at("format").fail(f'"{REGIONS_FORMAT}"', fmt)
    for key in _REGIONS_REQUIRED:
        if key not in obj:
            raise ctx.at(key).fail("a value (required field)", MISSING)
    example = _grasp(obj["example"], ctx.at("example"))
    task = _task(obj["task"], ctx.at("task"))
    goal = obj["goal"]
    if goal not in GOAL_NAMES:
        raise ctx.at("goal").fail(f"one of {', '.join(GOAL_NAMES)}", goal)
    beta = _number(ctx.at("beta"), obj["beta"], minimum=0.0, exclusive=True)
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
            _number(ectx.at(i), v, minimum=0, maximum=example.n_contacts - 1, integer=True)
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
        c = _object(ci, c)
        for key in ("index",):
            if key in c and _number(ci.at(key), c[key], minimum=0, integer=True) != i:
                raise ci.at(key).fail(f"{i} (regions are listed in contact order)", c[key])
        _fields(ci, c, {"area": "real>=0", "fraction": "real>=0"})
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
                    or not all(_is_number(v) for v in weights)):
                raise wctx.fail(f"{len(arr)} numbers >= 0 (one weight per sample)", weights)
            bad = [i for i, v in enumerate(weights) if not (_bounded(v) and v >= 0)]
            if bad:
                raise wctx.at(bad[0]).fail("a finite weight >= 0", weights[bad[0]])
            w = np.array(weights, dtype=np.float64)
            if len(w) and not w.sum() > 0:
                raise wctx.fail("weights that are not all zero", "all zero")
        regions.append((arr[:, :3], arr[:, 3:], w))
    out["regions"] = regions
    return out


# --------------------------------------------------------------------------- schemas


SCHEMA_DIR = Path(__file__).resolve().parent / "schemas"
"""Where the shipped JSON Schema files live (``NAME.json``)."""


def schema_names() -> tuple[str, ...]:
    """Names of the shipped schemas (``grasp``, ``task``, ``regions``, ...), sorted."""
    if not SCHEMA_DIR.is_dir():  # pragma: no cover - broken installation
        return ()
    return tuple(sorted(p.stem for p in SCHEMA_DIR.glob("*.json")))


def schema_text(name: str) -> str:
    """The text of schema ``name`` as shipped.

    Raises
    ------
    InputError
        Unknown name (the message lists the known ones).
    """
    names = schema_names()
    if name not in names:
        raise InputError(f"schema {name!r}: unknown; known: {', '.join(names)}")
    return (SCHEMA_DIR / f"{name}.json").read_text(encoding="utf-8")


@cache
def load_schema(name: str) -> dict:
    """Schema ``name`` as a dict (cached; do not modify)."""
    return json.loads(schema_text(name))


def _registry() -> Any:
    from referencing import Registry, Resource

    resources = []
    for n in schema_names():
        doc = load_schema(n)
        resources.append((doc.get("$id", f"{n}.json"), Resource.from_contents(doc)))
    return Registry().with_resources(resources)


def _json_path(parts: Any) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += f".{p}" if out else str(p)
    return out


_ADDITIONAL = re.compile(r"\('([^']*)' was unexpected\)")


def schema_errors(data: Any, name: str, source: str = "<json>", limit: int = 1) -> list[str]:
    """Messages for the ways ``data`` breaks schema ``name``, by the ``jsonschema`` package.

    An independent check of the loaders (which implement the schemas
    themselves). Messages have the loaders' form ``SOURCE: json.path: ...``.

    Raises
    ------
    ImportError
        When ``jsonschema`` is not installed (it is not a core dependency).
    """
    import jsonschema

    schema = load_schema(name)
    cls = jsonschema.validators.validator_for(schema)
    validator = cls(schema, registry=_registry())
    found = []
    errors = sorted(validator.iter_errors(data), key=lambda e: (len(e.absolute_path), e.path))
    for err in errors[:limit]:
        best = jsonschema.exceptions.best_match([err])
        path = _json_path(best.absolute_path)
        where = f"{source}: {path}" if path else source
        found.append(f"{where}: {' '.join(best.message.split())[:200]}")
    return found


# --------------------------------------------------------------------------- output


def dumps(data: Any) -> str:
    """JSON text with NaN/inf refused (they are not JSON)."""
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[^.]+\.tmp$")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's process
        return True
    except OSError:  # pragma: no cover - platform without signals
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike) -> list[str]:
    """Remove temporary files a killed :func:`write_atomic` left next to ``path``.

    Only files named ``.NAME.PID.XXXX.tmp`` for this ``NAME`` whose writing
    process ``PID`` no longer exists are removed. Returns their paths.
    """
    target = Path(path)
    removed = []
    if not target.parent.is_dir():
        return removed
    for entry in target.parent.iterdir():
        m = _TMP.match(entry.name)
        if not m or m.group("name") != target.name or _pid_alive(int(m.group("pid"))):
            continue
        try:
            entry.unlink()
            removed.append(str(entry))
        except FileNotFoundError:  # pragma: no cover - raced with another cleaner
            pass
    return removed


def write_atomic(path: str | os.PathLike, text: str | bytes) -> None:
    """Write a file so that readers see the old content or the new, never a part.

    The data goes to a temporary file ``.NAME.PID.XXXX.tmp`` in the same
    directory, is flushed and fsync'ed, then renamed over ``path`` (atomic on
    POSIX), and the directory is fsync'ed. On an exception (``KeyboardInterrupt``
    and ``SystemExit`` included) the temporary file is removed; one left by a
    ``kill -9`` is removed by the next write to the same path.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target)
    data = text.encode("utf-8") if isinstance(text, str) else text
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp",
                               dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    dir_fd = os.open(target.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)

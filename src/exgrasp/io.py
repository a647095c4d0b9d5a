"""JSON formats (grasp, task, regions) with validation, and atomic writes.

Every loader validates what it reads and raises :class:`InputError` with a
message ``FILE: json.path: expected ..., got VALUE``. Files are JSON only; no
pickle, nothing in them is executed.

Formats: ``exgrasp.grasp/1``, ``exgrasp.regions/1`` (and tasks, which carry a
``type`` instead of a version). Unknown ``format`` versions are refused.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .contact import CONTACT_TYPES, ContactModel
from .errors import ExgraspWarning, InputError
from .grasp import Grasp
from .task import Task, ball_task, gravity_task, polytope_task, rotation_task
from .tol import TOL

GRASP_FORMAT = "exgrasp.grasp/1"
REGIONS_FORMAT = "exgrasp.regions/1"
MAX_INPUT_BYTES = 64 * 2**20
TASK_TYPES = ("ball", "gravity", "rotation", "polytope")


# --------------------------------------------------------------------------- low level


def _short(value: Any, limit: int = 60) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Ctx:
    """Where a value came from: file name and JSON path, for messages."""

    def __init__(self, source: str, path: str = "") -> None:
        self.source = source
        self.path = path

    def at(self, key: str | int) -> _Ctx:
        if isinstance(key, int):
            return _Ctx(self.source, f"{self.path}[{key}]")
        return _Ctx(self.source, f"{self.path}.{key}" if self.path else key)

    def fail(self, expected: str, value: Any) -> InputError:
        where = f"{self.source}: {self.path}" if self.path else self.source
        return InputError(f"{where}: expected {expected}, got {_short(value)}")

    def warn(self, message: str) -> None:
        where = f"{self.source}: {self.path}" if self.path else self.source
        warnings.warn(f"{where}: {message}", ExgraspWarning, stacklevel=4)


def read_json(path: str | os.PathLike) -> Any:
    """Parse a JSON file, with one-line errors for missing, huge or broken files."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    size = p.stat().st_size
    if size > MAX_INPUT_BYTES:
        raise InputError(
            f"{path}: file is {size} bytes; the limit for JSON input is {MAX_INPUT_BYTES} bytes"
        )
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except ValueError as exc:
        raise InputError(f"{path}: invalid JSON: {exc}") from None
    except RecursionError:
        raise InputError(f"{path}: invalid JSON: nested too deeply") from None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def _number(ctx: _Ctx, value: Any, *, minimum: float | None = None, exclusive: bool = False,
            integer: bool = False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if integer:
        ok = ok and float(value).is_integer()
    if ok:
        ok = math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if exclusive else value >= minimum
    if not ok:
        kind = "an integer" if integer else "a finite number"
        if minimum is not None:
            kind += f" {'>' if exclusive else '>='} {minimum:g}"
        raise ctx.fail(kind, value)
    return int(value) if integer else float(value)


def _vector(ctx: _Ctx, value: Any, n: int = 3) -> np.ndarray:
    if (
        not isinstance(value, list)
        or len(value) != n
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not all(math.isfinite(v) for v in value)
    ):
        raise ctx.fail(f"{n} finite numbers", value)
    return np.array(value, dtype=np.float64)


def _object(ctx: _Ctx, value: Any) -> dict:
    if not isinstance(value, dict):
        raise ctx.fail("a JSON object", value)
    return value


def _check_keys(ctx: _Ctx, obj: dict, allowed: set[str]) -> None:
    for key in obj:
        if key not in allowed:
            raise ctx.at(key).fail(f"one of the fields {', '.join(sorted(allowed))}", key)


def _unit_normal(ctx: _Ctx, value: Any) -> np.ndarray:
    v = _vector(ctx, value)
    norm = float(np.linalg.norm(v))
    if norm == 0.0:
        raise ctx.fail("a nonzero normal vector", value)
    if abs(norm - 1.0) > TOL.unit_normal:
        ctx.warn(f"normal has length {norm:.6g}; normalised to unit length")
    return v / norm


# --------------------------------------------------------------------------- grasps


def contact_model_from_dict(data: Any, ctx: _Ctx) -> ContactModel:
    obj = _object(ctx, data)
    _check_keys(ctx, obj, {"type", "friction", "edges", "torsion"})
    kind = obj.get("type")
    if kind not in CONTACT_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(CONTACT_TYPES)}", kind)
    if kind == "frictionless":
        return ContactModel("frictionless", 0.0, 1)
    friction = _number(ctx.at("friction"), obj.get("friction", 0.5), minimum=0.0)
    edges = _number(ctx.at("edges"), obj.get("edges", 6), minimum=3, integer=True)
    torsion = 0.0
    if kind == "soft":
        torsion = _number(ctx.at("torsion"), obj.get("torsion", 0.0), minimum=0.0)
    return ContactModel(kind, friction, int(edges), torsion)


def grasp_from_dict(data: Any, source: str = "<grasp>") -> Grasp:
    """Build a :class:`Grasp` from its JSON form, validating every field."""
    ctx = _Ctx(source)
    obj = _object(ctx, data)
    fmt = obj.get("format")
    if fmt != GRASP_FORMAT:
        raise ctx.at("format").fail(f'"{GRASP_FORMAT}"', fmt)
    _check_keys(ctx, obj, {"format", "center_of_mass", "torque_scale", "contact_model",
                           "contacts", "name", "description", "object"})
    com = _vector(ctx.at("center_of_mass"), obj.get("center_of_mass", [0.0, 0.0, 0.0]))
    ts = _number(ctx.at("torque_scale"), obj.get("torque_scale", 1.0), minimum=0.0,
                 exclusive=True)
    default_model = None
    if "contact_model" in obj:
        default_model = contact_model_from_dict(obj["contact_model"], ctx.at("contact_model"))
    contacts = obj.get("contacts")
    cctx = ctx.at("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise cctx.fail("a non-empty list of contacts", contacts)
    positions, normals, models = [], [], []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = _object(ci, c)
        _check_keys(ci, c, {"position", "normal", "contact_model", "name"})
        if "position" not in c:
            raise ci.at("position").fail("3 finite numbers", None)
        if "normal" not in c:
            raise ci.at("normal").fail("3 finite numbers", None)
        positions.append(_vector(ci.at("position"), c["position"]))
        normals.append(_unit_normal(ci.at("normal"), c["normal"]))
        if "contact_model" in c:
            models.append(contact_model_from_dict(c["contact_model"], ci.at("contact_model")))
        elif default_model is not None:
            models.append(default_model)
        else:
            raise ci.at("contact_model").fail("a contact model (here or at the top level)", None)
    return Grasp(np.array(positions), np.array(normals), tuple(models), com, ts)


def grasp_to_dict(grasp: Grasp) -> dict:
    """The ``exgrasp.grasp/1`` JSON form of a grasp."""
    models = {m for m in grasp.models}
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
        contacts.append(c)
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


def task_from_dict(data: Any, source: str = "<task>") -> Task:
    """Build a :class:`Task` from its JSON form."""
    ctx = _Ctx(source)
    obj = _object(ctx, data)
    kind = obj.get("type")
    if kind not in TASK_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(TASK_TYPES)}", kind)
    common = {"type", "format", "name", "description"}
    if kind == "ball":
        _check_keys(ctx, obj, common | {"radius", "dim"})
        r = _number(ctx.at("radius"), obj.get("radius", 1.0), minimum=0.0, exclusive=True)
        dim = _number(ctx.at("dim"), obj.get("dim", 6), minimum=2, integer=True)
        return ball_task(r, int(dim))
    if kind == "polytope":
        _check_keys(ctx, obj, common | {"wrenches"})
        w = obj.get("wrenches")
        wctx = ctx.at("wrenches")
        if not isinstance(w, list) or not w:
            raise wctx.fail("a non-empty list of wrenches", w)
        dim = len(w[0]) if isinstance(w[0], list) else 6
        rows = [_vector(wctx.at(i), row, dim) for i, row in enumerate(w)]
        return polytope_task(np.array(rows))
    grav = {"up", "cone_deg", "magnitude", "samples"}
    up = _vector(ctx.at("up"), obj.get("up", [0.0, 0.0, 1.0]))
    cone = _number(ctx.at("cone_deg"), obj.get("cone_deg", 20.0), minimum=0.0)
    mag = _number(ctx.at("magnitude"), obj.get("magnitude", 1.0), minimum=0.0, exclusive=True)
    samples = _number(ctx.at("samples"), obj.get("samples", 4), minimum=1, integer=True)
    if np.linalg.norm(up) == 0:
        raise ctx.at("up").fail("a nonzero direction", obj.get("up"))
    if cone >= 90:
        raise ctx.at("cone_deg").fail("a number in [0, 90)", cone)
    if kind == "gravity":
        _check_keys(ctx, obj, common | grav)
        return gravity_task(up, cone, mag, int(samples))
    _check_keys(ctx, obj, common | grav | {"toward", "sweep_deg", "steps"})
    toward = _vector(ctx.at("toward"), obj.get("toward", [1.0, 0.0, 0.0]))
    sweep = _number(ctx.at("sweep_deg"), obj.get("sweep_deg", 90.0), minimum=0.0)
    steps = _number(ctx.at("steps"), obj.get("steps", 4), minimum=1, integer=True)
    if sweep > 180:
        raise ctx.at("sweep_deg").fail("a number in [0, 180]", sweep)
    try:
        return rotation_task(up, toward, sweep, int(steps), cone, mag, int(samples))
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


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


# --------------------------------------------------------------------------- output


def dumps(data: Any) -> str:
    """JSON text with NaN/inf refused (they are not JSON)."""
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


def write_atomic(path: str | os.PathLike, text: str | bytes) -> None:
    """Write a file so that readers see the old content or the new, never a part.

    The data goes to a temporary file in the same directory, is flushed and
    fsync'ed, then renamed over ``path`` (atomic on POSIX), and the directory is
    fsync'ed.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    data = text.encode("utf-8") if isinstance(text, str) else text
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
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

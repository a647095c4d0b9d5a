"""The grasp format ``exgrasp.grasp/1`` (and dispatch to ``exgrasp.grasp2d/1`` and built-ins)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.contact import CONTACT_TYPES, ContactModel
from ..core.grasp import Grasp
from ..tol import LIMITS, TOL
from .fields import (
    MISSING,
    Ctx,
    as_list,
    as_number,
    as_object,
    as_string,
    as_unit_normal,
    as_vector,
    check_keys,
    norms,
)
from .jsonfile import read_json

GRASP_FORMAT = "exgrasp.grasp/1"
TORQUE_SCALE_AUTO = "auto"
"""The ``torque_scale`` value that means :func:`auto_torque_scale`."""


# --------------------------------------------------------------------------- grasps


def contact_model_from_dict(data: Any, ctx: Ctx) -> ContactModel:
    """A :class:`ContactModel` from ``{"type": ..., "friction": ..., "edges": ..., "torsion": ...}``.

    ``frictionless`` takes no other field, ``hard`` takes ``friction`` (default
    0.5, at most ``LIMITS.friction``) and ``edges`` (default 6, 3 to
    ``LIMITS.edges``), ``soft`` also ``torsion`` (a length >= 0, default 0).
    """
    obj = as_object(ctx, data)
    kind = obj.get("type", MISSING)
    if kind not in CONTACT_TYPES:
        raise ctx.at("type").fail(f"one of {', '.join(CONTACT_TYPES)}", kind)
    if kind == "frictionless":
        check_keys(ctx, obj, {"type"})
        return ContactModel("frictionless", 0.0, 1)
    check_keys(ctx, obj, {"type", "friction", "edges"} | ({"torsion"} if kind == "soft" else set()))
    friction = as_number(ctx.at("friction"), obj.get("friction", 0.5), minimum=0.0,
                       maximum=LIMITS.friction)
    edges = as_number(ctx.at("edges"), obj.get("edges", 6), minimum=3, maximum=LIMITS.edges,
                    integer=True)
    torsion = 0.0
    if kind == "soft":
        torsion = as_number(ctx.at("torsion"), obj.get("torsion", 0.0), minimum=0.0)
    return ContactModel(kind, friction, int(edges), torsion)


_GRASP_KEYS = {"format", "center_of_mass", "torque_scale", "contact_model", "contacts", "name",
               "description", "object", "hand"}



def parse_posture(ctx: Ctx, value: Any) -> dict[str, Any]:
    """The hand posture at ``ctx``: ``{"model"?, "wrist": {"position", "quaternion"}, "joints"}``."""
    obj = as_object(ctx, value)
    check_keys(ctx, obj, {"model", "wrist", "joints"})
    out: dict[str, Any] = {}
    if "model" in obj:
        out["model"] = as_string(ctx.at("model"), obj["model"])
    wctx = ctx.at("wrist")
    wrist = as_object(wctx, obj.get("wrist", MISSING))
    check_keys(wctx, wrist, {"position", "quaternion"})
    position = as_vector(wctx.at("position"), wrist.get("position", MISSING))
    quat = as_vector(wctx.at("quaternion"), wrist.get("quaternion", MISSING), 4)
    norm = float(norms(quat))
    if not norm > 0.0:
        raise wctx.at("quaternion").fail("a nonzero quaternion [w, x, y, z]", wrist["quaternion"])
    if abs(norm - 1.0) > TOL.unit_normal:
        wctx.at("quaternion").warn(f"quaternion has length {norm:.6g}; normalised")
    out["wrist"] = {"position": position.tolist(), "quaternion": (quat / norm).tolist()}
    jctx = ctx.at("joints")
    joints = as_object(jctx, obj.get("joints", MISSING))
    if len(joints) > LIMITS.joints:
        raise jctx.fail(f"at most {LIMITS.joints} joints", f"{len(joints)} joints")
    out["joints"] = {as_string(jctx, k, 200): as_number(jctx.at(k), v) for k, v in joints.items()}
    return out


def posture_from_dict(data: Any, source: str = "<posture>", path: str = "") -> dict[str, Any]:
    """Validate a hand posture ``{"model"?, "wrist": {"position", "quaternion"}, "joints"}``.

    ``position`` in the object's length unit, ``quaternion`` ``[w, x, y, z]``
    (normalised on reading), ``joints`` maps joint names to angles (radians)
    or slide positions. Returns the normalised dict (plain JSON types).
    """
    return parse_posture(Ctx(source, path), data)


def parse_grasp(obj_in: Any, ctx: Ctx) -> Grasp:
    """The grasp at ``ctx`` (a whole file or a field of one, e.g. a regions file's ``example``)."""
    obj = as_object(ctx, obj_in)
    fmt = obj.get("format", MISSING)
    if fmt != GRASP_FORMAT:
        raise ctx.at("format").fail(f'"{GRASP_FORMAT}"', fmt)
    check_keys(ctx, obj, _GRASP_KEYS)
    for key in ("name", "description", "object"):
        if key in obj:
            as_string(ctx.at(key), obj[key])
    com = as_vector(ctx.at("center_of_mass"), obj.get("center_of_mass", [0.0, 0.0, 0.0]))
    ts_in = obj.get("torque_scale", 1.0)
    if isinstance(ts_in, str) and ts_in != TORQUE_SCALE_AUTO:
        raise ctx.at("torque_scale").fail(f'a length > 0 or "{TORQUE_SCALE_AUTO}"', ts_in)
    ts = (ts_in if ts_in == TORQUE_SCALE_AUTO else
          as_number(ctx.at("torque_scale"), ts_in, minimum=1.0 / LIMITS.magnitude))
    default_model = None
    if "contact_model" in obj:
        default_model = contact_model_from_dict(obj["contact_model"], ctx.at("contact_model"))
    contacts = obj.get("contacts", MISSING)
    cctx = ctx.at("contacts")
    as_list(cctx, contacts, "contacts", LIMITS.contacts)
    positions, normals, models, links = [], [], [], []
    for i, c in enumerate(contacts):
        ci = cctx.at(i)
        c = as_object(ci, c)
        check_keys(ci, c, {"position", "normal", "contact_model", "name", "link"})
        if "name" in c:
            as_string(ci.at("name"), c["name"])
        if "link" in c:
            links.append(as_string(ci.at("link"), c["link"]))
        positions.append(as_vector(ci.at("position"), c.get("position", MISSING)))
        normals.append(as_unit_normal(ci.at("normal"), c.get("normal", MISSING)))
        if "contact_model" in c:
            models.append(contact_model_from_dict(c["contact_model"], ci.at("contact_model")))
        elif default_model is not None:
            models.append(default_model)
        else:
            raise ci.at("contact_model").fail(
                "a contact model (here or in the top-level contact_model)", MISSING
            )
    if ts == TORQUE_SCALE_AUTO:
        ts = auto_torque_scale(np.array(positions), com)
        if not ts >= 1.0 / LIMITS.magnitude:
            raise ctx.at("torque_scale").error(
                '"auto" needs a contact away from the center_of_mass; every contact is at it')
    if links and len(links) != len(contacts):
        missing = next(i for i, c in enumerate(contacts) if "link" not in c)
        raise cctx.at(missing).at("link").fail(
            "a link name (every contact has one when any has)", MISSING)
    hand = parse_posture(ctx.at("hand"), obj["hand"]) if "hand" in obj else None
    return Grasp(np.array(positions), np.array(normals), tuple(models), com, ts,
                 tuple(links) if links else None, hand)


def auto_torque_scale(positions: np.ndarray, center_of_mass: np.ndarray) -> float:
    """``"torque_scale": "auto"``: the largest distance of a contact from the centre of mass.

    A length of the grasp's own size, so torques and forces weigh alike and the
    quality does not depend on the unit of length (metres or millimetres give the
    same Q). ``positions`` (N, 3), ``center_of_mass`` (3,), same length unit.
    """
    return float(np.max(np.linalg.norm(positions - center_of_mass, axis=1)))


def grasp_from_dict(data: Any, source: str = "<grasp>") -> Grasp:
    """Build a :class:`Grasp` from its JSON form (schema ``grasp``), validating every field."""
    return parse_grasp(data, Ctx(source))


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
    from ..planar.model import PLANAR_EXAMPLES, PLANAR_GRASP_FORMAT, planar_example
    from .planar import planar_grasp_from_dict

    if spec.startswith("builtin:"):
        from ..mesh.examples import builtin_example

        name = spec[len("builtin:"):]
        if name in PLANAR_EXAMPLES:
            return planar_example(name)  # type: ignore[return-value]
        return builtin_example(name)
    data = read_json(spec)
    if isinstance(data, dict) and data.get("format") == PLANAR_GRASP_FORMAT:
        return planar_grasp_from_dict(data, spec)  # type: ignore[return-value]
    return grasp_from_dict(data, spec)



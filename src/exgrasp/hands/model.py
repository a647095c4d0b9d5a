"""Hand models: MJCF or URDF files (or ``builtin:NAME``) read with MuJoCo's ``MjSpec``.

What real files need, and what is done about it:

* URDF links without ``<inertial>``: MuJoCo computes their inertia from the
  collision geometry (density 1000 kg/m^3); masses are bounded below by
  ``LIMITS.link_mass`` and inertias by ``LIMITS.link_inertia``, and a warning
  says how many links had none.
* Missing visual meshes: MuJoCo's URDF import discards visuals; in MJCF files,
  geoms that do not collide (``contype = conaffinity = 0``) whose mesh file is
  missing are dropped with a warning, so only the collision geometry is used.
* Collision geoms may be primitives (sphere, capsule, box, cylinder,
  ellipsoid) or meshes (OBJ/STL; MuJoCo collides with their convex hulls).

The *links* of a hand are its bodies that carry collision geoms; contacts are
labelled with them. The *root* is the top body (the URDF root link, the first
body of the MJCF worldbody): a hand pose is the pose of that body.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ExgraspWarning, InputError, install_hint
from .builtin import BUILTIN_HANDS, builtin_hand_xml
from .upstream import LIMITS


def import_mujoco() -> Any:
    """The ``mujoco`` module, or an InputError saying how to install it (the ``sim`` extra)."""
    try:
        import mujoco
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError(
            f"hands need the MuJoCo bindings (mujoco>=3.2): {install_hint('sim')}"
        ) from None
    return mujoco


@dataclass(frozen=True)
class Joint:
    """A hand joint: ``name``, ``kind`` ("hinge" radians or "slide" metres) and its ``range``."""

    name: str
    kind: str
    range: tuple[float, float]


@dataclass(frozen=True, eq=False)
class Hand:
    """A hand model, read once; :meth:`spec` gives a fresh ``MjSpec`` each time.

    Attributes
    ----------
    source : str
        Path or ``builtin:NAME`` as given.
    root : str
        Name of the root body (the wrist).
    joints : tuple of Joint
        In MuJoCo's order.
    links : tuple of str
        Bodies with collision geoms (candidate contact links).
    notes : tuple of str
        What was done to load the file (warned once, at load).
    """

    source: str
    root: str
    joints: tuple[Joint, ...]
    links: tuple[str, ...]
    notes: tuple[str, ...]
    _xml: str | None = None
    _path: str | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits, shape (J,)."""
        return np.array([j.range[0] for j in self.joints])

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits, shape (J,)."""
        return np.array([j.range[1] for j in self.joints])

    def spec(self) -> Any:
        """A fresh, uncompiled ``mujoco.MjSpec`` of the hand (static bodies not fused)."""
        return _read_spec(self.source, self._xml, self._path)[0]


def _read_spec(source: str, xml: str | None, path: str | None) -> tuple[Any, list[str]]:
    mujoco = import_mujoco()
    notes: list[str] = []
    try:
        spec = mujoco.MjSpec.from_string(xml) if xml is not None else mujoco.MjSpec.from_file(path)
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        raise InputError(f"{source}: cannot read the hand: {_first_line(exc)}") from None
    spec.compiler.fusestatic = False
    spec.compiler.boundmass = LIMITS.link_mass
    spec.compiler.boundinertia = LIMITS.link_inertia
    base = os.path.dirname(path) if path else ""
    missing = []
    for geom in list(spec.geoms):
        if geom.type != mujoco.mjtGeom.mjGEOM_MESH or geom.contype or geom.conaffinity:
            continue
        mesh = spec.mesh(geom.meshname)
        if mesh is not None and mesh.file and not _mesh_exists(base, spec, mesh.file):
            missing.append(mesh.file)
            spec.delete(geom)
    for mesh in list(spec.meshes):
        if mesh.file and not _mesh_exists(base, spec, mesh.file) and mesh.file in missing:
            spec.delete(mesh)
    if missing:
        notes.append(f"{len(missing)} visual mesh file(s) missing (first: {missing[0]}): "
                     "collision geometry only")
    return spec, notes


def _mesh_exists(base: str, spec: Any, file: str) -> bool:
    meshdir = spec.meshdir or ""
    return os.path.isfile(os.path.join(base, meshdir, file)) or os.path.isfile(os.path.join(base, file))


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:200]


def _urdf_links_without_inertial(path: str) -> tuple[int, int]:
    """(links without ``<inertial>``, links) of a URDF file."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return 0, 0
    links = root.findall("link")
    return sum(1 for link in links if link.find("inertial") is None), len(links)


def load_hand(spec: str) -> Hand:
    """Read a hand: an MJCF (``.xml``) or URDF (``.urdf``) path, or ``builtin:NAME``.

    Raises
    ------
    InputError
        No such file, a file MuJoCo cannot read or compile, a hand without
        hinge or slide joints, or with joints of another kind.
    """
    mujoco = import_mujoco()
    xml = path = None
    notes: list[str] = []
    if spec.startswith("builtin:"):
        name = spec[len("builtin:"):]
        if name not in BUILTIN_HANDS:
            raise InputError(f"{spec}: unknown built-in hand; expected one of "
                             f"{', '.join('builtin:' + h for h in BUILTIN_HANDS)}")
        xml = builtin_hand_xml(name)
    else:
        if not os.path.exists(spec):
            raise InputError(f"{spec}: no such file")
        if not os.path.isfile(spec):
            raise InputError(f"{spec}: not a regular file, expected an MJCF or URDF hand")
        path = os.path.abspath(spec)
        if spec.lower().endswith(".urdf"):
            without, total = _urdf_links_without_inertial(path)
            if without:
                notes.append(
                    f"{without} of {total} URDF links have no <inertial>: inertia from the "
                    f"collision geometry (density 1000 kg/m^3), masses at least {LIMITS.link_mass:g} kg"
                )
    mj_spec, more = _read_spec(spec, xml, path)
    notes.extend(more)
    try:
        model = mj_spec.compile()
    except Exception as exc:
        raise InputError(f"{spec}: cannot compile the hand: {_first_line(exc)}") from None
    top = [b for b in mj_spec.worldbody.bodies]
    if len(top) != 1:
        raise InputError(f"{spec}: expected one top body (the wrist) under the worldbody, "
                         f"found {len(top)}")
    if model.njnt == 0:
        raise InputError(f"{spec}: the hand has no joints")
    joints = []
    kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}
    for j in range(model.njnt):
        kind = kinds.get(int(model.jnt_type[j]))
        name = model.joint(j).name
        if kind is None:
            raise InputError(f"{spec}: joint {name!r} is neither a hinge nor a slide joint; "
                             "a hand is attached by its root body, its own joints must be 1-DoF")
        lo, hi = (float(v) for v in model.jnt_range[j])
        if not model.jnt_limited[j]:
            lo, hi = (-np.pi, np.pi) if kind == "hinge" else (-0.1, 0.1)
            notes.append(f"joint {name!r} has no limits: using [{lo:g}, {hi:g}]")
        joints.append(Joint(name, kind, (lo, hi)))
    links = []
    for b in range(1, model.nbody):
        ids = range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])
        if any(model.geom_contype[g] or model.geom_conaffinity[g] for g in ids):
            links.append(model.body(b).name)
    for note in notes:
        warnings.warn(f"{spec}: {note}", ExgraspWarning, stacklevel=2)
    return Hand(spec, top[0].name, tuple(joints), tuple(links), tuple(notes), xml, path)


def hand_info(hand: Hand) -> dict[str, Any]:
    """What ``exgrasp hand info`` prints: joints with limits, links, root, mass."""
    mujoco = import_mujoco()
    model = hand.spec().compile()
    geoms: dict[str, list[str]] = {}
    names = {int(v): k for k, v in mujoco.mjtGeom.__members__.items()}
    for g in range(model.ngeom):
        if model.geom_contype[g] or model.geom_conaffinity[g]:
            kind = names.get(int(model.geom_type[g]), "?").replace("mjGEOM_", "").lower()
            geoms.setdefault(model.body(int(model.geom_bodyid[g])).name, []).append(kind)
    return {
        "hand": hand.source,
        "root": hand.root,
        "joints": [{"name": j.name, "type": j.kind, "range": list(j.range)} for j in hand.joints],
        "links": [{"name": name, "geoms": geoms.get(name, [])} for name in hand.links],
        "mass": float(model.body_mass.sum()),
        "notes": list(hand.notes),
    }


def hand_size(hand: Hand) -> float:
    """Reach of the hand at rest (m): the largest distance from the root body's origin to the
    bounding sphere of a colliding geom, every joint at 0 clipped into its range."""
    mujoco = import_mujoco()
    model = hand.spec().compile()
    data = mujoco.MjData(model)
    for j in hand.joints:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        data.qpos[model.jnt_qposadr[jid]] = np.clip(0.0, *j.range)
    mujoco.mj_kinematics(model, data)
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.root)
    colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    reach = np.linalg.norm(data.geom_xpos - data.xpos[root], axis=1) + model.geom_rbound
    return float(reach[colliding].max())

"""Planar grasps: objects in the xy-plane, wrenches ``(fx, fy, tau)`` or forces ``(fx, fy)``.

The paper's figures 5-7 are planar. A :class:`PlanarGrasp` offers what a
:class:`~exgrasp.family.Family` needs of a grasp (``extremes``,
``candidate_wrenches``, ``n_contacts``, ``models``), so the hull, epsilon and
membership code runs unchanged with the wrench dimension as data:

* ``dim = 3``: wrench ``[fx, fy, tau / torque_scale]`` with
  ``tau = (p - com) x f = rx fy - ry fx`` (a rigid lamina in the plane);
* ``dim = 2``: forces only, ``[fx, fy]``: the paper's frictionless disk, on
  which contacts cannot apply torque about the centre.

Conventions (those of :mod:`exgrasp.contact`, in 2-D): contacts carry the
OUTWARD unit normal of the outline; the finger pushes along ``d = -normal``;
the tangent is ``t = (-d_y, d_x)`` (``d`` turned +90 degrees); every extreme has
unit normal force. A frictionless contact has the one extreme ``d``; a hard
contact with friction ``mu`` has the two edges ``d + mu t`` and ``d - mu t`` of
its friction cone (the planar cone is exact: no pyramid approximation).

Planar tasks (:func:`planar_task`): the ball of radius ``r`` in R^dim, the
gravity set (forces of unit magnitude within ``cone_deg`` of ``up``, default
``+y``, represented by the two cone edges), a rotation (that set swept toward
``toward``) and explicit polytopes.

The JSON form of a planar grasp is ``exgrasp.grasp2d/1`` (see
``docs/figures.md``); built-in planar examples are in :data:`PLANAR_EXAMPLES`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.contact import friction_forces, point_wrenches, tangent_frame
from ..core.grasp import frozen, stack_extremes
from ..core.grasplike import classes_by_model
from ..core.task import Task, ball_task, unit_direction
from ..errors import InputError
from ..tol import TOL

PLANAR_GRASP_FORMAT = "exgrasp.grasp2d/1"
PLANAR_CONTACT_TYPES: tuple[str, ...] = ("frictionless", "hard")
PLANAR_DIMS: tuple[int, ...] = (2, 3)
WRENCH_LABELS = {3: ("fx", "fy", "tau"), 2: ("fx", "fy")}


# --------------------------------------------------------------------------- contact models


@dataclass(frozen=True)
class PlanarContactModel:
    """A point contact in the plane.

    Parameters
    ----------
    type : {"frictionless", "hard"}
    friction : float
        Coulomb coefficient ``mu >= 0`` of a hard contact (ignored when frictionless).
    """

    type: str = "hard"
    friction: float = 0.5

    def __post_init__(self) -> None:
        if self.type not in PLANAR_CONTACT_TYPES:
            raise InputError(
                f"contact_model.type: expected one of {', '.join(PLANAR_CONTACT_TYPES)} for a planar "
                f"contact, got {self.type!r}"
            )
        f = self.friction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or f < 0:
            raise InputError(f"contact_model.friction: expected a finite number >= 0, got {f!r}")
        if self.type == "frictionless":
            object.__setattr__(self, "friction", 0.0)
        else:
            object.__setattr__(self, "friction", float(f))

    @property
    def n_extremes(self) -> int:
        """``L``: 1 (frictionless) or 2 (the two edges of the friction cone)."""
        return 1 if self.type == "frictionless" else 2

    def tangent_directions(self) -> NDArray[np.float64]:
        """Directions of the cone's edges along the tangent ``t``: ``[[1], [-1]]``, shape (2, 1)
        ((0, 1) when frictionless); see :func:`exgrasp.core.contact.friction_forces`."""
        if self.type == "frictionless":
            return np.zeros((0, 1))
        return np.array([[1.0], [-1.0]])

    def to_dict(self) -> dict:
        if self.type == "frictionless":
            return {"type": "frictionless"}
        return {"type": "hard", "friction": self.friction}


PLANAR_FRICTIONLESS = PlanarContactModel("frictionless", 0.0)


def planar_tangent(d: ArrayLike) -> NDArray[np.float64]:
    """``t = (-d_y, d_x)``: the pushing direction turned +90 degrees, shape like ``d`` (..., 2)."""
    return tangent_frame(np.asarray(d, dtype=np.float64))[..., 0, :]


def planar_contact_forces(normals: ArrayLike, model: PlanarContactModel) -> NDArray[np.float64]:
    """Force extremes of ``model`` at outward ``normals``.

    The planar case of :func:`exgrasp.core.contact.friction_forces`.

    Parameters
    ----------
    normals : array_like, shape (S, 2)
        Outward unit normals.
    model : PlanarContactModel

    Returns
    -------
    ndarray, shape (S, L, 2)
        ``d`` (frictionless) or ``d + mu t, d - mu t`` (hard), ``d = -normal``.
    """
    return friction_forces(np.asarray(normals, dtype=np.float64).reshape(-1, 2), model)


def planar_contact_wrenches(
    positions: ArrayLike,
    normals: ArrayLike,
    model: PlanarContactModel,
    center_of_mass: ArrayLike = (0.0, 0.0),
    torque_scale: float = 1.0,
    dim: int = 3,
) -> NDArray[np.float64]:
    """Unit wrench extremes ``Y(c)`` of planar contacts (eq. 1 in the plane).

    The planar case of :func:`exgrasp.core.contact.point_wrenches`.

    Parameters
    ----------
    positions, normals : array_like, shape (S, 2)
        Contact points (length units) and outward unit normals.
    model : PlanarContactModel
    center_of_mass : array_like, shape (2,)
        Torques are taken about this point.
    torque_scale : float
        A length dividing the torque.
    dim : {3, 2}
        3: rows ``[fx, fy, (rx fy - ry fx) / torque_scale]``; 2: rows ``[fx, fy]``.

    Returns
    -------
    ndarray, shape (S, L, dim)
    """
    forces = planar_contact_forces(normals, model)
    if dim == 2:
        return forces
    return point_wrenches(positions, forces, center_of_mass, torque_scale)


# --------------------------------------------------------------------------- grasps


@dataclass(frozen=True, eq=False)
class PlanarGrasp:
    """A grasp of an object in the xy-plane: N point contacts.

    Parameters
    ----------
    positions : ndarray, shape (N, 2)
        Contact points in the object's frame (length units).
    normals : ndarray, shape (N, 2)
        Outward unit normals of the outline at the contacts.
    models : tuple of PlanarContactModel, length N (or 1, shared)
    center_of_mass : ndarray, shape (2,)
    torque_scale : float
        Length dividing torques (``dim = 3``).
    dim : {3, 2}
        Wrench dimension: ``(fx, fy, tau)`` or forces only ``(fx, fy)``.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    models: tuple[PlanarContactModel, ...]
    center_of_mass: NDArray[np.float64] = field(default_factory=lambda: frozen([0.0, 0.0], (2,)))
    torque_scale: float = 1.0
    dim: int = 3

    def __post_init__(self) -> None:
        pos = frozen(self.positions, (-1, 2))
        nor = np.array(self.normals, dtype=np.float64).reshape(-1, 2)
        length = np.linalg.norm(nor, axis=1)
        if np.any(length == 0) or not np.all(np.isfinite(nor)) or not np.all(np.isfinite(pos)):
            raise InputError("planar grasp: positions and normals must be finite, normals nonzero")
        nor = frozen(nor / length[:, None], (-1, 2))
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "normals", nor)
        object.__setattr__(self, "center_of_mass", frozen(self.center_of_mass, (2,)))
        models = tuple(self.models)
        if len(models) == 1 and len(pos) > 1:
            models = models * len(pos)
        if not all(isinstance(m, PlanarContactModel) for m in models):
            raise InputError("planar grasp: every contact model must be a PlanarContactModel")
        object.__setattr__(self, "models", models)
        ts = float(self.torque_scale)
        if not math.isfinite(ts) or ts <= 0:
            raise InputError(f"torque_scale: expected a number > 0, got {self.torque_scale!r}")
        object.__setattr__(self, "torque_scale", ts)
        if self.dim not in PLANAR_DIMS:
            raise InputError(f"dim: expected 3 (fx, fy, tau) or 2 (fx, fy), got {self.dim!r}")
        object.__setattr__(self, "dim", int(self.dim))
        if not (len(pos) == len(nor) == len(models)):
            raise InputError("planar grasp: positions, normals and models need one entry per contact")

    @property
    def n_contacts(self) -> int:
        return len(self.positions)

    @property
    def wrench_dim(self) -> int:
        """``dim``: 3 for ``(fx, fy, tau)``, 2 for forces only."""
        return self.dim

    def candidate_classes(self) -> list[list[int]]:
        """Contacts with equal models, grouped: their candidates share ``Y(c)``."""
        return classes_by_model(self.models)

    def contact_extremes(self, n: int) -> NDArray[np.float64]:
        """``Y(g_n)``: the unit wrench extremes of contact ``n``, shape (L_n, dim)."""
        return self.candidate_wrenches(n, self.positions[n : n + 1], self.normals[n : n + 1])[0]

    def extremes(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """All wrench extremes: ``(wrenches (M, dim), contact (M,), extreme (M,))``, contact by contact."""
        return stack_extremes([self.contact_extremes(n) for n in range(self.n_contacts)], self.dim)

    def candidate_wrenches(
        self, n: int, positions: ArrayLike, normals: ArrayLike
    ) -> NDArray[np.float64]:
        """``Y(c)`` of candidates taking the role of contact ``n``, shape (S, L_n, dim)."""
        return planar_contact_wrenches(positions, normals, self.models[n], self.center_of_mass,
                                       self.torque_scale, self.dim)

    def with_contacts(self, positions: ArrayLike, normals: ArrayLike) -> PlanarGrasp:
        """The same models, centre of mass, torque scale and dimension at new contacts."""
        return PlanarGrasp(np.asarray(positions), np.asarray(normals), self.models,
                           self.center_of_mass, self.torque_scale, self.dim)

    def translated(self, offset: ArrayLike) -> PlanarGrasp:
        """The grasp moved rigidly by ``offset`` (shape (2,)), centre of mass included."""
        off = np.asarray(offset, dtype=np.float64).reshape(2)
        return PlanarGrasp(self.positions + off, self.normals, self.models, self.center_of_mass + off,
                           self.torque_scale, self.dim)


# --------------------------------------------------------------------------- tasks


def planar_ball_task(radius: float = 1.0, dim: int = 3) -> Task:
    """The ball of ``radius`` about the origin of the planar wrench space R^dim."""
    task = ball_task(radius, dim)
    spec = dict(task.spec or {})
    spec["dim"] = int(dim)
    return Task("ball", int(dim), radius=task.radius, spec=spec)


def _turn(v: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _cone2(axis: NDArray[np.float64], cone_deg: float, magnitude: float, samples: int):
    if samples == 1:
        return magnitude * axis[None, :]
    half = math.radians(cone_deg)
    angles = np.linspace(-half, half, samples)
    return magnitude * np.array([_turn(axis, a) for a in angles])


def _check_cone(cone_deg: float, magnitude: float, samples: int) -> None:
    if not math.isfinite(cone_deg) or not 0 <= cone_deg < 90:
        raise InputError(f"task.cone_deg: expected a number in [0, 90), got {cone_deg!r}")
    if not math.isfinite(magnitude) or magnitude <= 0:
        raise InputError(f"task.magnitude: expected a number > 0, got {magnitude!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InputError(f"task.samples: expected an integer >= 1, got {samples!r}")


def _force_task(forces: NDArray[np.float64], dim: int, spec: dict) -> Task:
    points = forces if dim == 2 else np.hstack([forces, np.zeros((len(forces), 1))])
    points.flags.writeable = False
    return Task("polytope", dim, points=points, spec=spec)


def planar_gravity_task(
    up: ArrayLike = (0.0, 1.0), cone_deg: float = 20.0, magnitude: float = 1.0, samples: int = 2,
    dim: int = 3,
) -> Task:
    """Support against gravity in the plane: forces of ``magnitude`` within ``cone_deg`` of ``up``.

    The cone is represented by ``samples`` forces spread evenly from
    ``-cone_deg`` to ``+cone_deg`` (by default its two edges), with zero torque.
    The grasp APPLIES these forces to the object.
    """
    axis = unit_direction(up, "task.up", 2)
    _check_cone(cone_deg, magnitude, samples)
    forces = _cone2(axis, cone_deg, magnitude, int(samples))
    spec = {"type": "gravity", "dim": int(dim), "up": axis.tolist(), "cone_deg": float(cone_deg),
            "magnitude": float(magnitude), "samples": int(samples)}
    return _force_task(forces, dim, spec)


def planar_rotation_task(
    up: ArrayLike = (0.0, 1.0), toward: ArrayLike = (1.0, 0.0), sweep_deg: float = 90.0, steps: int = 4,
    cone_deg: float = 20.0, magnitude: float = 1.0, samples: int = 2, dim: int = 3,
) -> Task:
    """The planar gravity set swept from ``up`` toward ``toward`` through ``sweep_deg``.

    ``steps + 1`` axis positions, both ends included; at each, the gravity set
    of :func:`planar_gravity_task`.
    """
    axis = unit_direction(up, "task.up", 2)
    tow = unit_direction(toward, "task.toward", 2)
    _check_cone(cone_deg, magnitude, samples)
    if not math.isfinite(sweep_deg) or not 0 <= sweep_deg <= 180:
        raise InputError(f"task.sweep_deg: expected a number in [0, 180], got {sweep_deg!r}")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise InputError(f"task.steps: expected an integer >= 1, got {steps!r}")
    cross = axis[0] * tow[1] - axis[1] * tow[0]
    if abs(cross) < TOL.parallel and float(axis @ tow) > 0:
        raise InputError(f"task.toward: must not point along up, got {list(np.asarray(toward))!r}")
    sign = 1.0 if cross >= 0 else -1.0
    forces = [_cone2(_turn(axis, sign * math.radians(sweep_deg) * i / steps), cone_deg, magnitude,
                     int(samples)) for i in range(int(steps) + 1)]
    spec = {"type": "rotation", "dim": int(dim), "up": axis.tolist(), "toward": tow.tolist(),
            "sweep_deg": float(sweep_deg), "steps": int(steps), "cone_deg": float(cone_deg),
            "magnitude": float(magnitude), "samples": int(samples)}
    return _force_task(np.concatenate(forces), dim, spec)


# --------------------------------------------------------------------------- built-in examples


def _on_disk(angles_deg: ArrayLike, radius: float, model: PlanarContactModel, dim: int) -> PlanarGrasp:
    a = np.radians(np.asarray(angles_deg, dtype=np.float64))
    normals = np.stack([np.cos(a), np.sin(a)], axis=1)
    return PlanarGrasp(radius * normals, normals, (model,), (0.0, 0.0), 1.0, dim)


def disk_example(count: int, radius: float = 0.05, offset_deg: float = 90.0) -> PlanarGrasp:
    """``count`` frictionless contacts evenly spread on a disk, forces only (dim 2; figs. 5, 6).

    The first contact is at ``offset_deg`` (90: the top of the disk), the others
    follow counter-clockwise every ``360 / count`` degrees.
    """
    return _on_disk(offset_deg + 360.0 * np.arange(count) / count, radius, PLANAR_FRICTIONLESS, 2)


FIG7_ANGLES_DEG = (80.0, 150.0, 200.0, 275.0, 330.0)
"""Contact angles of the five-contact frictionless example of fig. 7 (unevenly spread)."""


def _square(model: PlanarContactModel, placements: list[tuple[str, float]]) -> PlanarGrasp:
    half = 0.05
    sides = {"right": ((half, 0.0), (1.0, 0.0), 1), "left": ((-half, 0.0), (-1.0, 0.0), 1),
             "top": ((0.0, half), (0.0, 1.0), 0), "bottom": ((0.0, -half), (0.0, -1.0), 0)}
    pos, nor = [], []
    for side, along in placements:
        p, n, free = sides[side]
        q = list(p)
        q[free] = along
        pos.append(q)
        nor.append(n)
    return PlanarGrasp(np.array(pos), np.array(nor), (model,), (0.0, 0.0), 1.0, 3)


PLANAR_EXAMPLES: dict[str, tuple[str, str, Callable[[], PlanarGrasp]]] = {
    "disk-3-frictionless": ("disk", "3 frictionless contacts 120 deg apart, forces only (fig. 5)",
                            lambda: disk_example(3)),
    "disk-4-frictionless": ("disk", "4 frictionless contacts 90 deg apart, forces only (fig. 6)",
                            lambda: disk_example(4)),
    "disk-5-frictionless": ("disk", "5 frictionless contacts 72 deg apart, forces only (fig. 6)",
                            lambda: disk_example(5)),
    "disk-5-uneven": ("disk", "5 frictionless contacts unevenly spread, forces only (fig. 7)",
                      lambda: _on_disk(FIG7_ANGLES_DEG, 0.05, PLANAR_FRICTIONLESS, 2)),
    "square-4-frictionless": (
        "square", "4 frictionless contacts, one per side, off-centre so that they resist "
        "both rotations: form closure in (fx, fy, tau)",
        lambda: _square(PLANAR_FRICTIONLESS, [("right", 0.03), ("left", -0.03), ("top", 0.03),
                                              ("bottom", -0.03)])),
    "square-3-hard": (
        "square", "3 hard contacts, mu 0.5: both sides and the bottom, wrench (fx, fy, tau)",
        lambda: _square(PlanarContactModel("hard", 0.5), [("right", 0.01), ("left", 0.01),
                                                          ("bottom", 0.0)])),
}
"""Name -> (built-in outline it was made on, description, factory)."""


def planar_example(name: str) -> PlanarGrasp:
    """The built-in planar example ``name``."""
    entry = PLANAR_EXAMPLES.get(name)
    if entry is None:
        raise InputError(
            f"builtin:{name}: unknown planar example; known: {', '.join(sorted(PLANAR_EXAMPLES))}"
        )
    return entry[2]()


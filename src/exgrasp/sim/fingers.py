"""Finger models: what touches the object and how it is driven.

A finger model is anything with the three methods of :class:`FingerModel`:
``add_to(spec)`` puts its bodies, joints and actuators into a MuJoCo spec
before compilation; ``bind(model)`` finds their ids in the compiled model;
``command(model, data, ramp)`` sets the controls for the current fraction
``ramp`` in [0, 1] of the full load. The protocol (:mod:`exgrasp.sim.protocol`)
never looks inside: a robot hand is another finger model.

:class:`PointFingers` is the model of the physics check: ``N`` small spheres,
each on its own 1-DoF slide joint along its contact's inward normal, anchored
in the world and pushed by a force actuator with the LP's normal force. A
weak spring on each slide (stiffness :attr:`PointFingers.stiffness`, set so
that all the springs together, displaced by the 5 mm hold criterion, give a
small fraction of the load) keeps an object balanced on fingertips from
drifting like an inverted pendulum; it is far too weak to hold the object,
and it acts along the normal only, so it cannot stand in for friction. A
slide's damping removes the fingers' own bounce.

One compiled model serves every grasp with the same number of fingers: the
finger bodies are moved by :meth:`PointFingers.place` (``model.body_pos`` and
``body_quat``), so the object's pieces are compiled once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exgrasp.tol import TOL

if TYPE_CHECKING:
    import mujoco

__all__ = ["FingerModel", "PointFingers", "quat_z_to"]

OBJECT_CONTYPE = 1
"""Collision bits: object geoms collide with fingers, fingers not with each other."""
FINGER_CONTYPE = 2


def _set_coefficient(element: Any, name: str, value: float) -> None:
    """Set a joint's spring or damping coefficient: a number in MuJoCo 3, a
    3-vector (linear term first) in MuJoCo 4."""
    try:
        setattr(element, name, float(value))
    except TypeError:
        setattr(element, name, [float(value), 0.0, 0.0])


class FingerModel(Protocol):
    """What the simulation protocol needs of a finger model."""

    def add_to(self, spec: mujoco.MjSpec) -> None:
        """Add bodies, joints and actuators to ``spec`` (before compilation)."""

    def bind(self, model: mujoco.MjModel) -> None:
        """Find this model's ids in the compiled ``model``."""

    def command(self, model: mujoco.MjModel, data: mujoco.MjData, ramp: float) -> None:
        """Set ``data.ctrl`` for the fraction ``ramp`` in [0, 1] of the full load."""


def quat_z_to(direction: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (w, x, y, z) turning +z onto the unit ``direction`` (3,)."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    z = np.array([0.0, 0.0, 1.0])
    c = float(np.dot(z, d))
    if c < -1 + TOL.antiparallel:
        return np.array([0.0, 1.0, 0.0, 0.0])
    axis = np.cross(z, d)
    q = np.array([1.0 + c, *axis])
    return q / np.linalg.norm(q)


@dataclass
class PointFingers:
    """``count`` sphere fingers on world-anchored slide joints with force actuators.

    Parameters
    ----------
    count : int
        Number of fingers ``N``.
    radius : float
        Sphere radius, m.
    mass : float
        Mass of each finger, kg.
    stiffness : float
        Slide spring, N/m (about the placed position).
    damping : float
        Slide damping, N s/m.
    travel : float
        The slide's range is ``[-travel, travel]`` about the placed position, m.
    friction : (3,) floats
        MuJoCo geom friction of the fingers (the contact takes the larger of
        the two geoms' values; the object has the same).
    condim : int
        1 frictionless, 3 sliding friction.
    clearance : float
        Fingers start this far off the surface, m, and are pushed onto it.
    """

    count: int
    radius: float = 0.004
    mass: float = 0.01
    stiffness: float = 0.0
    damping: float = 0.5
    travel: float = 0.03
    friction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    condim: int = 3
    clearance: float = 0.0
    _bodies: list[int] = field(default_factory=list, repr=False)
    _joints: list[int] = field(default_factory=list, repr=False)
    _actuators: list[int] = field(default_factory=list, repr=False)
    _geoms: list[int] = field(default_factory=list, repr=False)
    _forces: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)

    def add_to(self, spec: mujoco.MjSpec) -> None:
        import mujoco

        inertia = 0.4 * self.mass * self.radius**2
        for i in range(self.count):
            body = spec.worldbody.add_body()
            body.name = f"finger{i}"
            body.explicitinertial = True
            body.mass = self.mass
            body.inertia = [inertia, inertia, inertia]
            joint = body.add_joint()
            joint.name = f"finger{i}_slide"
            joint.type = mujoco.mjtJoint.mjJNT_SLIDE
            joint.axis = [0.0, 0.0, 1.0]
            _set_coefficient(joint, "stiffness", self.stiffness)
            _set_coefficient(joint, "damping", self.damping)
            joint.range = [-self.travel, self.travel]
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            geom = body.add_geom()
            geom.name = f"finger{i}_tip"
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = [self.radius, 0.0, 0.0]
            geom.friction = list(self.friction)
            geom.condim = self.condim
            geom.contype = FINGER_CONTYPE
            geom.conaffinity = OBJECT_CONTYPE
            geom.density = 0.0
            geom.rgba = [0.2, 0.4, 0.9, 1.0]
            act = spec.add_actuator()
            act.name = f"finger{i}_push"
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.target = joint.name
            act.gainprm = [1.0] + [0.0] * 9
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    def bind(self, model: mujoco.MjModel) -> None:
        self._bodies = [model.body(f"finger{i}").id for i in range(self.count)]
        self._joints = [model.joint(f"finger{i}_slide").id for i in range(self.count)]
        self._actuators = [model.actuator(f"finger{i}_push").id for i in range(self.count)]
        self._geoms = [model.geom(f"finger{i}_tip").id for i in range(self.count)]

    @property
    def geoms(self) -> list[int]:
        """Geom ids of the finger tips (after :meth:`bind`)."""
        return list(self._geoms)

    def place(self, model: mujoco.MjModel, positions: ArrayLike, normals: ArrayLike) -> None:
        """Put finger ``i`` touching contact ``i`` (positions (N, 3) m, outward normals (N, 3)).

        The sphere's centre is ``p + (radius + clearance) n``; its slide axis is ``-n``.
        """
        p = np.asarray(positions, dtype=np.float64).reshape(self.count, 3)
        n = np.asarray(normals, dtype=np.float64).reshape(self.count, 3)
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        for i, b in enumerate(self._bodies):
            model.body_pos[b] = p[i] + (self.radius + self.clearance) * n[i]
            model.body_quat[b] = quat_z_to(-n[i])

    def set_forces(self, normal: ArrayLike) -> None:
        """Full-load pushing force of each finger along its slide, N (N,)."""
        self._forces = np.asarray(normal, dtype=np.float64).reshape(self.count).copy()

    def command(self, model: mujoco.MjModel, data: mujoco.MjData, ramp: float) -> None:
        data.ctrl[self._actuators] = ramp * self._forces

    def tip_contacts(self, model: Any, data: Any) -> NDArray[np.float64]:
        """Penetration depth (m, >= 0) of each finger-object contact now."""
        if data.ncon == 0:
            return np.zeros(0)
        con = data.contact
        geoms = np.asarray(self._geoms)
        mine = np.isin(con.geom1[: data.ncon], geoms) | np.isin(con.geom2[: data.ncon], geoms)
        return np.maximum(-np.asarray(con.dist[: data.ncon])[mine], 0.0)

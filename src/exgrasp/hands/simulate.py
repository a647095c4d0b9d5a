"""Simulated check of a hand grasp, with the protocol of the field's hand benchmarks.

Parameters (every one is a field of :class:`Protocol`):

* gravity off; the object is a free body of mass 0.1 kg (inertia from its mesh),
  friction 0.6 sliding, 0.02 m torsional, 1e-4 m rolling, ``condim = 4``;
  MuJoCo's default soft contacts, time step 2 ms;
* the wrist is fixed at the grasp's pose; every hand joint has a position
  actuator with gain ``kp`` (N m/rad, or N/m for slide joints) and damping
  from the hand file;
* phases: the joints start at the *pre-grasp* (every closing joint opened by
  ``open_by``), their targets ramp to the grasp over ``approach_s``; then the
  *squeeze*: targets ``squeeze_by`` past the grasp, in the closing direction
  of each joint, held for ``squeeze_s``;
* from the state after the squeeze, in turn for +x, -x, +y, -y, +z, -z: an
  external force of ``force_per_mass`` times the object's mass (10 m/s^2 x
  0.1 kg = 1 N) on the object's centre of mass for ``force_s``;
* success: in every direction the object moved less than ``max_shift`` (5 cm)
  and turned less than ``max_turn_deg`` (15 degrees) from its pose at the
  start of the simulation (the planned grasp).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .kinematics import closing_directions
from .model import Hand, import_mujoco
from .scene import Pose, build_scene, rest_self_pairs
from .upstream import ObjectMesh

DIRECTIONS = ("+x", "-x", "+y", "-y", "+z", "-z")


@dataclass(frozen=True)
class Protocol:
    """The simulation protocol; defaults as in the module docstring."""

    mass: float = 0.1
    friction: tuple[float, float, float] = (0.6, 0.02, 0.0001)
    kp: float = 3.0
    open_by: float = 0.25
    squeeze_by: float = 0.15
    approach_s: float = 0.3
    squeeze_s: float = 0.3
    force_per_mass: float = 10.0
    force_s: float = 1.0
    max_shift: float = 0.05
    max_turn_deg: float = 15.0
    timestep: float = 0.002


def _angle_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    dot = abs(float(np.dot(q0, q1)) / (np.linalg.norm(q0) * np.linalg.norm(q1)))
    return float(np.degrees(2.0 * np.arccos(min(1.0, dot))))


def simulate_grasp(hand: Hand, obj: ObjectMesh, wrist: Pose, joints: dict[str, float],
                   protocol: Protocol | None = None,
                   pieces: tuple[np.ndarray, ...] | None = None) -> dict[str, Any]:
    """Run the protocol on one hand grasp; returns the result as JSON-ready dict.

    ``success`` and, per direction, ``shift`` (m) and ``turn`` (degrees) of the
    worst moment of that direction, plus the shift and turn after the squeeze.
    ``pieces``: the object's convex pieces (default: decomposed here).
    """
    mujoco = import_mujoco()
    p = protocol or Protocol()
    scene = build_scene(hand, obj, wrist=wrist, object_free=True, object_mass=p.mass,
                        friction=p.friction, actuators={j.name: p.kp for j in hand.joints},
                        timestep=p.timestep, excludes=rest_self_pairs(hand), pieces=pieces)
    m, d = scene.model, scene.data
    q = scene.joint_vector(joints)
    d.qpos[scene.qadr] = q
    mujoco.mj_forward(m, d)
    direction = closing_directions(scene, obj.center_of_mass)
    lo, hi = hand.lower, hand.upper
    q_pre = np.clip(q - p.open_by * direction, lo, hi)
    q_squeeze = np.clip(q + p.squeeze_by * direction, lo, hi)
    oq = scene.object_qadr
    d.qpos[scene.qadr] = q_pre
    d.qvel[:] = 0
    mujoco.mj_forward(m, d)
    pos0 = d.qpos[oq : oq + 3].copy()
    quat0 = d.qpos[oq + 3 : oq + 7].copy()
    steps = int(round(p.approach_s / p.timestep))
    for i in range(steps):
        d.ctrl[:] = q_pre + (q - q_pre) * (i + 1) / steps
        mujoco.mj_step(m, d)
    d.ctrl[:] = q_squeeze
    for _ in range(int(round(p.squeeze_s / p.timestep))):
        mujoco.mj_step(m, d)
    start = (d.qpos.copy(), d.qvel.copy(), d.act.copy(), float(d.time))
    after = {"shift": float(np.linalg.norm(d.qpos[oq : oq + 3] - pos0)),
             "turn": _angle_deg(quat0, d.qpos[oq + 3 : oq + 7])}
    force = p.force_per_mass * p.mass
    results = {}
    ok = True
    axes = np.repeat(np.eye(3), 2, axis=0) * np.tile([1.0, -1.0], 3)[:, None]
    for name, axis in zip(DIRECTIONS, axes, strict=True):
        d.qpos[:], d.qvel[:], d.act[:] = start[0], start[1], start[2]
        d.time = start[3]
        d.ctrl[:] = q_squeeze
        d.xfrc_applied[:] = 0
        d.xfrc_applied[scene.object_body, :3] = force * axis
        shift = turn = 0.0
        for _ in range(int(round(p.force_s / p.timestep))):
            mujoco.mj_step(m, d)
            shift = max(shift, float(np.linalg.norm(d.qpos[oq : oq + 3] - pos0)))
            turn = max(turn, _angle_deg(quat0, d.qpos[oq + 3 : oq + 7]))
        held = shift < p.max_shift and turn < p.max_turn_deg
        ok &= held
        results[name] = {"shift": shift, "turn": turn, "held": bool(held)}
    d.xfrc_applied[:] = 0
    return {"success": bool(ok), "after_squeeze": after, "directions": results,
            "protocol": asdict(p)}

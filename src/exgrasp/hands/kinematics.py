"""Kinematic helpers on a :class:`~exgrasp.hands.scene.Scene`: Jacobians, subtrees, closing.

Closing (``close_fingers``) is kinematic, on MuJoCo's collision: joints step
toward closing, the contacts are read back after every step, and a joint stops
when a body downstream of it touches the object (or at its limit). A step that
would press a link deeper than ``PHYSICS.close_penetration``, or make two hand links
collide (beyond ``PHYSICS.self_penetration``, pairs touching at rest excluded), is
undone for the joints above them, which stop.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .model import import_mujoco
from .scene import Scene, read_contacts, self_contacts
from .upstream import PHYSICS

CLOSE_STEP = 0.004
"""Joint step of closing (rad, or m for slide joints)."""
CLOSE_ITERATIONS = 600


def point_jacobian(scene: Scene, point: NDArray[np.float64], body: int) -> NDArray[np.float64]:
    """Translational Jacobian (3, nv) of a point fixed to ``body`` (world coordinates)."""
    mujoco = import_mujoco()
    jacp = np.zeros((3, scene.model.nv))
    mujoco.mj_jac(scene.model, scene.data, jacp, None, np.asarray(point, dtype=np.float64), body)
    return jacp


def body_jacobians(scene: Scene, point: NDArray[np.float64], body: int
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Translational and rotational Jacobians (3, nv) each."""
    mujoco = import_mujoco()
    jacp = np.zeros((3, scene.model.nv))
    jacr = np.zeros((3, scene.model.nv))
    mujoco.mj_jac(scene.model, scene.data, jacp, jacr, np.asarray(point, dtype=np.float64), body)
    return jacp, jacr


def ancestors(scene: Scene, body: int) -> set[int]:
    """Bodies from ``body`` up to (not including) the world."""
    out = set()
    b = body
    while b > 0:
        out.add(b)
        b = int(scene.model.body_parentid[b])
    return out


def joint_body(scene: Scene) -> NDArray[np.int64]:
    """Body moved by each hand joint, shape (J,)."""
    m = scene.model
    mujoco = import_mujoco()
    return np.array([m.jnt_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)]
                     for j in scene.hand.joints], dtype=np.int64)


def leaf_bodies(scene: Scene) -> list[int]:
    """Hand bodies with colliding geoms and no child with colliding geoms."""
    m = scene.model
    hand_bodies = {int(m.geom_bodyid[g]) for g in np.flatnonzero(scene.is_hand)}
    parents = {int(m.body_parentid[b]) for b in hand_bodies}
    return sorted(b for b in hand_bodies if b not in parents)


def tip_point(scene: Scene, body: int) -> NDArray[np.float64]:
    """A point of a leaf body that stands for its tip: the centre of its colliding geoms (world)."""
    m = scene.model
    ids = np.arange(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body])
    ids = ids[scene.is_hand[ids]]
    return scene.data.geom_xpos[ids].mean(axis=0) if len(ids) else scene.data.xpos[body].copy()


def closing_directions(scene: Scene, center: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per hand joint, +1/-1 for the direction that moves its fingertips toward ``center``, or 0.

    A joint whose tips move mostly sideways (|cos| < 0.25 to the direction to
    ``center``, e.g. abduction) gets 0. Needs a forward pass.
    """
    mujoco = import_mujoco()
    mujoco.mj_kinematics(scene.model, scene.data)
    jb = joint_body(scene)
    leaves = leaf_bodies(scene)
    out = np.zeros(len(jb))
    for k, b in enumerate(jb):
        tips = [t for t in leaves if b in ancestors(scene, t)]
        votes = []
        for t in tips:
            x = tip_point(scene, t)
            jac = point_jacobian(scene, x, t)[:, scene.dadr[k]]
            to = np.asarray(center) - x
            nj, nt = np.linalg.norm(jac), np.linalg.norm(to)
            if nj > 0 and nt > 0:
                votes.append(float(jac @ to) / (nj * nt))
        if votes:
            v = float(np.mean(votes))
            out[k] = np.sign(v) if abs(v) >= 0.25 else 0.0
    return out


def close_fingers(scene: Scene, center: NDArray[np.float64], *,
                  step: float = CLOSE_STEP, iterations: int = CLOSE_ITERATIONS) -> dict[str, float]:
    """Close the hand's joints until its links touch the object; returns the joint values.

    Writes ``scene.data``; the wrist is not moved.
    """
    mujoco = import_mujoco()
    m, d = scene.model, scene.data
    jb = joint_body(scene)
    lo, hi = scene.hand.lower, scene.hand.upper
    direction = closing_directions(scene, center)
    moving = direction != 0
    for _ in range(iterations):
        if not moving.any():
            break
        before = d.qpos[scene.qadr].copy()
        q = np.clip(before + step * direction * moving, lo, hi)
        moving &= np.abs(q - before) > 0
        d.qpos[scene.qadr] = q
        mujoco.mj_forward(m, d)
        contacts, _ = read_contacts(scene)
        stop = np.zeros(len(jb), dtype=bool)
        undo = np.zeros(len(jb), dtype=bool)
        for _link, dist, g in zip(contacts.links, contacts.distances, contacts.geoms, strict=True):
            if dist > PHYSICS.touch:
                continue
            up = ancestors(scene, int(m.geom_bodyid[g]))
            hit = np.array([b in up for b in jb])
            stop |= hit
            if dist < -PHYSICS.close_penetration:
                undo |= hit
        for b1, b2, _, _, _ in self_contacts(scene, PHYSICS.self_penetration):
            hit = np.array([b in ancestors(scene, b1) | ancestors(scene, b2) for b in jb])
            undo |= hit & moving
            stop |= hit
        if undo.any():
            d.qpos[scene.qadr[undo]] = before[undo]
            mujoco.mj_forward(m, d)
        moving &= ~stop
    return scene.joints()


def approach_until_touch(scene: Scene, direction: NDArray[np.float64], *, step: float = 5e-4,
                         limit: float = 0.2) -> bool:
    """Move the free wrist along ``direction`` (unit, object frame) until the hand touches.

    Stops at the last position before a penetration deeper than
    ``PHYSICS.close_penetration``; returns whether it touched within ``limit`` metres.
    """
    mujoco = import_mujoco()
    m, d = scene.model, scene.data
    a = scene.wrist_qadr
    if a is None:
        raise ValueError("approach_until_touch needs a scene with a free wrist")
    u = np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction)
    moved = 0.0
    while moved < limit:
        d.qpos[a : a + 3] += step * u
        moved += step
        mujoco.mj_forward(m, d)
        contacts, _ = read_contacts(scene)
        if len(contacts) and contacts.distances.min() <= PHYSICS.touch:
            if contacts.distances.min() < -PHYSICS.close_penetration:
                d.qpos[a : a + 3] -= step * u
                mujoco.mj_forward(m, d)
            return True
    return False

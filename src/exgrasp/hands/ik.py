"""Inverse kinematics on MuJoCo Jacobians: damped least squares, written here.

Unknowns: the wrist (the free joint of the root body, 6 DoF) and the hand's
joints. Residuals, stacked into one least-squares problem per iteration:

* per contact target ``k``: the link point ``a_k`` (fixed to its body) at the
  target point pushed :data:`TARGET_DEPTH` into the object,
  ``x_k(q) - (t_k - depth n_k)`` (3 rows, metres; the part along the surface
  weighted by :data:`TANGENT_WEIGHT`), and the link's surface
  normal ``u_k`` turned against the object's outward normal,
  ``w_n (R_k(q) u_k + n_k)`` (3 rows, ``w_n`` = :data:`NORMAL_WEIGHT` metres
  per unit of normal error);
* per penetrating hand-object contact deeper than :data:`TARGET_DEPTH` + 0.2 mm
  (read from MuJoCo's collision every iteration): its distance, along the
  contact normal (1 row, weighted by :data:`PENETRATION_WEIGHT`); likewise per
  colliding pair of hand links, their relative motion along the contact normal,
  aiming at ``PHYSICS.self_clearance`` apart;
* per target link whose deepest actual contact (within the detection margin) is
  shallower than :data:`TARGET_DEPTH`: that contact's distance, pulled to
  ``-TARGET_DEPTH`` (1 row, weighted by :data:`TOUCH_WEIGHT`): the target row aims one
  point of the link, this row its actual nearest point (without it, most Allegro tries
  on the mug ended with a labelled link 0.1-0.8 mm short of touching);
* posture: ``w_p (q_j - q_ref_j)`` for every hand joint (keeps the joints that
  no target constrains where the example had them).

Step ``dq = -(J^T J + lambda I)^{-1} J^T r``, clipped to :data:`MAX_STEP`,
applied with ``mj_integratePos``; joints are clipped into their limits after
every step. Why not ``mink``: see ``docs/hands.md`` (it solves a QP per step
through ``qpsolvers``; our problem is a few tens of rows and needs contact
rows from MuJoCo's collision, which a plain normal-equations solve handles
in microseconds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import import_mujoco
from .scene import Scene
from .upstream import PHYSICS

TARGET_DEPTH = 3e-4
"""How far (m) a link point is aimed inside the object, so that it touches."""
NORMAL_WEIGHT = 0.005
"""Metres of position error worth one unit of normal error."""
POSTURE_WEIGHT = 0.001
"""Metres of position error worth one radian away from the reference posture."""
DAMPING = 1e-5
"""lambda of the damped least squares (m^2)."""
MAX_STEP = 0.1
"""Largest step norm per iteration (rad or m)."""
PENETRATION_WEIGHT = 3.0
"""Weight of a penetration row against a target's depth row."""
TOUCH_WEIGHT = 1.0
"""Weight of the row that pulls a target link's nearest contact onto the surface
(:func:`contact_rows`); 0 leaves it out."""
TANGENT_WEIGHT = 0.1
"""Weight of the error along the surface against the error along the normal: a link
may touch anywhere near its target (the certificate decides whether that is inside
its region), but it must touch."""


@dataclass(frozen=True)
class Target:
    """Put the point ``local_point`` of ``body`` on ``point`` with the link normal against ``normal``.

    ``local_point``, ``local_normal`` (unit, pointing out of the link toward
    the object) are in the body's frame; ``point`` and the outward object
    ``normal`` in the object frame.
    """

    body: int
    local_point: NDArray[np.float64]
    local_normal: NDArray[np.float64]
    point: NDArray[np.float64]
    normal: NDArray[np.float64]


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`: largest depth error and slide (m), normal error (rad), iterations."""

    reached: bool
    depth_error: float
    slide: float
    normal_error: float
    iterations: int


def position_pass(m: object, d: object) -> None:
    """What the IK reads of ``d``: kinematics, centres of mass (for ``mj_jac``) and
    collision (``d.contact``); a third of ``mj_forward``'s time."""
    mujoco = import_mujoco()
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_collision(m, d)


def target_errors(scene: Scene, targets: list[Target]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per target, now: depth error (m, along the normal, from the aimed depth), slide (m,
    along the surface) and normal angle (rad)."""
    d = scene.data
    depth, slide, ang = [], [], []
    for t in targets:
        rot = d.xmat[t.body].reshape(3, 3)
        x = d.xpos[t.body] + rot @ t.local_point
        e = x - (t.point - TARGET_DEPTH * t.normal)
        along = float(e @ t.normal)
        depth.append(abs(along))
        slide.append(float(np.linalg.norm(e - along * t.normal)))
        c = float(np.clip(-(rot @ t.local_normal) @ t.normal, -1.0, 1.0))
        ang.append(float(np.arccos(c)))
    return np.array(depth), np.array(slide), np.array(ang)


def penetration_depth(scene: Scene) -> float:
    """Deepest hand-object penetration (m, ``>= 0``) of the current collision (``d.contact``)."""
    d = scene.data
    if not d.ncon:
        return 0.0
    dist = np.asarray(d.contact.dist, dtype=np.float64).reshape(-1)
    g = np.asarray(d.contact.geom, dtype=np.int64).reshape(-1, 2)
    ho = ((scene.is_object[g[:, 0]] & scene.is_hand[g[:, 1]])
          | (scene.is_object[g[:, 1]] & scene.is_hand[g[:, 0]]))
    return max(0.0, -float(dist[ho].min())) if ho.any() else 0.0


def contact_rows(scene: Scene, touch_bodies: NDArray[np.int64] | None = None,
                 penetration_weight: float = PENETRATION_WEIGHT
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The penetration rows of the current collision (``d.contact``), shapes (P, nv) and (P,).

    One row per hand-object contact deeper than :data:`TARGET_DEPTH` + 0.2 mm (the hand
    point's motion along the object's outward normal, residual ``dist + TARGET_DEPTH``)
    and per hand-hand contact with ``dist < 0`` (the relative motion of the two bodies
    along the contact normal, residual ``dist - PHYSICS.self_clearance``), each weighted by
    ``penetration_weight`` (default :data:`PENETRATION_WEIGHT`). Reads MuJoCo's contact arrays
    once (what
    :func:`~exgrasp.hands.scene.read_contacts` and ``self_contacts`` give, without their
    per-contact Python objects).

    ``touch_bodies``: bodies that must touch (the targets' links). For each whose deepest
    hand-object contact (MuJoCo reports those within the detection margin) is shallower
    than :data:`TARGET_DEPTH`, that contact gives one more row, the same as a
    penetration row with weight :data:`TOUCH_WEIGHT`: the link's actual nearest point
    is pulled onto the surface, where the target row only aims one point of it.
    """
    m, d = scene.model, scene.data
    mj_jac = import_mujoco().mj_jac
    con = d.contact
    dist = np.asarray(con.dist, dtype=np.float64).reshape(-1)
    g = np.asarray(con.geom, dtype=np.int64).reshape(-1, 2)
    o1, o2 = scene.is_object[g[:, 0]], scene.is_object[g[:, 1]]
    h1, h2 = scene.is_hand[g[:, 0]], scene.is_hand[g[:, 1]]
    hand_object = (o1 & h2) | (o2 & h1)
    deep = hand_object & (dist < -(TARGET_DEPTH + PHYSICS.ik_deep))
    clash = h1 & h2 & (dist < 0.0)
    weight = np.where(deep, penetration_weight, 0.0)
    if touch_bodies is not None and len(touch_bodies):
        owner = m.geom_bodyid[np.where(o1, g[:, 1], g[:, 0])]
        for b in touch_bodies:
            mine = np.flatnonzero(hand_object & (owner == b))
            if len(mine):
                k = mine[np.argmin(dist[mine])]
                if dist[k] > -TARGET_DEPTH:
                    deep[k] = True
                    weight[k] = TOUCH_WEIGHT
    weight[clash] = penetration_weight
    sel = np.flatnonzero(deep | clash)
    if not len(sel):
        return np.zeros((0, m.nv)), np.zeros(0)
    pos = np.asarray(con.pos, dtype=np.float64).reshape(-1, 3)[sel]
    normal = np.asarray(con.frame, dtype=np.float64).reshape(-1, 9)[sel, :3]  # geom1 -> geom2
    gs, ds, deep_s = g[sel], dist[sel], deep[sel]
    o1s = o1[sel]
    out = np.where(o1s[:, None], normal, -normal)  # outward from the object (deep rows)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    # deep rows: the hand point (on the hand's surface) along ``out``, on the hand geom's body;
    # clash rows: the two bodies' relative motion along MuJoCo's normal, at ``pos``
    point = np.where(deep_s[:, None], pos + out * (ds / 2.0)[:, None], pos)
    body = m.geom_bodyid[np.where(deep_s, np.where(o1s, gs[:, 1], gs[:, 0]), gs[:, 1])].tolist()
    other = m.geom_bodyid[gs[:, 0]].tolist()
    res = np.where(deep_s, ds + TARGET_DEPTH, ds - PHYSICS.self_clearance)
    jac = np.empty((len(sel), m.nv))
    jp = np.empty((3, m.nv))
    jq = np.empty((3, m.nv))
    for r, is_deep in enumerate(deep_s.tolist()):
        mj_jac(m, d, jp, None, point[r], body[r])
        if is_deep:
            jac[r] = out[r] @ jp
        else:
            mj_jac(m, d, jq, None, point[r], other[r])
            jac[r] = normal[r] @ (jp - jq)
    w = weight[sel]
    return w[:, None] * jac, w * res


def solve_ik(scene: Scene, targets: list[Target], q_ref: NDArray[np.float64], *,
             iterations: int = 40, avoid_penetration: bool = True,
             tangent_weight: float | None = None,
             penetration_weight: float = PENETRATION_WEIGHT,
             stop_depth: float | None = None) -> IKResult:
    """Move wrist and joints of ``scene.data`` so the targets are met (see the module docstring).

    Starts from the configuration in ``scene.data.qpos``; leaves ``scene.data`` after
    ``mj_kinematics`` of the final one (call :func:`position_pass` or ``mj_forward`` for its
    collision). ``tangent_weight``: the weight of
    the error along the surface (default :data:`TANGENT_WEIGHT`); ``penetration_weight``: the
    weight of the penetration and self-collision rows (:func:`contact_rows`). ``stop_depth``:
    stop, without a further step, at the first configuration (from the second on) whose
    deepest hand-object penetration (:func:`penetration_depth`) is at most this (m): the
    Gauss-Newton steps may alternate between a penetration row on and off (deeper, then
    shallower than its threshold), and this keeps a shallow one.
    """
    mujoco = import_mujoco()
    m, d = scene.model, scene.data
    nv = m.nv
    lo, hi = scene.hand.lower, scene.hand.upper
    dadr = scene.dadr
    eye = np.eye(nv)
    if targets:
        bodies = [t.body for t in targets]
        local_p = np.array([t.local_point for t in targets])
        local_n = np.array([t.local_normal for t in targets])
        aim = np.array([t.point - TARGET_DEPTH * t.normal for t in targets])
        nrm = np.array([t.normal for t in targets])
        proj = np.einsum("ki,kj->kij", nrm, nrm)
        tw = TANGENT_WEIGHT if tangent_weight is None else tangent_weight
        weight = proj + tw * (np.eye(3) - proj)  # (T, 3, 3)
    post = np.zeros((len(dadr), nv))
    post[np.arange(len(dadr)), dadr] = POSTURE_WEIGHT
    jacp = np.zeros((len(targets), 3, nv))
    jacr = np.zeros((len(targets), 3, nv))
    touch = np.unique([t.body for t in targets]).astype(np.int64) if TOUCH_WEIGHT > 0 else None
    done = 0
    for it in range(1, iterations + 1):
        done = it
        position_pass(m, d)
        if stop_depth is not None and it > 1 and penetration_depth(scene) <= stop_depth:
            done = it - 1
            break
        rows, res = [], []
        if targets:
            rot = d.xmat[bodies].reshape(-1, 3, 3)
            x = d.xpos[bodies] + np.einsum("kij,kj->ki", rot, local_p)
            for k, b in enumerate(bodies):
                mujoco.mj_jac(m, d, jacp[k], jacr[k], x[k], b)
            rows.append(np.einsum("kij,kjv->kiv", weight, jacp).reshape(-1, nv))
            res.append(np.einsum("kij,kj->ki", weight, x - aim).reshape(-1))
            u = np.einsum("kij,kj->ki", rot, local_n)
            # skew(u) @ jr: u x (every column of jr), for all targets at once
            ux, uy, uz = u[:, 0, None], u[:, 1, None], u[:, 2, None]
            jx, jy, jz = jacr[:, 0], jacr[:, 1], jacr[:, 2]
            cross = np.stack([uy * jz - uz * jy, uz * jx - ux * jz, ux * jy - uy * jx], axis=1)
            rows.append((-NORMAL_WEIGHT * cross).reshape(-1, nv))
            res.append((NORMAL_WEIGHT * (u + nrm)).reshape(-1))
        if avoid_penetration and d.ncon:
            jac_rows, res_rows = contact_rows(scene, touch, penetration_weight)
            if len(res_rows):
                rows.append(jac_rows)
                res.append(res_rows)
        rows.append(post)
        res.append(POSTURE_WEIGHT * (d.qpos[scene.qadr] - q_ref))
        jac = np.vstack(rows)
        r = np.concatenate(res)
        dq = -np.linalg.solve(jac.T @ jac + DAMPING * eye, jac.T @ r)
        norm = float(np.linalg.norm(dq))
        if norm > MAX_STEP:
            dq *= MAX_STEP / norm
        mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
        d.qpos[scene.qadr] = np.clip(d.qpos[scene.qadr], lo, hi)
        if norm < PHYSICS.ik_step:
            break
    mujoco.mj_kinematics(m, d)  # what target_errors reads (no full mj_forward: 1 ms for Allegro)
    depth, slide, ang = target_errors(scene, targets)
    de = float(depth.max()) if len(depth) else 0.0
    se = float(slide.max()) if len(slide) else 0.0
    ne = float(ang.max()) if len(ang) else 0.0
    return IKResult(de <= PHYSICS.ik_depth, de, se, ne, done)

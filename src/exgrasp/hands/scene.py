"""A hand and an object in one MuJoCo model, and the contacts read back from it.

Frames: the object sits at the origin of the world, so world coordinates are
the object frame (of ``regions.json``, or of the mesh for ``hand example``).
The hand's root body is either free (a free joint: the wrist is 6 more
degrees of freedom, for inverse kinematics) or fixed at a given wrist pose
(for simulation).

The object is added by :func:`exgrasp.sim.scene.add_object` (issue 12): its
collision geoms are convex pieces (the mesh itself when convex, CoACD pieces,
cached, otherwise; the convex hull, with a warning, when CoACD is missing), so
the contacts read back are those of the pieces. Contact parameters of the
object geoms win over the hand's (``priority``): friction ``(sliding,
torsional, rolling)`` and ``condim = 4``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .model import Hand, import_mujoco
from .upstream import ObjectMesh, sim_scene

OBJECT_NAME = "exgrasp_object"
MIN_JOINT_DAMPING = 0.1
"""Least joint damping (N m s/rad) of an actuated hand (simulation)."""
MIN_JOINT_ARMATURE = 0.002
"""Least joint armature (kg m^2) of an actuated hand: light URDF links (grams, inertia
from geometry) under position servos are unstable at a 2 ms step without it."""
WRIST_JOINT = "exgrasp_wrist"


@dataclass(frozen=True)
class Pose:
    """A rigid pose: ``position`` (3,) in length units, unit ``quaternion`` (4,) ``[w, x, y, z]``."""

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]

    def to_dict(self) -> dict[str, list[float]]:
        return {"position": list(self.position), "quaternion": list(self.quaternion)}


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled hand + object model with index tables.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        ``data`` is the one working state; functions here overwrite it.
    hand : Hand
    qadr, dadr : ndarray of int, shape (J,)
        qpos and dof addresses of the hand joints, in ``hand.joints`` order.
    wrist_qadr, wrist_dadr : int or None
        Addresses of the wrist free joint (None when the wrist is fixed).
    object_qadr : int or None
        qpos address of the object's free joint (None when it is static).
    object_body : int
    is_object : ndarray of bool, shape (ngeom,)
    is_hand : ndarray of bool, shape (ngeom,)
        Colliding geoms of the hand.
    geom_link : tuple of str
        Body name of every geom.
    """

    model: Any
    data: Any
    hand: Hand
    qadr: NDArray[np.int64]
    dadr: NDArray[np.int64]
    wrist_qadr: int | None
    wrist_dadr: int | None
    object_qadr: int | None
    object_body: int
    root_body: int
    is_object: NDArray[np.bool_]
    is_hand: NDArray[np.bool_]
    geom_link: tuple[str, ...]

    def joint_vector(self, joints: dict[str, float]) -> NDArray[np.float64]:
        """Joint values in ``hand.joints`` order from a name map (missing ones: 0 clipped to range)."""
        return np.array([np.clip(joints.get(j.name, 0.0), *j.range) for j in self.hand.joints])

    def set_configuration(self, wrist: Pose | None, q: NDArray[np.float64]) -> None:
        """Write wrist pose (if free) and joint values into ``data.qpos`` (forward not run)."""
        if wrist is not None and self.wrist_qadr is not None:
            a = self.wrist_qadr
            self.data.qpos[a : a + 3] = wrist.position
            self.data.qpos[a + 3 : a + 7] = wrist.quaternion
        self.data.qpos[self.qadr] = q

    def wrist(self) -> Pose:
        """Pose of the hand's root body in the object frame (after a forward pass)."""
        b = self.root_body
        return Pose(tuple(float(v) for v in self.data.xpos[b]),
                    tuple(float(v) for v in self.data.xquat[b]))

    def joints(self) -> dict[str, float]:
        return {j.name: float(self.data.qpos[a]) for j, a in zip(self.hand.joints, self.qadr, strict=True)}


def build_scene(
    hand: Hand,
    obj: ObjectMesh,
    *,
    wrist: Pose | None = None,
    object_free: bool = False,
    object_mass: float = 0.1,
    friction: tuple[float, float, float] = (0.6, 0.02, 0.0001),
    margin: float = 0.0,
    excludes: tuple[tuple[str, str], ...] = (),
    actuators: dict[str, float] | None = None,
    timestep: float = 0.002,
    pieces: tuple[NDArray[np.float64], ...] | None = None,
) -> Scene:
    """Compile hand and object together.

    Parameters
    ----------
    wrist : Pose or None
        None: the wrist is free (a free joint on the root body). Otherwise the
        root body is fixed at this pose in the object frame.
    object_free : bool
        Give the object a free joint (simulation) with mass ``object_mass`` (kg).
    friction : (3,) float
        Sliding, torsional (m), rolling (m) friction of the object geom.
    margin : float
        Contact detection margin of the hand geoms (m): contacts up to this gap
        are reported (for reading near contacts; never stepped with).
    excludes : tuple of (str, str)
        Body pairs never checked for self-collision.
    actuators : dict or None
        Joint name -> position gain ``kp`` (N m/rad): adds one position
        actuator per named joint, with the joint's range as control range;
        every joint then gets at least :data:`MIN_JOINT_DAMPING` and
        :data:`MIN_JOINT_ARMATURE`.
    pieces : tuple of (k, 3) arrays or None
        Convex pieces of the object (default: :func:`exgrasp.sim.scene.convex_pieces`).
    """

    mujoco = import_mujoco()
    spec = hand.spec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.timestep = timestep
    root = spec.body(hand.root)
    if wrist is None:
        root.add_freejoint(name=WRIST_JOINT)
    else:
        root.pos = list(wrist.position)
        root.quat = list(wrist.quaternion)
    hand_geoms = [g for g in spec.geoms if g.contype or g.conaffinity]
    for g in hand_geoms:
        g.margin = margin
        g.gap = margin
    for a, b in excludes:
        spec.add_exclude(bodyname1=a, bodyname2=b)
    info = sim_scene().add_object(spec, obj, mass=object_mass, friction=tuple(friction), pieces=pieces,
                      name=OBJECT_NAME, free=object_free, condim=4)
    for name in info.geoms:
        spec.geom(name).priority = 1
    if actuators:
        for joint in spec.joints:  # URDF joints have neither: position servos need both
            if np.ndim(joint.damping):  # mujoco >= 4: an array whose first entry is linear
                damping = np.array(joint.damping, dtype=np.float64)
                damping[0] = max(damping[0], MIN_JOINT_DAMPING)
                joint.damping = damping
            else:
                joint.damping = max(float(joint.damping), MIN_JOINT_DAMPING)
            joint.armature = max(float(joint.armature), MIN_JOINT_ARMATURE)
        for j in hand.joints:
            if j.name in actuators:
                spec.add_actuator(name=f"act_{j.name}", target=j.name,
                                  trntype=mujoco.mjtTrn.mjTRN_JOINT,
                                  gaintype=mujoco.mjtGain.mjGAIN_FIXED,
                                  biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                                  gainprm=[actuators[j.name]] + [0.0] * 9,
                                  biasprm=[0.0, -actuators[j.name], 0.0] + [0.0] * 7,
                                  ctrllimited=1, ctrlrange=list(j.range))
    model = spec.compile()
    data = mujoco.MjData(model)
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name) for j in hand.joints]
    qadr = np.array([model.jnt_qposadr[i] for i in jid], dtype=np.int64)
    dadr = np.array([model.jnt_dofadr[i] for i in jid], dtype=np.int64)
    wq = wd = oq = None
    if wrist is None:
        w = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, WRIST_JOINT)
        wq, wd = int(model.jnt_qposadr[w]), int(model.jnt_dofadr[w])
    if object_free:
        obody_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_NAME)
        oq = int(model.jnt_qposadr[model.body_jntadr[obody_id]])
    obody = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_NAME)
    rbody = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.root)
    is_object = model.geom_bodyid == obody
    colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    is_hand = colliding & ~is_object & (model.geom_bodyid != 0)
    links = tuple(model.body(int(b)).name for b in model.geom_bodyid)
    if wrist is None:
        data.qpos[wq : wq + 7] = [0, 0, 0, 1, 0, 0, 0]
    data.qpos[qadr] = [np.clip(0.0, *j.range) for j in hand.joints]
    return Scene(model, data, hand, qadr, dadr, wq, wd, oq, obody, rbody, is_object, is_hand,
                 links)


@dataclass(frozen=True)
class Contacts:
    """Hand-object contacts read back from MuJoCo, one row each.

    Attributes
    ----------
    links : tuple of str
        The hand link (body) of each contact.
    points : ndarray, shape (C, 3)
        Contact point on the object's surface (object frame, length units).
    normals : ndarray, shape (C, 3)
        Outward unit normal of the object there (from MuJoCo's contact frame).
    distances : ndarray, shape (C,)
        Signed distance (negative: penetration).
    hand_points : ndarray, shape (C, 3)
        The matching point on the hand's surface.
    geoms : ndarray of int, shape (C,)
        The hand geom of each contact.
    """

    links: tuple[str, ...]
    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    distances: NDArray[np.float64]
    hand_points: NDArray[np.float64]
    geoms: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.links)

    def select(self, keep: NDArray[np.bool_]) -> Contacts:
        idx = np.flatnonzero(keep)
        return Contacts(tuple(self.links[i] for i in idx), self.points[idx], self.normals[idx],
                        self.distances[idx], self.hand_points[idx], self.geoms[idx])


def read_contacts(scene: Scene) -> tuple[Contacts, float]:
    """Hand-object contacts of the current state, and the deepest hand-hand penetration.

    ``mj_forward`` (or a step) must have run. MuJoCo's contact normal points
    from ``geom1`` to ``geom2`` and its position is midway between the two
    surfaces; the object's surface point is ``pos - n_out * dist / 2``.

    Returns
    -------
    contacts : Contacts
    self_penetration : float
        ``max(0, -min dist)`` over contacts between two hand geoms (m).
    """
    d = scene.data
    empty = Contacts((), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)),
                     np.zeros(0, dtype=np.int64))
    if d.ncon == 0:
        return empty, 0.0
    con = d.contact
    g = np.asarray(con.geom, dtype=np.int64).reshape(-1, 2)
    dist = np.asarray(con.dist, dtype=np.float64).reshape(-1)
    pos = np.asarray(con.pos, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(con.frame, dtype=np.float64).reshape(-1, 9)[:, :3]
    o1, o2 = scene.is_object[g[:, 0]], scene.is_object[g[:, 1]]
    h1, h2 = scene.is_hand[g[:, 0]], scene.is_hand[g[:, 1]]
    both = h1 & h2
    self_pen = max(0.0, -float(dist[both].min())) if both.any() else 0.0
    first = o1 & h2  # normal from the object (geom1) to the hand: outward already
    keep = first | (o2 & h1)
    if not keep.any():
        return empty, self_pen
    out = np.where(first[:, None], n, -n)[keep]
    out /= np.linalg.norm(out, axis=1)[:, None]
    hg = np.where(first, g[:, 1], g[:, 0])[keep]
    dk = dist[keep]
    p = pos[keep] - out * (dk / 2.0)[:, None]
    links = tuple(scene.geom_link[int(k)] for k in hg)
    return Contacts(links, p, out, dk, p + out * dk[:, None], hg), self_pen


def self_contacts(scene: Scene, deeper_than: float = 0.0
                  ) -> list[tuple[int, int, NDArray[np.float64], NDArray[np.float64], float]]:
    """Hand-hand contacts with ``dist < -deeper_than``: (body1, body2, pos, normal 1->2, dist)."""
    d, m = scene.data, scene.model
    if d.ncon == 0:
        return []
    con = d.contact
    g = np.asarray(con.geom, dtype=np.int64).reshape(-1, 2)
    dist = np.asarray(con.dist, dtype=np.float64).reshape(-1)
    sel = np.flatnonzero(scene.is_hand[g[:, 0]] & scene.is_hand[g[:, 1]] & (dist < -deeper_than))
    if not len(sel):
        return []
    pos = np.asarray(con.pos, dtype=np.float64).reshape(-1, 3)
    frame = np.asarray(con.frame, dtype=np.float64).reshape(-1, 9)
    return [(int(m.geom_bodyid[g[i, 0]]), int(m.geom_bodyid[g[i, 1]]), pos[i].copy(),
             frame[i, :3].copy(), float(dist[i])) for i in sel]


def rest_self_pairs(hand: Hand) -> tuple[tuple[str, str], ...]:
    """Hand body pairs that touch at the rest posture (every joint at 0, clipped to its range).

    Such contacts are structural (a knuckle seated in the palm) and are excluded
    from the self-collision test; every other hand-hand penetration is a
    self-collision.
    """
    mujoco = import_mujoco()
    spec = hand.spec()
    model = spec.compile()
    data = mujoco.MjData(model)
    for j in hand.joints:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        data.qpos[model.jnt_qposadr[jid]] = np.clip(0.0, *j.range)
    mujoco.mj_forward(model, data)
    pairs = set()
    for i in range(data.ncon):
        c = data.contact[i]
        if c.dist < 0:
            a = model.body(int(model.geom_bodyid[c.geom1])).name
            b = model.body(int(model.geom_bodyid[c.geom2])).name
            pairs.add(tuple(sorted((a, b))))
    return tuple(sorted(pairs))

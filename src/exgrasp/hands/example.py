"""An example grasp from a hand: pose (or close) the hand on an object, read the contacts.

``hand_example`` places the hand (a pose file, or the default pre-grasp),
optionally closes it (``close=True``: the wrist moves toward the object until
the hand touches, then the fingers close until their links touch, see
:mod:`exgrasp.hands.kinematics`), and reads the contacts back from MuJoCo.

Several MuJoCo contacts of one link (up to four per geom pair) that lie within
:data:`MERGE_RADIUS` of each other are merged by keeping the deepest one, so
every contact of the example is one that MuJoCo reported. Contacts of different
links are never merged: each keeps its ``link``.

Default pre-grasp: the approach axis is the object's shortest bounding-box
axis (about its centre of mass), the palm faces the centre of mass from the
``+`` side of that axis with the hand's palm :data:`PREGRASP_STANDOFF` metres
beyond the bounding box, the fingers point along the middle axis, all joints
at rest (0 clipped into range). :func:`pregrasp_pose` gives the other sides and
wrist rolls; ``hand example --close`` without a pose tries 24 of them and keeps
the best (:mod:`exgrasp.hands.pregrasp`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ExgraspWarning, InputError
from .kinematics import approach_until_touch, close_fingers, leaf_bodies, tip_point
from .model import Hand, hand_size, import_mujoco
from .pose import matrix_to_quat
from .scene import Contacts, Pose, Scene, build_scene, read_contacts, rest_self_pairs
from .upstream import PHYSICS, ContactModel, Grasp, ObjectMesh

MERGE_RADIUS = 0.005
"""Contacts of one link closer than this (m) are merged (the deepest is kept)."""
PREGRASP_STANDOFF = 0.02
"""Gap (m) between the default pre-grasp's palm and the object's bounding box."""
SCALE_RANGE = (0.2, 5.0)
"""Object size over hand size outside this range gets a scale warning."""


@dataclass(frozen=True)
class HandExample:
    """An example made by a hand: the grasp (with links and posture) and what was measured."""

    grasp: Grasp
    wrist: Pose
    joints: dict[str, float]
    contacts: Contacts
    penetration: float
    self_penetration: float


def hand_frame(scene: Scene) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Palm normal, finger direction (unit, root frame) and hand size (m), from forward kinematics.

    The finger direction is the mean fingertip position at rest; the palm normal
    is the mean motion of the fingertips from rest to closed (each joint to the
    end of its range farther from 0; joints with a symmetric range are left at
    0), made orthogonal to the finger direction. The size is the largest distance of
    a fingertip from the root at rest.
    """
    mujoco = import_mujoco()
    m, d = scene.model, scene.data
    d.qpos[:] = m.qpos0
    if scene.wrist_qadr is not None:
        d.qpos[scene.wrist_qadr : scene.wrist_qadr + 7] = [0, 0, 0, 1, 0, 0, 0]
    rest = np.array([np.clip(0.0, *j.range) for j in scene.hand.joints])
    closed = rest.copy()
    for k, j in enumerate(scene.hand.joints):
        lo, hi = j.range
        if abs(abs(hi) - abs(lo)) > 0.2 * max(abs(hi), abs(lo)):
            closed[k] = hi if abs(hi) > abs(lo) else lo
    leaves = leaf_bodies(scene)

    def tips(q: NDArray[np.float64]) -> NDArray[np.float64]:
        d.qpos[scene.qadr] = q
        mujoco.mj_kinematics(m, d)
        root = d.xpos[scene.root_body].copy()
        rot = d.xmat[scene.root_body].reshape(3, 3)
        return (np.array([tip_point(scene, b) for b in leaves]) - root) @ rot

    x0, x1 = tips(rest), tips(closed)
    finger = x0.mean(axis=0)
    finger /= np.linalg.norm(finger)
    normal = (x1 - x0).mean(axis=0)
    normal -= finger * (normal @ finger)
    normal /= np.linalg.norm(normal)
    size = float(np.linalg.norm(x0, axis=1).max())
    d.qpos[scene.qadr] = rest
    return normal, finger, size


def scale_warning(obj: ObjectMesh, hand_size: float, source: str) -> str | None:
    """A warning text when the object is far smaller or larger than the hand, else None."""
    extent = obj.bounds[1] - obj.bounds[0]
    size = float(np.linalg.norm(extent)) / 2.0
    ratio = size / hand_size if hand_size > 0 else float("inf")
    if SCALE_RANGE[0] <= ratio <= SCALE_RANGE[1]:
        return None
    return (f"{source}: object size {size:.4g} (half its bounding-box diagonal) is {ratio:.3g} times "
            f"the hand's {hand_size:.4g} m: is the object in metres? (hands are metric; "
            f"results of a mismatched scale are meaningless)")


AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Approach sides of a pre-grasp: ``"+x"`` puts the hand on the object's ``+x`` side, palm toward ``-x``."""


def shortest_axis(obj: ObjectMesh) -> str:
    """``"+"`` and the object's shortest bounding-box axis about its centre of mass (the default side)."""
    com = obj.center_of_mass
    lo, hi = obj.bounds
    half = np.maximum(hi - com, com - lo)
    return "+" + "xyz"[int(np.argsort(half, kind="stable")[0])]


def pregrasp_pose(scene: Scene, obj: ObjectMesh, axis: str, roll: float = 0.0,
                  standoff: float = PREGRASP_STANDOFF) -> Pose:
    """A pre-grasp wrist pose: the hand on the ``axis`` side of the object (one of :data:`AXES`).

    The palm faces the centre of mass along ``axis`` (object frame), ``standoff``
    metres (m) beyond the bounding box (half extents about the centre of mass);
    at ``roll = 0`` the fingers point along the shorter of the two other axes (its
    ``+`` direction), turned by ``roll`` (rad) about the approach axis (right hand).
    ``pregrasp_pose(scene, obj, shortest_axis(obj))`` is :func:`default_pregrasp`.

    Raises
    ------
    InputError
        ``axis`` not one of :data:`AXES`.
    """
    if axis not in AXES:
        raise InputError(f"pre-grasp axis: expected one of {', '.join(AXES)}, got {axis!r}")
    normal, finger, _ = hand_frame(scene)
    com = obj.center_of_mass
    lo, hi = obj.bounds
    half = np.maximum(hi - com, com - lo)
    k = "xyz".index(axis[1])
    order = [int(i) for i in np.argsort(half, kind="stable") if i != k]
    approach = np.eye(3)[k] * (1.0 if axis[0] == "+" else -1.0)
    middle = np.eye(3)[order[0]]
    if roll != 0.0:
        middle = np.cos(roll) * middle + np.sin(roll) * np.cross(approach, middle)
    # rotation taking the root frame's (normal, finger, normal x finger) to (-approach, middle, .)
    src = np.stack([normal, finger, np.cross(normal, finger)], axis=1)
    dst = np.stack([-approach, middle, np.cross(-approach, middle)], axis=1)
    rot = dst @ src.T
    # how far the hand reaches toward -normal (behind the palm surface) at rest
    mujoco = import_mujoco()
    d = scene.data
    scene.set_configuration(Pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
                            scene.joint_vector({}))
    mujoco.mj_forward(scene.model, d)
    geoms = np.flatnonzero(scene.is_hand)
    reach = max(float((d.geom_xpos[g] @ normal) + scene.model.geom_rbound[g]) for g in geoms)
    position = com + approach * (half[k] + standoff + reach)
    return Pose(tuple(float(v) for v in position), tuple(float(v) for v in matrix_to_quat(rot)))


def default_pregrasp(scene: Scene, obj: ObjectMesh, standoff: float = PREGRASP_STANDOFF) -> Pose:
    """The default pre-grasp wrist pose (see the module docstring): one candidate, no search."""
    return pregrasp_pose(scene, obj, shortest_axis(obj), 0.0, standoff)


def merge_contacts(contacts: Contacts, radius: float = MERGE_RADIUS) -> Contacts:
    """Per link, keep the deepest of every cluster of contacts within ``radius`` (greedy)."""
    keep = np.zeros(len(contacts), dtype=bool)
    order = np.argsort(contacts.distances, kind="stable")
    taken: list[int] = []
    for i in order:
        if any(contacts.links[j] == contacts.links[i]
               and np.linalg.norm(contacts.points[j] - contacts.points[i]) < radius for j in taken):
            continue
        taken.append(int(i))
        keep[i] = True
    return contacts.select(keep)


def torque_scale_of(obj: ObjectMesh) -> float:
    """The largest distance of a vertex from the centre of mass (m): the example's torque scale."""
    return float(np.linalg.norm(obj.vertices - obj.center_of_mass, axis=1).max())


def hand_example(
    hand: Hand,
    obj: ObjectMesh,
    *,
    wrist: Pose | None = None,
    joints: dict[str, float] | None = None,
    close: bool = False,
    approach: bool = True,
    friction: float = 0.6,
    edges: int = 6,
) -> HandExample:
    """Contacts of ``hand`` on ``obj`` at a pose (or the default pre-grasp), optionally closed.

    With ``close``, the wrist first moves along the palm normal until the hand
    touches (unless ``approach`` is false), then the fingers close.

    Raises
    ------
    InputError
        No pose and no ``close`` (nothing to read), or no contact at all.
    """
    mujoco = import_mujoco()
    if wrist is None and not close:
        raise InputError("hand example: give --pose, or --close to close the hand from the "
                         "default pre-grasp")
    text = scale_warning(obj, hand_size(hand), obj.source)
    if text:
        warnings.warn(text, ExgraspWarning, stacklevel=2)
    scene = build_scene(hand, obj, margin=PHYSICS.detect_margin, excludes=rest_self_pairs(hand))
    if wrist is None:
        wrist = default_pregrasp(scene, obj)
    scene.set_configuration(wrist, scene.joint_vector(joints or {}))
    mujoco.mj_forward(scene.model, scene.data)
    if close:
        rot = np.array(scene.data.xmat[scene.root_body]).reshape(3, 3)
        normal, _, _ = hand_frame_cached(scene)
        if approach:
            approach_until_touch(scene, rot @ normal)
        close_fingers(scene, obj.center_of_mass)
    mujoco.mj_forward(scene.model, scene.data)
    contacts, self_pen = read_contacts(scene)
    touching = merge_contacts(contacts.select(contacts.distances <= PHYSICS.touch))
    if len(touching) == 0:
        raise InputError(f"hand example: the hand does not touch {obj.source} at this pose "
                         "(no contact within 0.1 mm); move the wrist closer or pass --close")
    penetration = max(0.0, -float(contacts.distances.min())) if len(contacts) else 0.0
    if penetration > PHYSICS.penetration:
        warnings.warn(f"hand example: the hand penetrates the object by {penetration * 1e3:.2f} mm "
                      f"(more than {PHYSICS.penetration * 1e3:g} mm)", ExgraspWarning, stacklevel=2)
    if self_pen > PHYSICS.self_penetration:
        warnings.warn(f"hand example: two links of the hand collide ({self_pen * 1e3:.2f} mm deep) "
                      "at this pose", ExgraspWarning, stacklevel=2)
    final = scene.wrist()
    posture = {"model": hand.source, "wrist": final.to_dict(), "joints": scene.joints()}
    model = ContactModel("hard", float(friction), int(edges))
    grasp = Grasp(touching.points, touching.normals, (model,), obj.center_of_mass,
                  torque_scale_of(obj), touching.links, posture)
    return HandExample(grasp, final, scene.joints(), touching, penetration, self_pen)


def hand_frame_cached(scene: Scene) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """:func:`hand_frame` without disturbing the configuration in ``scene.data``."""
    saved = scene.data.qpos.copy()
    out = hand_frame(scene)
    scene.data.qpos[:] = saved
    return out


def example_summary(ex: HandExample) -> dict[str, Any]:
    """One-line JSON summary of an example."""
    links = sorted(set(ex.contacts.links))
    return {"contacts": len(ex.contacts), "links": links,
            "penetration": ex.penetration, "self_penetration": ex.self_penetration,
            "wrist": ex.wrist.to_dict()}

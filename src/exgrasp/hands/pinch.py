"""Fingertip pinches placed by inverse kinematics: a hand pose made for one object.

Closing a hand from a pre-grasp (:mod:`exgrasp.hands.pregrasp`) wraps the Allegro
hand's phalanges round the edges of a small box, so every force-closure example
it gives has contacts on edges, whose regions on the box (face samples with face
normals) are empty. :func:`fingertip_pinch` instead puts chosen fingertip pads
on chosen points of the object's faces: the IK of :mod:`exgrasp.hands.ik`
(wrist and joints together, hand-object and hand-hand penetrations pushed out)
from a stated start. The result is a pose (``exgrasp.handpose/1``), read like any
other by ``hand example --pose``; the example's contacts are those MuJoCo
reports there, not the targets.

:data:`ALLEGRO_BOX_PINCH` is such a pose of the Allegro hand on the built-in box
(three fingertips on the box's +y face, the thumb tip on its -y face), made by
``benchmarks/allegro_box_pose.py``; docs/hands.md says how it was chosen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .ik import Target, solve_ik
from .model import Hand, import_mujoco
from .scene import Pose, build_scene, rest_self_pairs
from .upstream import PHYSICS, ObjectMesh

ALLEGRO_BOX_PINCH = Path(__file__).resolve().parent / "data" / "allegro-box-pinch.json"
"""Pose file: the Allegro hand (``allegro_right.urdf``) pinching the built-in box."""
PINCH_ITERATIONS = 200
"""IK iterations of :func:`fingertip_pinch` (it starts far from the targets)."""


@dataclass(frozen=True)
class TipTarget:
    """Put the pad of link ``link`` on ``point`` (object frame, m), pressing against ``normal``.

    ``pad`` (unit, the link's frame) is the direction from the link's origin to the
    pad point, which lies ``radius`` metres from the origin (for a spherical
    fingertip: the sphere's radius, centred on the origin); None takes the
    direction in which the link sees ``-normal`` at the start pose.
    """

    link: str
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float
    pad: tuple[float, float, float] | None = None


def fingertip_pinch(hand: Hand, obj: ObjectMesh, tips: Sequence[TipTarget], wrist: Pose,
                    joints: dict[str, float] | None = None, *,
                    iterations: int = PINCH_ITERATIONS) -> tuple[Pose, dict[str, float]]:
    """Wrist pose and joints (rad) that put every tip's pad on its point, from ``wrist``/``joints``.

    The IK aims each pad point 0.3 mm into the object (``ik.TARGET_DEPTH``) with the
    pad's direction against the outward normal, pushes out hand-object and hand-hand
    penetrations and pulls the joints weakly toward ``joints`` (the start). What the
    pose touches is for MuJoCo to say: read it with
    :func:`~exgrasp.hands.example.hand_example` (``close=False``).

    Raises
    ------
    InputError
        A tip names a link the hand does not have, or a normal of zero length.
    """
    mujoco = import_mujoco()
    scene = build_scene(hand, obj, margin=PHYSICS.detect_margin, excludes=rest_self_pairs(hand))
    m, d = scene.model, scene.data
    q_ref = scene.joint_vector(joints or {})
    scene.set_configuration(wrist, q_ref)
    mujoco.mj_kinematics(m, d)
    targets = []
    for k, tip in enumerate(tips):
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, tip.link)
        if body < 0:
            raise InputError(f"tips[{k}].link: the hand {hand.source} has no link {tip.link!r}")
        normal = _unit(tip.normal, f"tips[{k}].normal")
        rot = np.array(d.xmat[body]).reshape(3, 3)
        pad = rot.T @ -normal if tip.pad is None else _unit(tip.pad, f"tips[{k}].pad")
        targets.append(Target(body, tip.radius * pad, pad, np.asarray(tip.point, dtype=np.float64),
                              normal))
    solve_ik(scene, targets, q_ref, iterations=iterations)
    return scene.wrist(), scene.joints()


def _unit(v: ArrayLike, field: str) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(a))
    if a.shape != (3,) or not n > 0:
        raise InputError(f"{field}: expected a non-zero 3-vector, got {list(np.ravel(a))}")
    return a / n

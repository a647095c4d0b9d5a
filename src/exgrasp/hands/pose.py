"""Hand pose files (``exgrasp.handpose/1``) and quaternion helpers.

A pose file places a hand in the frame of an object::

    {"format": "exgrasp.handpose/1",
     "hand": "builtin:exhand",                      (optional, informative)
     "wrist": {"position": [x, y, z],               (metres, object frame)
               "quaternion": [w, x, y, z]},         (unit, normalised on reading)
     "joints": {"index_mcp": 0.4, ...}}             (radians or metres, by name)

``wrist`` is the pose of the hand's root body (the URDF root link, the MJCF
top body) in the object's frame: the frame of the mesh file for ``hand
example``. Joints not named are at 0, clipped into their range; a name the
hand does not have is refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .model import Hand
from .scene import Pose
from .upstream import posture_from_dict, read_json

POSE_FORMAT = "exgrasp.handpose/1"


def load_pose(path: str, hand: Hand) -> tuple[Pose, dict[str, float]]:
    """Read a pose file and check its joint names against ``hand``."""
    data = read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object, got {type(data).__name__}")
    if data.get("format") != POSE_FORMAT:
        raise InputError(f"{path}: format: expected \"{POSE_FORMAT}\", got {data.get('format')!r}")
    body = {k: v for k, v in data.items() if k not in ("format", "hand")}
    if "hand" in data and not isinstance(data["hand"], str):
        raise InputError(f"{path}: hand: expected a string, got {data['hand']!r}")
    posture = posture_from_dict(body, path)
    return check_posture(posture, hand, path)


def check_posture(posture: dict[str, Any], hand: Hand, where: str) -> tuple[Pose, dict[str, float]]:
    """Wrist pose and joints of a validated posture dict; unknown joint names are refused."""
    names = set(hand.joint_names)
    for name in posture["joints"]:
        if name not in names:
            raise InputError(f"{where}: joints.{name}: the hand {hand.source} has no such joint "
                             f"(it has {', '.join(hand.joint_names[:6])}...)")
    w = posture["wrist"]
    return (Pose(tuple(w["position"]), tuple(w["quaternion"])),
            {k: float(v) for k, v in posture["joints"].items()})


def pose_to_dict(hand: Hand, wrist: Pose, joints: dict[str, float]) -> dict[str, Any]:
    """The ``exgrasp.handpose/1`` form."""
    return {"format": POSE_FORMAT, "hand": hand.source, "wrist": wrist.to_dict(),
            "joints": {k: float(v) for k, v in joints.items()}}


def quat_to_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) of a unit quaternion ``[w, x, y, z]``."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(r: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion ``[w, x, y, z]`` (w >= 0) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(r, dtype=np.float64)).as_quat()
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


def compose(r: NDArray[np.float64], t: NDArray[np.float64], pose: Pose) -> Pose:
    """The pose ``x -> r x + t`` applied to ``pose``."""
    rot = r @ quat_to_matrix(pose.quaternion)
    pos = r @ np.asarray(pose.position) + t
    return Pose(tuple(float(v) for v in pos), tuple(float(v) for v in matrix_to_quat(rot)))

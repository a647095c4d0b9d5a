"""Make ``src/exgrasp/hands/data/allegro-box-pinch.json``: the Allegro hand pinching the built-in box.

``python benchmarks/allegro_box_pose.py`` rebuilds the shipped pose (the chosen grid point
below) and prints its example; ``--write`` writes the file; ``--search`` closes every point of
the grid and prints one row each (docs/hands.md, "Allegro on the box").

A grid point: the three fingertips (index, middle, ring) on the box's ``+a`` face, spread
along axis ``s`` at ``0, +-spread * half[s]`` and at ``offset * half[o]`` along the third axis
``o``, the thumb tip on the ``-a`` face opposite the middle one; finger pads at ``pad`` degrees
from the tip link's x axis toward its z axis (0: the pad, 90: the end); the start wrist on the
``+o`` side (palm toward ``-o``, fingers along ``+a``), the fingers half curled and the thumb
opposed (``START_JOINTS``). :func:`exgrasp.hands.pinch.fingertip_pinch` then places the tips;
the example is what MuJoCo reports at the pose (``hand_example``, ``close=False``). Kept: force
closure, every contact on a face (at most 20 degrees off its triangle's normal), penetration
<= 1 mm, no self-collision, every region on the box non-empty (gravity task, beta 0.3, 4000
samples); chosen: the largest smallest-region count times Q(G) (unit ball task).
"""

from __future__ import annotations

import itertools
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ALLEGRO = ROOT.parent / "shared" / "hands" / "allegro" / "allegro_right.urdf"
HALF = (0.05, 0.04, 0.03)
"""Half extents (m) of the built-in box (centred on its centre of mass)."""
TIP_RADIUS = 0.012
"""The Allegro fingertip spheres' radius (m; ``allegro_right.urdf``)."""
FINGERS = ("link_3.0_tip", "link_7.0_tip", "link_11.0_tip")
THUMB = "link_15.0_tip"
START_JOINTS = {"joint_1.0": 0.3, "joint_2.0": 0.8, "joint_3.0": 0.6,
                "joint_5.0": 0.3, "joint_6.0": 0.8, "joint_7.0": 0.6,
                "joint_9.0": 0.3, "joint_10.0": 0.8, "joint_11.0": 0.6,
                "joint_12.0": 1.3, "joint_13.0": 0.3, "joint_14.0": 0.5, "joint_15.0": 0.5}
CHOSEN = (1, 0, 80, 0.0, 0.6)
"""(a, s, pad degrees, offset, spread) of the shipped pose."""
GRID = {"a_s": [(a, s) for a in range(3) for s in range(3) if s != a], "pad": (0, 30, 60, 80),
        "offset": (-0.5, 0.0, 0.5), "spread": (0.6, 0.9)}


def pinch_tips(a: int, s: int, pad_deg: float, offset: float, spread: float):
    """The four TipTargets and the start wrist of one grid point."""
    from exgrasp.hands.pinch import TipTarget
    from exgrasp.hands.pose import matrix_to_quat
    from exgrasp.hands.scene import Pose

    o = 3 - a - s
    half = np.array(HALF)

    def point(sign: float, along: float) -> tuple[float, float, float]:
        p = np.zeros(3)
        p[a], p[s], p[o] = sign * half[a], along, offset * half[o]
        return tuple(float(v) for v in p)

    normal = np.zeros(3)
    normal[a] = 1.0
    t = np.radians(pad_deg)
    pad = (float(np.cos(t)), 0.0, float(np.sin(t)))
    spots = (spread * half[s], 0.0, -spread * half[s])
    tips = [TipTarget(link, point(1.0, v), tuple(normal), TIP_RADIUS, pad)
            for link, v in zip(FINGERS, spots, strict=True)]
    tips.append(TipTarget(THUMB, point(-1.0, 0.0), tuple(-normal), TIP_RADIUS, None))
    hx, hz = np.zeros(3), np.zeros(3)
    hx[o], hz[a] = -1.0, 1.0
    rot = np.column_stack([hx, np.cross(hz, hx), hz])
    pos = -hx * (half[o] + 0.03) - hz * 0.02
    return tips, Pose(tuple(float(v) for v in pos), tuple(float(v) for v in matrix_to_quat(rot)))


def evaluate(hand, obj, wrist, joints, samples: int = 4000) -> dict:
    """The example at a pose and the measures of the module docstring."""
    from exgrasp.core.family import Family
    from exgrasp.core.quality import assess
    from exgrasp.core.task import ball_task
    from exgrasp.errors import DegenerateExampleError
    from exgrasp.formats.task import load_task
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.pregrasp import off_face_count
    from exgrasp.regions import compute_regions

    ex = hand_example(hand, obj, wrist=wrist, joints=joints, close=False)
    row = {"contacts": len(ex.contacts), "links": sorted(set(ex.contacts.links)),
           "pen_mm": round(ex.penetration * 1e3, 3), "self_pen_mm": round(ex.self_penetration * 1e3, 3),
           "off_face": off_face_count(obj, ex), "force_closure": False, "q_ball": 0.0}
    try:
        report = assess(ex.grasp.extremes()[0], ball_task())
    except DegenerateExampleError:
        return row
    row.update(force_closure=bool(report.force_closure), q_ball=round(float(report.quality), 4))
    if row["force_closure"] and row["off_face"] == 0 and row["pen_mm"] <= 1.0:
        fam = Family.build(ex.grasp, load_task("gravity"), "quality", 0.3)
        regions = compute_regions(fam, obj, method="sample", samples=samples, seed=0)
        row["regions"] = [int(k) for k in regions.members.sum(axis=1)]
    return row


def main(argv: list[str]) -> None:
    from exgrasp.formats.atomic import write_atomic
    from exgrasp.formats.jsonfile import dumps
    from exgrasp.hands.model import load_hand
    from exgrasp.hands.pinch import ALLEGRO_BOX_PINCH, fingertip_pinch
    from exgrasp.hands.pose import pose_to_dict
    from exgrasp.mesh.builtin import builtin_object

    warnings.simplefilter("ignore")
    hand = load_hand(str(ALLEGRO))
    obj = builtin_object("box")
    points = ([(a, s, p, off, sp) for (a, s), p, off, sp in itertools.product(
        GRID["a_s"], GRID["pad"], GRID["offset"], GRID["spread"])] if "--search" in argv
        else [CHOSEN])
    for key in points:
        tips, start = pinch_tips(*key)
        wrist, joints = fingertip_pinch(hand, obj, tips, start, START_JOINTS)
        print({"a_s_pad_offset_spread": key, **evaluate(hand, obj, wrist, joints)}, flush=True)
        if key == CHOSEN and "--write" in argv:
            doc = pose_to_dict(hand, wrist, joints)
            doc["hand"] = "allegro_right.urdf"  # informative; the path is the caller's
            write_atomic(ALLEGRO_BOX_PINCH, dumps(doc))


if __name__ == "__main__":
    main(sys.argv[1:])

"""What the ``exgrasp hand`` commands do, on file names (the CLI stays thin).

Built-in examples of the built-in hand (``builtin_hand_example``):

* ``exhand-cylinder-power``: the default pre-grasp on ``builtin:cylinder`` turned
  to approach along ``-y`` (palm on the ``+y`` side, so that the example carries
  over to the mug, whose handle is on ``+x``), closed: palm, three fingertips and
  the thumb;
* ``exhand-mug-power``: the same on ``builtin:mug``;
* ``exhand-box-fingertip``: the palm 40 mm above the top of ``builtin:box``,
  fingers and thumb bent down over it (knuckles 1.0 rad, middle joints 0.4 rad),
  closed without moving the wrist: only the four fingertips touch, on the side
  faces.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import ExgraspWarning, InputError
from .example import HandExample, default_pregrasp, example_summary, hand_example
from .model import hand_info, load_hand
from .pose import compose
from .scene import Pose, build_scene
from .upstream import (
    Family,
    builtin_object,
    dumps,
    grasp_to_dict,
    load_object,
    load_regions,
    renderer,
    sim_scene,
    write_atomic,
)

BUILTIN_HAND_EXAMPLES = ("exhand-cylinder-power", "exhand-mug-power", "exhand-box-fingertip")


def builtin_hand_example(name: str) -> tuple[HandExample, str]:
    """A built-in example of the built-in hand and the object spec it is on."""
    if name not in BUILTIN_HAND_EXAMPLES:
        raise InputError(f"builtin:{name}: unknown built-in hand example; expected one of "
                         f"{', '.join('builtin:' + n for n in BUILTIN_HAND_EXAMPLES)}")
    hand = load_hand("builtin:exhand")
    obj_name = name.split("-")[1]
    obj = builtin_object(obj_name)
    scene = build_scene(hand, obj)
    if name.endswith("power"):
        wrist = default_pregrasp(scene, obj)
        if obj_name == "cylinder":  # the palm on the +y side (the mug's handle is on +x)
            rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
            wrist = compose(rz, np.zeros(3), wrist)
        return hand_example(hand, obj, wrist=wrist, close=True), f"builtin:{obj_name}"
    above = default_pregrasp(scene, obj)
    top = float(obj.bounds[1][2])
    wrist = Pose((0.0, 0.0, top + 0.04), above.quaternion)
    digits = ("index", "middle", "ring", "thumb")
    joints = {f"{f}_mcp": 1.0 for f in digits} | {f"{f}_pip": 0.4 for f in digits}
    return hand_example(hand, obj, wrist=wrist, joints=joints, close=True, approach=False), \
        f"builtin:{obj_name}"


def run_info(hand_spec: str) -> dict[str, Any]:
    return hand_info(load_hand(hand_spec))


def run_example(hand_spec: str, object_spec: str | None, pose: str | None, close: bool,
                out: str, approach: str | None = None) -> dict[str, Any]:
    """``exgrasp hand example``: writes the grasp file ``out``; returns the summary.

    ``--close`` without ``--pose``: the pre-grasp search of :mod:`exgrasp.hands.pregrasp`
    (``approach``: None for all candidates, ``"shortest"`` or an axis for one).
    """
    from .pose import load_pose
    from .pregrasp import pregrasp_example

    if approach is not None and (pose is not None or not close):
        raise InputError(f"--approach {approach}: only with --close and without --pose")
    search = None

    if pose is not None and pose.startswith("builtin:"):
        name = pose[len("builtin:"):]
        if hand_spec != "builtin:exhand":
            raise InputError(f"--pose {pose}: built-in poses are for builtin:exhand, not {hand_spec}")
        ex, obj_spec = builtin_hand_example(name)
        if object_spec is not None and object_spec != obj_spec:
            raise InputError(f"--pose {pose}: made on {obj_spec}, not on {object_spec}")
        object_spec = obj_spec
    else:
        if object_spec is None:
            raise InputError("--object: required (a mesh path or builtin:NAME)")
        hand = load_hand(hand_spec)
        obj = load_object(object_spec)
        wrist = joints = None
        if pose is not None:
            wrist, joints = load_pose(pose, hand)
        if pose is None and close:
            search = pregrasp_example(hand, obj, approach)
            ex = search.example
        else:
            ex = hand_example(hand, obj, wrist=wrist, joints=joints, close=close)
    doc = grasp_to_dict(ex.grasp)
    doc["object"] = object_spec
    doc["description"] = f"hand example of {hand_spec} on {object_spec}"
    write_atomic(out, dumps(doc))
    summary = example_summary(ex) if search is None else search.summary()
    summary["out"] = out
    return summary


def _write_picture(regions_path: str, hand: Any, obj: Any, entry: dict, path: str) -> None:
    """``hand.png`` of the first grasp; a failure only warns (the result is written)."""
    try:
        from .picture import render_hand_grasp

        renderer().save_png(render_hand_grasp(regions_path, hand, obj, entry), path)
    except Exception as exc:  # a picture must never cost the result
        warnings.warn(f"handgrasps.json written, but drawing hand.png failed: "
                      f"{type(exc).__name__}: {exc}", ExgraspWarning, stacklevel=2)


def _write_glb(handgrasps: str, hand: Any, path: str) -> None:
    """``hand.glb`` of the first grasp; a failure only warns (the result is written)."""
    try:
        from .scene3d import export_hand_glb, hand_grasp_scene

        export_hand_glb(hand_grasp_scene(handgrasps, 0, hand=hand), path)
    except Exception as exc:  # a picture must never cost the result
        warnings.warn(f"handgrasps.json written, but writing hand.glb failed: "
                      f"{type(exc).__name__}: {exc}", ExgraspWarning, stacklevel=2)


def run_view(handgrasps: str, grasp: int, out: str | None, glb: str | None,
             regions: str | None, object_spec: str | None) -> list[str]:
    """``exgrasp hand view``: ``hand.html`` (and with ``glb`` a GLB) of one grasp; the paths."""
    from .scene3d import export_hand_glb, hand_grasp_scene, write_hand_viewer

    scene = hand_grasp_scene(handgrasps, grasp, regions=regions, object_spec=object_spec)
    if out is None:
        base = handgrasps if os.path.isdir(handgrasps) else os.path.dirname(os.path.abspath(handgrasps))
        out = os.path.join(base, "hand.html")
    written = [write_hand_viewer(scene, out)]
    if glb:
        written.append(export_hand_glb(scene, glb))
    return written


def run_fit(regions_path: str, hand_spec: str, count: int, out: str, *, seed: int = 0,
            tries: int | None = None, simulate: bool = True, object_spec: str | None = None,
            workers: int = 1, progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """``exgrasp hand fit``: writes ``out/handgrasps.json`` (and ``out/hand.png`` of the first
    grasp); returns the summary. ``workers`` > 1 splits the tries across that many processes
    (:mod:`exgrasp.hands.parallel`); ``progress`` gets the number of grasps found so far."""
    from .fit import example_links, fit_message
    from .parallel import fit_with_workers
    from .report import handgrasps_to_dict
    from .simulate import simulate_grasp

    rf = load_regions(regions_path)
    example_links(rf.example, rf.source)
    hand = load_hand(hand_spec)
    obj_info = rf.data.get("object", {})
    spec = object_spec or obj_info.get("source")
    if not spec:
        raise InputError(f"{rf.source}: object.source: missing; pass --object")
    obj = load_object(spec)
    com = np.asarray(obj_info.get("center_of_mass", obj.center_of_mass), dtype=np.float64)
    to_regions = com - obj.center_of_mass
    placed = obj.translated(to_regions)
    family = Family.build(rf.example, rf.task, rf.goal, rf.beta)
    result = fit_with_workers(family, rf.regions, hand, placed, count, source=rf.source, seed=seed,
                              max_tries=tries, workers=workers, progress=progress)
    pieces = None
    if simulate and result.grasps:
        pieces = sim_scene().convex_pieces(placed)
    if simulate:
        import time
        from dataclasses import replace

        t0 = time.perf_counter()
        grasps = tuple(replace(g, simulation=simulate_grasp(hand, placed, g.wrist, g.joints,
                                                             pieces=pieces))
                       for g in result.grasps)
        result = replace(result, grasps=grasps,
                         timings={**result.timings, "simulation": time.perf_counter() - t0})
    doc = handgrasps_to_dict(result, hand_spec, obj_info, -to_regions, family.guaranteed_quality)
    doc["regions"] = os.path.abspath(regions_path)  # where hand.glb / hand view find the regions
    os.makedirs(out, exist_ok=True)
    write_atomic(os.path.join(out, "handgrasps.json"), dumps(doc))
    if result.grasps:
        _write_picture(rf.source, hand, placed, doc["grasps"][0], os.path.join(out, "hand.png"))
        _write_glb(os.path.join(out, "handgrasps.json"), hand, os.path.join(out, "hand.glb"))
    message = fit_message(result)
    if not result.grasps:
        warnings.warn(message, ExgraspWarning, stacklevel=2)
    summary = {"found": len(result.grasps), "requested": count, "tried": result.tried,
               "rejected": result.rejected, "empty_regions": list(result.empty),
               "message": message,
               "out": os.path.join(out, "handgrasps.json")}
    if simulate:
        summary["simulated_success"] = sum(bool(g.simulation and g.simulation["success"])
                                           for g in result.grasps)
    return summary

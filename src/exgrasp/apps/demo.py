"""``exgrasp demo``: the paper's main setups on built-in data, with a table."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..formats.atomic import write_atomic
from ..formats.jsonfile import dumps


@dataclass(frozen=True)
class DemoCase:
    name: str
    example: str
    object: str
    task: str
    goal: str
    beta: float
    samples: int = 20000
    method: str = "sample"
    note: str = ""


CROSS_OBJECT = ("cross-object: the example is the octahedron's grasp, its family's regions are "
                "found on the bowl; the example's contacts (spheres in regions.png) stay where "
                "they are on the octahedron, so they float in mid-air beside the bowl")
"""The note of the cases whose example was made on another object."""

CASES: tuple[DemoCase, ...] = (
    DemoCase("octahedron-ball", "builtin:octahedron-8-hard", "builtin:octahedron", "ball",
             "quality", 0.4),
    DemoCase("mug-gravity", "builtin:mug-5-hard", "builtin:mug", "gravity", "quality", 0.8),
    DemoCase("octahedron-to-bowl", "builtin:octahedron-8-hard", "builtin:bowl", "gravity",
             "quality", 0.8, note=CROSS_OBJECT),
    DemoCase("partial-closure-12", "builtin:octahedron-12-frictionless", "builtin:octahedron",
             "gravity", "quality", 0.8),
    DemoCase("basket-gravity", "builtin:basket-8-hard", "builtin:basket", "gravity",
             "quality", 0.9),
    DemoCase("octahedron-closure", "builtin:octahedron-8-hard", "builtin:octahedron", "ball",
             "closure", 1.0),
    # projection onto planar faces (sec. 8.2, certified patches), beside sampling above
    DemoCase("proj:octahedron-ball", "builtin:octahedron-8-hard", "builtin:octahedron", "ball",
             "quality", 0.4, method="project"),
    DemoCase("proj:octahedron-bowl", "builtin:octahedron-8-hard", "builtin:bowl", "gravity",
             "quality", 0.8, method="project", note=CROSS_OBJECT),
)


def _fmt(x: float | None, digits: int = 4) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def run_demo(out: str, count: int, echo: Callable[[str], None], progress=None) -> bool:
    """Run every case, write ``out/<case>/regions.json`` and ``out/summary.json``.

    Returns True when every drawn grasp of every case meets its guarantee.
    """
    from ..regions.draw import draw_grasps, verify_grasps
    from ..regions.file import load_regions
    from .pipeline import run_regions

    rows = []
    header = (f"{'case':<21} {'example':<28} {'object':<11} {'task':<8} {'goal':<8} "
              f"{'beta':>4} {'Q(G)':>8} {'guarant.':>8} {'area/contact cm^2 (min-max)':>28} "
              f"{'minQ':>8} {'medQ':>8} {'time s':>7}")
    echo(header)
    echo("-" * len(header))
    all_ok = True
    for case in CASES:
        t0 = time.perf_counter()
        case_dir = os.path.join(out, case.name.replace(":", "-"))
        summary = run_regions(case.example, case.object, case.task, case.goal, case.beta,
                              case.method, case.samples, 0, case_dir)
        summary.pop("_regions")
        rf = load_regions(os.path.join(case_dir, "regions.json"))
        areas = np.array(summary["areas"]) * 1e4
        if summary["empty_regions"]:
            minq = medq = None
            passed = False
        else:
            grasps = draw_grasps(rf.example, rf.regions, count, seed=1)
            report = verify_grasps(grasps, rf.task, rf.guaranteed_quality)
            minq, medq, passed = report.minimum, report.median, report.all_pass
            write_atomic(os.path.join(case_dir, "verify.json"), dumps(report.to_dict()))
        all_ok &= passed
        elapsed = time.perf_counter() - t0
        row = {"case": case.name, "method": case.method, "example": case.example,
               "object": case.object,
               "task": case.task, "goal": case.goal, "beta": case.beta,
               "example_quality": summary["example_quality"],
               "guaranteed_quality": summary["guaranteed_quality"],
               "areas_m2": summary["areas"], "empty_regions": summary["empty_regions"],
               "min_drawn_quality": minq, "median_drawn_quality": medq, "all_pass": passed,
               "seconds": elapsed, "timings": summary["timings"], "note": case.note}
        rows.append(row)
        ex = case.example.removeprefix("builtin:")
        ob = case.object.removeprefix("builtin:")
        beta = "-" if case.goal == "closure" else f"{case.beta:g}"  # closure: no beta
        name = case.name + ("*" if case.note else "")
        echo(f"{name:<21} {ex:<28} {ob:<11} {case.task:<8} {case.goal:<8} {beta:>4} "
             f"{_fmt(summary['example_quality']):>8} {_fmt(summary['guaranteed_quality']):>8} "
             f"{areas.min():>13.3g} - {areas.max():<12.3g} "
             f"{_fmt(minq):>8} {_fmt(medq):>8} {elapsed:>7.2f}")
    write_atomic(os.path.join(out, "summary.json"), dumps({"cases": rows}))
    echo("")
    notes = sorted({c.note for c in CASES if c.note})
    for note in notes:
        echo(f"* {', '.join(c.name for c in CASES if c.note == note)}: {note}")
    echo("areas in cm^2, as in the legends of the pictures; beta: the guaranteed fraction of "
         "Q(G) (goal closure has none: its family keeps the facet margin eps)")
    echo(f"every drawn grasp meets its guarantee: {'yes' if all_ok else 'NO'}"
         f" ({count} grasps per case); outputs in {out}/")
    return all_ok

"""Physics check in MuJoCo (issue 12): hold rates of region and random grasps, and speed.

``run()`` returns one row per case and set; ``python benchmarks/bench_sim.py``
prints them (``--count K`` to change the 200 grasps per set, ``--keep DIR`` to
keep the regions and simulate.json files). Cases:

- ``mug-5-hard``, gravity task, beta 0.8: goal >= 99 % of the region grasps
  held and no guaranteed grasp that falls without a stated simulator cause;
- the same number of random grasps (each contact anywhere on the mug), each
  given the budget of the guarantee: reported;
- ``basket-8-hard`` gravity and ``octahedron-8-hard`` ball: reported.

Columns: ``held`` / ``count`` and ``hold_rate`` (5 mm / 5 deg in 1 s),
``hold_rate_loose`` (2 cm / 15 deg), ``guaranteed`` (grasps with Q(C) >= the
guarantee) and ``guaranteed_fell`` (of those, not held: each is listed in
``fell`` with its quality, cause and displacement), ``lp_refused``
(directions whose LP found no forces within the budget), ``s_per_direction``
(mean wall seconds per simulated grasp-direction, LPs included; goal <= 0.05 s),
``cpu_s_per_direction`` (the same in process CPU time: on a shared machine
the wall time includes waiting for a core),
``max_penetration_mm``, the collision pieces and the decomposition time (a
CoACD run the first time, the cache afterwards).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

COUNT = 200
CASES = [
    ("mug-5-hard", "builtin:mug-5-hard", "builtin:mug", "gravity"),
    ("basket-8-hard", "builtin:basket-8-hard", "builtin:basket", "gravity"),
    ("octahedron-8-hard", "builtin:octahedron-8-hard", "builtin:octahedron", "ball"),
]


def _regions(example: str, obj: str, task: str, out: Path) -> Path:
    import contextlib
    import io

    from exgrasp.cli import main

    try:
        with contextlib.redirect_stdout(io.StringIO()):  # its JSON line is not a result of this bench
            main(["-q", "regions", example, "--object", obj, "--task", task, "--beta", "0.8",
                  "--out", str(out), "--force"])
    except SystemExit as exc:
        if exc.code != 0:
            raise RuntimeError(f"exgrasp regions {example} failed with exit {exc.code}") from None
    return out / "regions.json"


def _rounded(x: float | None, unit: float) -> float | None:
    return None if x is None else round(unit * x, 2)


def run(count: int = COUNT, keep: str | None = None) -> list[dict]:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return [{"case": "sim", "error": "the [sim] extra is not installed: pip install -e '.[sim]'"}]
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.sim.report import result_to_dict
    from exgrasp.sim.run import simulate
    from exgrasp.sim.scene import decompose

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(keep) if keep else Path(tmp)
        for name, example, obj, task in CASES:
            t0 = time.perf_counter()
            dec = decompose(builtin_object(obj.split(":", 1)[1]))
            t_dec = time.perf_counter() - t0
            regions = _regions(example, obj, task, base / name)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                res = simulate(regions, count=count, seed=0, compare="random")
            data = result_to_dict(res)
            (base / name / "simulate.json").write_text(json.dumps(data, indent=1))
            for set_name in ("regions", "random"):
                s = data["summary"][set_name]
                grasps = [g for g in data["grasps"] if g["set"] == set_name]
                dirs = [d for g in grasps for d in g["directions"]]
                simulated = [d for d in dirs if d["status"] == "simulated"]
                fell = [{"quality": round(g["quality"], 4), "cause": g["cause"],
                         "translation_mm": _rounded(g["translation"], 1e3),
                         "rotation_deg": _rounded(g["rotation_deg"], 1.0),
                         "shrinks": sorted({d["shrink"] for d in g["directions"]}),
                         "penetration_mm": round(1e3 * g["penetration"], 3),
                         "clearance_mm": round(1e3 * g["finger_clearance"], 2)}
                        for g in grasps if g["guaranteed"] and not g["held"]]
                rows.append({
                    "case": f"{name} {task} beta 0.8", "set": set_name, "count": s["count"],
                    "held": s["held"], "hold_rate": s["hold_rate"], "hold_rate_loose": s["hold_rate_loose"],
                    "guaranteed": s["guaranteed"], "guaranteed_fell": s["guaranteed_fell"],
                    "guaranteed_fell_unexplained": s["guaranteed_fell_unexplained"],
                    "lp_refused": sum(d["status"] in ("infeasible", "over budget") for d in dirs),
                    "directions": len(dirs), "simulated": len(simulated),
                    "s_per_direction": (sum(d["seconds"] for d in simulated) / len(simulated)
                                        if simulated else None),
                    "cpu_s_per_direction": (sum(d["cpu_seconds"] for d in simulated) / len(simulated)
                                            if simulated else None),
                    "target_s_per_direction": 0.05,
                    "max_penetration_mm": 1e3 * max((d["penetration"] for d in dirs), default=0.0),
                    "pieces": data["object"]["pieces"], "decomposition": data["object"]["method"],
                    "decompose_s": t_dec, "cached": dec.cached,
                    "max_deviation_mm": 1e3 * data["object"]["max_deviation"],
                    "fell": fell, "warnings": sorted({str(w.message)[:160] for w in caught}),
                })
    return rows


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=COUNT)
    ap.add_argument("--keep", default=None)
    args = ap.parse_args()
    for row in run(args.count, args.keep):
        print(json.dumps(row))

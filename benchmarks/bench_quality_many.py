"""Many-grasps quality: grasps per second, 5-contact hard grasps, ball and gravity tasks.

``run()`` returns one row per (task, path); ``python benchmarks/bench_quality_many.py``
prints them. The grasps are ``builtin:mug-5-hard`` (5 hard contacts, mu 1, 6 pyramid
edges: 30 wrench extremes) moved to 1000 random surface points of the built-in mug, the
same set for every row.
Paths:

- ``assess_many``: :func:`exgrasp.quality_many.assess_many` (wrench extremes vectorised per
  group of grasps, one hull each, one BLAS thread);
- ``one by one``: :func:`exgrasp.draw.grasp_quality` in a loop on one BLAS thread (what
  ``verify`` does);
- ``cli jsonl``: ``exgrasp quality grasps.jsonl`` in this process, output to a null
  stream: parsing, validation and printing included.

Columns: ``seconds`` (median of ``REPEATS`` runs after one warm-up), ``grasps_per_s``
and ``cpu_grasps_per_s`` (process CPU time; on a shared machine wall time includes waiting).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

N_GRASPS = 1000
REPEATS = 2


def _grasps() -> list:
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.mesh.examples import builtin_example
    from exgrasp.mesh.objects import sample_surface

    example = builtin_example("mug-5-hard")
    obj = builtin_object("mug")
    pos, nor, _ = sample_surface(obj, 5 * N_GRASPS, seed=1)
    return [example.with_contacts(pos[5 * i: 5 * i + 5], nor[5 * i: 5 * i + 5])
            for i in range(N_GRASPS)]


def _timed(fn) -> tuple[float, float]:  # noqa: ANN001
    fn()
    wall, cpu = [], []
    for _ in range(REPEATS):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return float(np.median(wall)), float(np.median(cpu))


def run() -> list[dict]:
    from exgrasp.cli import main
    from exgrasp.core.membership.blas import single_threaded_blas
    from exgrasp.core.quality_many import assess_many
    from exgrasp.core.task import ball_task, gravity_task
    from exgrasp.io import grasp_to_dict
    from exgrasp.regions.draw import grasp_quality

    grasps = _grasps()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        lines = Path(tmp) / "grasps.jsonl"
        lines.write_text("".join(json.dumps(grasp_to_dict(g)) + "\n" for g in grasps))
        for name, task in (("ball", ball_task()), ("gravity", gravity_task())):
            def many(task=task):  # noqa: ANN001, ANN202
                return assess_many(grasps, task)

            def one_by_one(task=task):  # noqa: ANN001, ANN202
                with single_threaded_blas():
                    return [grasp_quality(g, task) for g in grasps]

            def cli(name=name):  # noqa: ANN001, ANN202
                sink = io.StringIO()
                with contextlib.redirect_stdout(sink), contextlib.suppress(SystemExit):
                    main(["-q", "quality", str(lines), "--task", name])
                if sink.getvalue().count("\n") != N_GRASPS:
                    raise RuntimeError("exgrasp quality printed the wrong number of lines")

            for path, fn in (("assess_many", many), ("one by one", one_by_one), ("cli jsonl", cli)):
                wall, cpu = _timed(fn)
                rows.append({"case": f"quality of {N_GRASPS} mug-5-hard grasps", "task": name,
                             "path": path, "seconds": wall, "grasps_per_s": N_GRASPS / wall,
                             "cpu_grasps_per_s": N_GRASPS / cpu if cpu > 0 else None})
    return rows


if __name__ == "__main__":
    sys.path.insert(0, os.fspath(Path(__file__).resolve().parents[1] / "src"))
    for row in run():
        print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in row.items()))

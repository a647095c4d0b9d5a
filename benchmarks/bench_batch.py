"""Batch throughput: 200 small jobs, in-process loop vs local pool (1, 2 workers) vs Dask (2 workers).

``run()`` returns one row per engine; ``python benchmarks/bench_batch.py`` prints
them as a table. Each job is ``builtin:mug-5-hard`` on one of five built-in
objects, task ball or gravity, one of 20 quality levels beta, 300 surface
samples (about 0.05-0.1 s of work each). Columns:

- ``seconds``: wall time of the whole 200-job batch (manifest, pool or cluster
  start and stop, every job, summary writes);
- ``jobs_per_s``: jobs / seconds; ``speedup``: over the local engine with one
  worker;
- ``job_seconds``: the sum of the jobs' own run times (measured inside the worker);
- ``startup_s``: wall time of the same engine on a one-job batch, less that
  job's own time (pool or cluster start and stop, first imports);
- ``overhead_ms_per_job``: ((seconds - one-job seconds) x workers - (job_seconds -
  one job's seconds)) / 199: what the engine costs per job once it runs, spread
  over its workers (scheduling, transfer, summary rewrites, idle workers);
- ``amortised_ms_per_job``: (seconds x workers - job_seconds) / 200, start-up
  included.

Timings are one run each; on a shared machine other processes inflate
``job_seconds`` and the speed-ups, so compare rows of one run only.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

N_JOBS = 200
OBJECTS = ["builtin:mug", "builtin:cylinder", "builtin:box", "builtin:sphere", "builtin:octahedron"]
TASKS = ["ball", "gravity"]
BETAS = [round(0.05 * k, 2) for k in range(1, 21)]


def _manifest(path: Path, betas: list[float], samples: int = 300) -> Path:
    path.write_text(json.dumps({
        "format": "exgrasp.batch/1", "name": "bench-batch",
        "defaults": {"samples": samples, "seed": 0},
        "product": {"objects": OBJECTS if len(betas) > 1 else OBJECTS[:1],
                    "examples": ["builtin:mug-5-hard"], "tasks": TASKS if len(betas) > 1 else TASKS[:1],
                    "betas": betas},
    }))
    return path


def _inline(manifest: Path, out: Path) -> tuple[float, float]:
    """The same jobs in a plain loop in this process: (wall seconds, sum of job seconds)."""
    from exgrasp.apps.batch.manifest import load_manifest
    from exgrasp.apps.pipeline import run_regions

    jobs = load_manifest(manifest).jobs
    start = time.perf_counter()
    inside = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for job in jobs:
            t = time.perf_counter()
            run_regions(job.example_path, job.object_path, job.task_path, job.goal, job.beta,
                        job.method, job.samples, job.seed, str(out / job.id), at=job.at,
                        render=False)
            inside += time.perf_counter() - t
    return time.perf_counter() - start, inside


def _batch(manifest: Path, out: Path, engine: str, workers: int) -> tuple[float, float]:
    from exgrasp.apps.batch import run_batch

    start = time.perf_counter()
    report = run_batch(manifest, out, workers=workers, engine=engine)
    wall = time.perf_counter() - start
    if report.failed:
        raise RuntimeError(f"{report.failed} benchmark jobs failed; see {out}/summary.csv")
    return wall, sum(r["seconds"] for r in report.rows)


def run(jobs: int = N_JOBS) -> list[dict]:
    """One row per engine: see the module docstring for the columns."""
    if jobs != N_JOBS:
        raise ValueError(f"the benchmark manifest is a fixed product of {N_JOBS} jobs")
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="exgrasp-bench-batch-") as tmp:
        folder = Path(tmp)
        many = _manifest(folder / "many.json", BETAS)
        one = _manifest(folder / "one.json", [0.8])
        wall, inside = _inline(many, folder / "inline")
        rows.append(_row("inline (no engine)", "inline", 1, wall, inside, (0.0, 0.0)))
        cases = [("local", 1), ("local", 2)]
        try:
            import distributed  # noqa: F401

            cases.append(("dask", 2))
        except ImportError:
            rows.append({"bench": "batch", "case": "dask x2", "engine": "dask", "workers": 2,
                         "jobs": jobs, "note": "skipped: pip install -e '.[dask]' (in the exgrasp checkout)"})
        for engine, workers in cases:
            single = _batch(one, folder / f"{engine}-{workers}-one", engine, workers)
            wall, inside = _batch(many, folder / f"{engine}-{workers}", engine, workers)
            rows.append(_row(f"{engine} x{workers}", engine, workers, wall, inside, single))
    base = next(r for r in rows if r["case"] == "local x1")["seconds"]
    for r in rows:
        if "seconds" in r:
            r["speedup"] = round(base / r["seconds"], 2)
    return rows


def _row(case: str, engine: str, workers: int, wall: float, inside: float,
         single: tuple[float, float]) -> dict:
    wall1, inside1 = single
    steady = ((wall - wall1) * workers - (inside - inside1)) / (N_JOBS - 1) if wall1 else 0.0
    return {
        "bench": "batch", "case": case, "engine": engine, "workers": workers, "jobs": N_JOBS,
        "cpus": os.cpu_count(), "seconds": round(wall, 3), "jobs_per_s": round(N_JOBS / wall, 2),
        "job_seconds": round(inside, 3), "startup_s": round(wall1 - inside1, 3),
        "overhead_ms_per_job": round(1000.0 * steady, 1),
        "amortised_ms_per_job": round(1000.0 * (wall * workers - inside) / N_JOBS, 1),
    }


def _table(rows: list[dict]) -> str:
    cols = ["case", "workers", "seconds", "jobs_per_s", "speedup", "job_seconds", "startup_s",
            "overhead_ms_per_job", "amortised_ms_per_job"]
    width = [max(len(c), 9) for c in cols]
    width[0] = 20
    pairs = list(zip(cols, width, strict=True))
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(pairs))]
    for r in rows:
        if "note" in r:
            lines.append(f"{r['case']:<20}  {r['note']}")
            continue
        lines.append("  ".join(str(r[c]).rjust(w) if i else str(r[c]).ljust(w)
                               for i, (c, w) in enumerate(pairs)))
    return "\n".join(lines)


if __name__ == "__main__":
    result = run()
    print(f"batch: {N_JOBS} jobs (builtin:mug-5-hard x 5 objects x 2 tasks x 20 betas, 300 samples), "
          f"{os.cpu_count()} CPUs, python {sys.version.split()[0]}")
    print(_table(result))

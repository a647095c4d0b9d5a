"""Batch throughput: 200 small jobs, in-process loop vs local pool (1, 2 workers) vs Dask (2 workers).

``run()`` returns one row per engine; ``python benchmarks/bench_batch.py`` prints
them as a table. Each job is ``builtin:mug-5-hard`` on one of five built-in
objects, task ball or gravity, one of 20 quality levels beta, 300 surface
samples (about 0.1 s of work each). Columns:

- ``seconds``: wall time of the whole batch (manifest, pool or cluster start,
  every job, summary writes);
- ``jobs_per_s``: jobs / seconds; ``speedup``: over the local engine with one
  worker;
- ``job_seconds``: the sum of the jobs' own run times (inside the worker);
- ``startup_s``: from the call to the first finished job, less that job's own
  time (pool or cluster start, first imports);
- ``overhead_ms_per_job``: ((seconds - startup_s) x workers - job_seconds) / jobs,
  the time an engine spends per job outside the method once it runs;
  ``amortised_ms_per_job`` is the same with the start-up included.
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


def _manifest(folder: Path, samples: int = 300) -> Path:
    path = folder / "bench-manifest.json"
    path.write_text(json.dumps({
        "format": "exgrasp.batch/1", "name": "bench-batch",
        "defaults": {"samples": samples, "seed": 0},
        "product": {"objects": OBJECTS, "examples": ["builtin:mug-5-hard"], "tasks": TASKS,
                    "betas": BETAS},
    }))
    return path


def _inline(manifest: Path, out: Path) -> tuple[float, float]:
    """The same jobs in a plain loop in this process: (wall seconds, sum of job seconds)."""
    from exgrasp.batch import load_manifest
    from exgrasp.pipeline import run_regions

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


def run(jobs: int = N_JOBS) -> list[dict]:
    """Rows: engine, workers, jobs, seconds, jobs_per_s, speedup, job_seconds, overhead_ms_per_job."""
    from exgrasp.batch import run_batch

    assert jobs == N_JOBS, "the manifest is a fixed product of 200 jobs"
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="exgrasp-bench-batch-") as tmp:
        folder = Path(tmp)
        manifest = _manifest(folder)
        wall, inside = _inline(manifest, folder / "inline")
        rows.append(_row("inline (no engine)", 1, jobs, wall, inside))
        cases = [("local", 1), ("local", 2)]
        try:
            import distributed  # noqa: F401

            cases.append(("dask", 2))
        except ImportError:
            rows.append({"bench": "batch", "case": "dask x2", "engine": "dask", "workers": 2,
                         "jobs": jobs, "note": "skipped: pip install exgrasp[dask]"})
        for engine, workers in cases:
            out = folder / f"{engine}-{workers}"
            stamps: list[tuple[float, int]] = []
            start = time.perf_counter()
            report = run_batch(manifest, out, workers=workers, engine=engine,
                               progress=_stamper(stamps))
            if report.failed:
                raise RuntimeError(f"{report.failed} benchmark jobs failed; see {out}/summary.csv")
            inside = sum(r["seconds"] for r in report.rows)
            first = min(report.rows, key=lambda r: r["seconds"])["seconds"]  # a lower bound
            t_first = next(t for t, done in stamps if done >= 1)
            startup = max(0.0, t_first - start - first)
            rows.append(_row(f"{engine} x{workers}", workers, jobs, report.seconds, inside, engine,
                             startup))
    base = next(r for r in rows if r["case"] == "local x1")["seconds"]
    for r in rows:
        if "seconds" in r:
            r["speedup"] = round(base / r["seconds"], 2)
    return rows


def _stamper(stamps: list[tuple[float, int]]):  # noqa: ANN202
    def progress(done: int, total: int, failed: int) -> None:
        stamps.append((time.perf_counter(), done))

    return progress


def _row(case: str, workers: int, jobs: int, wall: float, inside: float, engine: str = "inline",
         startup: float = 0.0) -> dict:
    return {
        "bench": "batch", "case": case, "engine": engine, "workers": workers, "jobs": jobs,
        "cpus": os.cpu_count(), "seconds": round(wall, 3), "jobs_per_s": round(jobs / wall, 2),
        "job_seconds": round(inside, 3), "startup_s": round(startup, 3),
        "overhead_ms_per_job": round(1000.0 * ((wall - startup) * workers - inside) / jobs, 1),
        "amortised_ms_per_job": round(1000.0 * (wall * workers - inside) / jobs, 1),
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

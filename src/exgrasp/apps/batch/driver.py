"""Batch runs: many objects, examples, tasks and quality levels from one manifest.

A manifest (``exgrasp.batch/1``, JSON, schema ``schemas/batch.json``) lists jobs
explicitly (``jobs``), as a Cartesian product (``product``), or both. Each job is
one :func:`exgrasp.pipeline.run_regions` call; its result goes to
``OUT/jobs/<job-id>/regions.json`` (atomically) next to ``job.json`` (status,
seconds, error, warnings), and ``OUT/summary.csv`` (and ``summary.parquet`` when
pyarrow is importable) holds one row per finished job.

Job ids and seeds are functions of the job's canonical description (its paths as
written relative to the manifest, every parameter, and the manifest's base seed),
so they do not depend on the order of the jobs, on the engine or on the machine:
a rerun, a ``--resume`` and a single ``exgrasp regions`` call with the same seed
give the same regions.

Engines: ``local`` (a :class:`concurrent.futures.ProcessPoolExecutor`; a worker
that dies breaks the pool, the finished jobs are kept and the unfinished ones are
resubmitted on a fresh pool, at most ``LIMITS.attempts`` times each) and
``dask`` (``dask.distributed``: a loopback ``LocalCluster`` or ``Client(ADDRESS)``;
the scheduler retries a job whose worker died).

A worker that dies while running a job charges that job and every job running
beside it; the local engine then reruns each charged job alone, so a job that
kills its worker fails after ``LIMITS.attempts`` lone runs and the jobs that only
happened to share the pool with it are not failed.

Fault injection for tests: when the environment variable ``EXGRASP_BATCH_FAULT``
is a comma-separated list of ``PATTERN`` or ``PATTERN@MARKER`` in the driver, a
worker that starts a job whose id matches the shell pattern ``PATTERN`` kills
itself with SIGKILL; with ``@MARKER`` only if it can create the file ``MARKER``
(so only the first time).
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable
from typing import Any

from ...errors import ExgraspWarning, InputError
from ...formats.atomic import current_umask, write_atomic
from ...formats.jsonfile import dumps
from ...tol import LIMITS
from .engines import BatchReport, lock_out, run_dask, run_local
from .manifest import ENGINES, FAULT_ENV, PLAN_FORMAT, Job, Manifest, load_manifest
from .summary import SummaryFile, check_result, summary_row
from .worker import clean_tmp, jsonable

# --------------------------------------------------------------------------- the driver


def run_batch(
    manifest: str | os.PathLike[str] | Manifest,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    engine: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
    max_attempts: int = LIMITS.attempts,
    flush_interval: float = 1.0,
) -> BatchReport:
    """Run every job of a manifest and write ``out/jobs/*/regions.json`` and ``out/summary.csv``.

    Parameters
    ----------
    manifest : path or Manifest
    out : path
        Output directory; created if missing.
    workers : int, optional
        Worker processes (default: ``os.cpu_count()``). Ignored with ``scheduler``.
    engine : {"local", "dask"}
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); dask engine only.
    resume : bool
        Keep the jobs whose result on disk is complete and valid
        (:func:`check_result`); redo the rest.
    force : bool
        Redo every job in an ``out`` that already holds a batch.
    progress : callable, optional
        ``progress(done, total, failed)``, called in this process once before the
        first job and after each job.
    max_attempts : int
        Starts of a job before a dying worker counts as its failure.
    flush_interval : float
        A finished job is in ``summary.csv`` within this many seconds (rewrites
        are at least this far apart; every job's own files are written when it
        finishes, and the summary once more at the end).

    Returns
    -------
    BatchReport

    Raises
    ------
    InputError
        Bad manifest, options or output directory. Failing jobs never raise.
    """
    start = time.perf_counter()
    if engine not in ENGINES:
        raise InputError(f"--engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    if scheduler and engine != "dask":
        raise InputError("--scheduler: only with --engine dask")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers: expected an integer >= 1, got {workers!r}")
    if resume and force:
        raise InputError("--resume and --force exclude each other")
    if scheduler and workers is not None:
        warnings.warn(f"--workers {workers} is ignored with --scheduler: the cluster has its own workers",
                      ExgraspWarning, stacklevel=2)
    if not isinstance(max_attempts, int) or max_attempts < 1:
        raise InputError(f"max_attempts: expected an integer >= 1, got {max_attempts!r}")
    man = manifest if isinstance(manifest, Manifest) else load_manifest(manifest)
    out_dir = os.path.abspath(os.fspath(out))
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputError(f"--out {out}: exists and is not a directory")
    held = [n for n in ("summary.csv", "plan.json", "jobs") if os.path.exists(os.path.join(out_dir, n))]
    if held and not (resume or force):
        raise InputError(f"--out {out}: holds a batch already ({held[0]}); pass --resume to continue "
                         "it or --force to redo every job")
    os.makedirs(os.path.join(out_dir, "jobs"), exist_ok=True)
    lock = lock_out(out_dir, os.fspath(out))
    try:
        clean_tmp(out_dir)
        plan = {"format": PLAN_FORMAT, "manifest": os.path.abspath(man.source), "name": man.name,
                "jobs": [j.to_dict() for j in man.jobs]}
        write_atomic(os.path.join(out_dir, "plan.json"), dumps(plan))

        order = {j.id: i for i, j in enumerate(man.jobs)}
        summary = SummaryFile(out_dir, order, flush_interval)
        if not resume:
            for name in ("summary.csv", "summary.parquet"):
                try:
                    os.unlink(os.path.join(out_dir, name))
                except FileNotFoundError:
                    pass
        todo: list[Job] = []
        resumed = 0
        hashes: dict[str, str | None] = {}
        for job in man.jobs:
            job_dir = os.path.join(out_dir, "jobs", job.id)
            row = check_result(job, job_dir, hashes) if resume else None
            if row is None:
                todo.append(job)
            else:
                clean_tmp(job_dir)
                summary.rows[job.id] = row
                resumed += 1
        total = len(man.jobs)
        counts = {"done": resumed, "failed": 0}
        if progress is not None:
            progress(counts["done"], total, counts["failed"])

        fault = os.environ.get(FAULT_ENV) or None
        # the driver's umask: pool workers fork from a forkserver started earlier, possibly
        # under another umask, and their files must have the modes this run asks for
        umask = current_umask()
        payloads = {}
        for job in todo:
            payloads[job.id] = {
                "id": job.id, "dir": os.path.join(out_dir, "jobs", job.id), "example": job.example_path,
                "object": job.object_path, "task": job.task_path, "goal": job.goal, "beta": job.beta,
                "method": job.method, "samples": job.samples, "seed": job.seed, "at": job.at,
                "epsilon": job.epsilon, "options": job.options, "render": job.render, "fault": fault,
                "hand": job.hand,
                "umask": umask,
            }

        def finish(job: Job, record: dict[str, Any]) -> None:
            if record.get("status") != "ok" and "pid" not in record:
                # Written here: the worker died before it could write its own.
                write_atomic(os.path.join(out_dir, "jobs", job.id, "job.json"), dumps(jsonable(record)))
            summary.add(summary_row(job, record))
            counts["done"] += 1
            if record.get("status") != "ok":
                counts["failed"] += 1
            if progress is not None:
                progress(counts["done"], total, counts["failed"])

        n_workers = workers if workers is not None else (os.cpu_count() or 1)
        try:
            if todo:
                if engine == "local":
                    run_local(todo, payloads, n_workers, finish, max_attempts)
                else:
                    run_dask(todo, payloads, None if scheduler else n_workers, scheduler, finish,
                              max_attempts)
        finally:
            summary.flush()
        rows = tuple(sorted(summary.rows.values(), key=lambda r: order[r["job"]]))
        ok = sum(r["status"] == "ok" for r in rows)
        return BatchReport(out_dir, total, ok, len(rows) - ok, resumed, time.perf_counter() - start,
                           engine, None if scheduler else n_workers, rows)

    finally:
        lock.close()

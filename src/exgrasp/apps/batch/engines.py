"""The batch engines: ``local`` (a process pool, rebuilt when a worker dies) and ``dask``.

A worker that dies while running a job charges that job and every job running
beside it; the local engine then reruns each charged job alone, so a job that
kills its worker fails after ``LIMITS.attempts`` lone
runs and the jobs that only happened to share the pool with it are not failed.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...errors import ExgraspError, InputError, install_hint
from .manifest import JOB_FORMAT, Job
from .worker import one_line, run_job, worker_init

# --------------------------------------------------------------------------- engines


@dataclass(frozen=True)
class BatchReport:
    """What a batch run did.

    Attributes
    ----------
    out : str
    total, ok, failed, resumed : int
        Jobs in the manifest; finished ok (resumed included); failed; skipped by
        ``--resume`` because their result was complete.
    seconds : float
        Wall time of the run (s).
    engine : str
    workers : int or None
        Worker processes used (None: an existing Dask cluster's own).
    rows : tuple of dict
        The summary rows, in manifest order.
    """

    out: str
    total: int
    ok: int
    failed: int
    resumed: int
    seconds: float
    engine: str
    workers: int | None
    rows: tuple[dict[str, Any], ...]

    def to_dict(self) -> dict[str, Any]:
        """The one-line JSON the CLI prints."""
        return {"jobs": self.total, "ok": self.ok, "failed": self.failed, "resumed": self.resumed,
                "seconds": round(self.seconds, 3), "engine": self.engine, "workers": self.workers,
                "summary": os.path.join(self.out, "summary.csv")}


def _crash_record(job: Job, attempts: int, how: str) -> dict[str, Any]:
    return {"format": JOB_FORMAT, "job": job.id, "status": "failed", "seconds": 0.0,
            "error": f"a worker process died while running this job, {attempts} time(s) "
                     f"({how}: killed, out of memory, or a crash in native code)",
            "warnings": "", "example_quality": None, "guaranteed_quality": None,
            "force_closure": None}


def run_local(jobs: list[Job], payloads: dict[str, dict], workers: int,
               finish: Callable[[Job, dict], None], max_attempts: int) -> None:
    import multiprocessing
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    if ctx.get_start_method() == "forkserver":
        ctx.set_forkserver_preload(["exgrasp.apps.batch.worker", "exgrasp.apps.pipeline", "exgrasp.regions",
                                    "exgrasp.regions.file"])
    pending = deque(jobs)
    crashes = dict.fromkeys(payloads, 0)  # times a job was running when its pool broke
    idle_breaks = 0
    while pending:
        n = max(1, min(workers, len(pending)))
        started = ctx.Value("i", 0)  # workers that got as far as worker_init
        executor = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=worker_init,
                                       initargs=(started,))
        inflight: dict[Any, Job] = {}
        crashed: list[Job] = []
        broken = False
        try:
            while pending or inflight:
                while pending and len(inflight) < n and not (crashed or broken):
                    job = pending[0]
                    # A job that was running when a pool broke runs alone: if it breaks the
                    # pool again, no other job is charged.
                    if inflight and (crashes[job.id] or any(crashes[j.id] for j in inflight.values())):
                        break
                    try:
                        fut = executor.submit(run_job, payloads[job.id])
                    except BrokenProcessPool:
                        broken = True
                        break
                    pending.popleft()
                    inflight[fut] = job
                if not inflight:
                    break
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in done:
                    job = inflight.pop(fut)
                    try:
                        record = fut.result()
                    except BrokenProcessPool:
                        crashed.append(job)
                    else:
                        finish(job, record)
                if (crashed or broken) and not inflight:
                    break
        except BaseException:
            # Ctrl-C or an error in the driver: stop the workers now rather than after their jobs.
            procs = getattr(executor, "_processes", None) or {}
            for proc in list(procs.values()):
                proc.terminate()
            executor.shutdown(wait=True, cancel_futures=True)
            raise
        executor.shutdown(wait=True, cancel_futures=True)
        if (crashed or broken) and started.value == 0:
            raise ExgraspError(
                "the local engine's worker processes die while starting, before any job: when "
                "run_batch is called from a script, call it under `if __name__ == \"__main__\":` "
                "(worker processes import the main module)"
            )
        idle_breaks = idle_breaks + 1 if broken and not crashed else 0
        if idle_breaks >= max_attempts:
            raise ExgraspError("the local process pool keeps breaking before it runs a job; "
                               "try --engine dask or fewer --workers")
        retry = []
        for job in crashed:
            crashes[job.id] += 1
            if crashes[job.id] >= max_attempts:
                finish(job, _crash_record(job, crashes[job.id], "the local process pool broke"))
            else:
                retry.append(job)
        # Charged jobs go to the back, where they run one at a time.
        pending.extend(retry)


def run_dask(jobs: list[Job], payloads: dict[str, dict], workers: int | None,
              scheduler: str | None, finish: Callable[[Job, dict], None], max_attempts: int) -> None:
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            f"--engine dask: dask.distributed is not installed; {install_hint('dask')}"
        ) from None
    import contextlib
    import logging
    import uuid

    token = uuid.uuid4().hex[:8]
    with contextlib.ExitStack() as stack:
        # For the LocalCluster's scheduler (an existing one keeps its own settings): a worker
        # holds one job at a time, so a dying worker charges only the job it was running.
        stack.enter_context(dask.config.set({"distributed.scheduler.allowed-failures": max_attempts - 1,
                                             "distributed.scheduler.worker-saturation": 1.0}))
        if scheduler:
            try:
                client = stack.enter_context(Client(scheduler, timeout="20s"))
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"--scheduler {scheduler}: cannot connect ({one_line(exc)})") from None
        else:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None, silence_logs=logging.CRITICAL,
                # no dashboard; its HTTP endpoints on a free loopback port, not *:8787
                scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            ))
            client = stack.enter_context(Client(cluster))
        futures = {}
        for job in jobs:
            fut = client.submit(run_job, payloads[job.id], key=f"exgrasp-{job.id}-{token}", pure=False)
            futures[fut] = job
        for fut in as_completed(list(futures)):
            job = futures.pop(fut)
            try:
                record = fut.result()
            except Exception as exc:  # noqa: BLE001 - recorded as the job's failure
                if type(exc).__name__ == "KilledWorker":
                    tries = getattr(exc, "allowed_failures", max_attempts - 1) + 1
                    record = _crash_record(job, tries, "Dask KilledWorker")
                else:
                    record = dict(_crash_record(job, 1, "Dask"), error=f"Dask: {one_line(exc)}")
            finish(job, record)
            fut.release()


def lock_out(out_dir: str, name: str) -> Any:
    """Hold an exclusive lock on ``out_dir`` (released when this process ends, even by SIGKILL)."""
    fh = open(os.path.join(out_dir, ".batch.lock"), "a+")  # noqa: SIM115 - held for the whole run
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return fh
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise InputError(f"--out {name}: another exgrasp batch is running in this directory") from None
    return fh

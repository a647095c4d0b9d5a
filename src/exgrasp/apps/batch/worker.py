"""One batch job, run in a worker process: :func:`run_job`, and the fault injection for tests.

Fault injection: when the environment variable ``EXGRASP_BATCH_FAULT`` is a
comma-separated list of ``PATTERN`` or ``PATTERN@MARKER`` in the driver, a worker
that starts a job whose id matches the shell pattern ``PATTERN`` kills itself with
SIGKILL; with ``@MARKER`` only if it can create the file ``MARKER`` (so only the first
time).
"""

from __future__ import annotations

import glob
import math
import os
import socket
import time
import warnings
from collections.abc import Callable
from typing import Any

from ...errors import ExgraspError
from ...formats.atomic import write_atomic
from ...formats.jsonfile import dumps
from . import handjob
from .manifest import JOB_FORMAT

# --------------------------------------------------------------------------- the job, in a worker


def _fault(spec: str | None, job_id: str) -> None:
    """Test hook: SIGKILL this process when ``job_id`` matches (see the module docstring)."""
    if not spec:
        return
    import fnmatch

    for item in spec.split(","):
        pattern, _, marker = item.strip().partition("@")
        if not pattern or not fnmatch.fnmatchcase(job_id, pattern):
            continue
        if marker:
            try:
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                continue
            os.close(fd)
        break
    else:
        return
    import signal

    kill = getattr(signal, "SIGKILL", None)
    if kill is None:  # pragma: no cover - Windows
        os._exit(137)
    os.kill(os.getpid(), kill)


def clean_tmp(job_dir: str) -> None:
    for stale in glob.glob(os.path.join(glob.escape(job_dir), ".*.tmp")):
        try:
            os.unlink(stale)
        except FileNotFoundError:
            pass


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if isinstance(exc, ExgraspError):
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def job_qualities(example_quality: Any, guaranteed_quality: Any) -> tuple[float, float | None]:
    """Qualities as ``regions.json`` stores them -> summary values (null example quality: inf)."""
    eq = math.inf if example_quality is None else float(example_quality)
    gq = None if guaranteed_quality is None else float(guaranteed_quality)
    return eq, gq


def run_job(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one job in this process and write its ``regions.json`` and ``job.json``.

    Never raises for a failing job: the error is recorded.

    Parameters
    ----------
    payload : dict
        ``id``, ``dir`` (absolute job directory), ``example``, ``object``,
        ``task`` (loadable specs), ``goal``, ``beta``, ``method``, ``samples``,
        ``seed``, ``at``, ``epsilon``, ``options``, ``render``, ``fault`` and
        optionally ``umask`` (the driver's, set in this process before writing).

    Returns
    -------
    dict
        The ``job.json`` record: ``job``, ``status`` (``ok``/``failed``),
        ``seconds`` (wall time of the run), ``error``, ``warnings``,
        ``example_quality``, ``guaranteed_quality``, ``force_closure``, ``host``,
        ``pid``; an ``ok`` job also ``areas`` (per contact) and ``empty_regions``
        (the indices of the contacts whose region is empty).
    """
    _fault(payload.get("fault"), payload["id"])
    if payload.get("umask") is not None:  # the driver's: this process may have forked from
        os.umask(int(payload["umask"]))   # a forkserver started under another (issue 11)
    job_dir = payload["dir"]
    os.makedirs(job_dir, exist_ok=True)
    clean_tmp(job_dir)
    # Files left by an earlier run of this job id are replaced atomically, never removed
    # first: the same id means the same description, and a rerun (a lost Dask result, a
    # retry) must not open a window in which a finished job has no result on disk.
    record: dict[str, Any] = {"format": JOB_FORMAT, "job": payload["id"], "status": "failed",
                              "seconds": 0.0, "error": "", "warnings": "", "example_quality": None,
                              "guaranteed_quality": None, "force_closure": None,
                              "host": socket.gethostname(), "pid": os.getpid(),
                              **handjob.empty_columns()}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            from ..pipeline import run_regions

            kwargs: dict[str, Any] = {"at": payload["at"], "epsilon": payload["epsilon"]}
            if payload.get("options"):
                kwargs["extra_options"] = dict(payload["options"])
            if _accepts_render(run_regions):
                kwargs["render"] = bool(payload.get("render", False))
            summary = run_regions(
                payload["example"], payload["object"], payload["task"], payload["goal"],
                payload["beta"], payload["method"], payload["samples"], payload["seed"], job_dir,
                **kwargs,
            )
        except Exception as exc:  # noqa: BLE001 - every failure is recorded, none stops the batch
            record["error"] = one_line(exc)
        else:
            eq, gq = job_qualities(summary["example_quality"], summary["guaranteed_quality"])
            record.update(example_quality=eq, guaranteed_quality=gq,
                          force_closure=bool(summary["force_closure"]),
                          areas=[float(a) for a in summary["areas"]],
                          empty_regions=[int(n) for n in summary["empty_regions"]])
            try:
                if payload.get("hand"):  # a hand job: hand fit on the regions just written
                    record.update(handjob.run_hand(payload["hand"], job_dir, payload["seed"]))
            except Exception as exc:  # noqa: BLE001 - recorded like a regions failure
                record["error"] = one_line(exc)
            else:
                record["status"] = "ok"
    record["seconds"] = time.perf_counter() - start
    messages = []
    for w in caught:
        text = " ".join(str(w.message).split())
        if text and text not in messages:
            messages.append(text)
    record["warnings"] = "; ".join(messages)
    if record["status"] != "ok":
        for name in ("regions.json", "handgrasps.json"):
            try:
                os.unlink(os.path.join(job_dir, name))
            except FileNotFoundError:
                pass
    write_atomic(os.path.join(job_dir, "job.json"), dumps(jsonable(record)))
    return record


def jsonable(record: dict[str, Any]) -> dict[str, Any]:
    out = dict(record)
    for key in ("example_quality", "guaranteed_quality"):
        if isinstance(out.get(key), float) and not math.isfinite(out[key]):
            out[key] = None if math.isnan(out[key]) else "inf"
    return out


def _accepts_render(fn: Callable[..., Any]) -> bool:
    import inspect

    try:
        return "render" in inspect.signature(fn).parameters
    except (TypeError, ValueError):  # pragma: no cover
        return False


def worker_init(started: Any) -> None:
    """Local pool worker set-up: count this worker as started; exit when the driver is gone.

    A driver killed with SIGKILL cannot shut its pool down; without the watch its
    workers would wait for work forever.
    """
    import multiprocessing
    import threading
    from multiprocessing.connection import wait

    with started.get_lock():
        started.value += 1

    parent = multiprocessing.parent_process()
    if parent is None or parent.sentinel is None:  # pragma: no cover
        return

    def watch() -> None:
        wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="exgrasp-parent-watch", daemon=True).start()

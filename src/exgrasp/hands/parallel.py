"""Hand fits across worker processes: ``exgrasp hand fit --workers N``.

The tries of one fit are numbered 0, 1, 2, ...; try ``j`` draws its targets from its own
random stream, ``numpy.random.default_rng([seed, j])``, so what a try yields depends on the
seed and ``j`` only, never on which worker ran it or when. The parent hands out chunks of
:data:`CHUNK` consecutive tries to ``N`` worker processes and reads the outcomes back in
try order, exactly as the one-process fit counts them: tries are counted until ``count``
grasps are found or ``max_tries`` tries are counted, and ``tried``, ``found`` and the
rejection reasons are those of the counted tries (tries that workers ran beyond them are
discarded; ``timings["computed"]`` says how many tries ran in all).

Hence the same seed gives the same grasps for every ``N >= 2``. ``N = 1`` is
:func:`~exgrasp.hands.fit.fit_hand_grasps` in this process, one stream for the whole fit
(the fit of earlier versions): going from 1 to 2 workers changes which grasps are found,
not how they are checked.

Each worker is a fresh process (the ``forkserver`` start method where there is one, else
``spawn``: MuJoCo models neither pickle nor survive ``fork`` safely), which rebuilds the
scene from the hand and the object once (:func:`~exgrasp.hands.fit.prepare_fit`) and runs
:func:`~exgrasp.hands.fit.fit_try`, the same try and the same certificate from MuJoCo's
actual contacts as the one-process fit. BLAS runs on one thread in every worker
(``OMP_NUM_THREADS`` etc. set to 1 for the process, and ``threadpoolctl``).

Errors: a worker's :class:`~exgrasp.errors.ExgraspError` is raised again in the parent
(same type, same one-line message); any other exception, or a worker that dies, raises one
:class:`WorkerError` that names the worker, the tries and the original error. On every
exit (result, error, ``KeyboardInterrupt``) the workers are terminated and joined before
the call returns: no process outlives the call (the forkserver, where used, is
multiprocessing's own helper and ends with the parent).
"""

from __future__ import annotations

import contextlib
import io
import multiprocessing
import os
import pickle
import queue
import signal
import time
import traceback
import types
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..errors import ArgumentError, ExgraspError
from .fit import IK_ITERATIONS, FitResult, HandGrasp, check_fit_inputs, fit_hand_grasps, fit_try, prepare_fit
from .model import Hand
from .upstream import Family, ObjectMesh, single_threaded_blas, use_kernel

CHUNK = 2
"""Tries per task handed to a worker (a try takes 15-50 ms; a task's round trip well under 1)."""
AHEAD = 2
"""Tasks queued per worker, so that none waits for the parent between tasks."""
POLL = 0.2
"""Seconds between checks that every worker is still alive while waiting for results."""
ORPHAN_CHECK = 1.0
"""Seconds an idle worker waits for a task before it checks that its parent is alive
(a parent killed by SIGKILL cannot terminate its workers; they exit by themselves)."""
JOIN = 5.0
"""Seconds a terminated worker is given to exit before it is killed."""
PRELOAD = (__name__, "mujoco", "exgrasp.hands.scene", "exgrasp.sim.scene", "scipy.optimize",
           "scipy.spatial", "trimesh")
"""Modules the forkserver imports once (those the fit imports on first use included)."""
BLAS_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
            "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


class WorkerError(RuntimeError):
    """A worker process of a parallel fit failed (not on bad input): one line naming the
    worker, its tries and the original error; ``remote_traceback`` holds the worker's."""

    def __init__(self, message: str, remote_traceback: str = "") -> None:
        super().__init__(message)
        self.remote_traceback = remote_traceback


def try_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of try ``index`` of a parallel fit with ``seed``."""
    return np.random.default_rng([seed, index])


def fit_with_workers(
    family: Family,
    regions: tuple[Any, ...],
    hand: Hand,
    obj: ObjectMesh,
    count: int,
    *,
    workers: int = 1,
    source: str = "<regions>",
    seed: int = 0,
    max_tries: int | None = None,
    iterations: int = IK_ITERATIONS,
    progress: Callable[[int], None] | None = None,
) -> FitResult:
    """:func:`~exgrasp.hands.fit.fit_hand_grasps` with its tries split across ``workers``
    processes (module docstring: streams, order, errors, shutdown).

    Parameters
    ----------
    workers : int
        Worker processes; 1 runs the one-process fit here (no process is started).
    progress : callable or None
        Called in this process with the number of grasps found so far, after each one.

    Returns
    -------
    FitResult
        As the one-process fit's; ``timings``: ``setup`` the slowest worker's set-up, ``ik``,
        ``collision``, ``certify`` summed over every try the workers ran (seconds of the
        workers' wall clocks), ``cpu`` the workers' CPU time (s: set-up and tries, counted
        or not), ``computed`` the number of tries run, ``workers``, and ``total`` this
        call's wall time (s), worker start included.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ArgumentError("workers", f"expected an integer >= 1, got {workers!r}")
    if workers == 1:
        return fit_hand_grasps(family, regions, hand, obj, count, source=source, seed=seed,
                               max_tries=max_tries, iterations=iterations, progress=progress)
    tries = max_tries if max_tries is not None else 20 * count
    empty = check_fit_inputs(family, regions, hand, obj, source)
    if empty:
        return FitResult((), count, 0, {}, {}, empty)
    t0 = time.perf_counter()
    payload = _dumps((family, regions, hand, obj, source, iterations))
    with _Pool(workers, payload, seed) as pool:
        result = _collect(pool, count, tries, progress)
    result.timings["total"] = time.perf_counter() - t0
    return result


def _collect(pool: _Pool, count: int, tries: int, progress: Callable[[int], None] | None
             ) -> FitResult:
    timings = {"setup": 0.0, "ik": 0.0, "collision": 0.0, "certify": 0.0, "cpu": 0.0, "computed": 0.0,
               "workers": float(pool.size)}
    found: list[HandGrasp] = []
    rejected: Counter[str] = Counter()
    done: dict[int, list[HandGrasp | str]] = {}
    next_task = 0  # first try not yet handed out
    next_count = 0  # first try not yet counted
    in_flight = 0
    while len(found) < count and next_count < tries:
        while in_flight < AHEAD * pool.size and next_task < tries:
            stop = min(next_task + CHUNK, tries)
            pool.submit(next_task, stop)
            next_task, in_flight = stop, in_flight + 1
        kind, start, body, spent = pool.receive()
        if kind == "ready":
            timings["setup"] = max(timings["setup"], spent["setup"])
            timings["cpu"] += spent["cpu"]
            continue
        in_flight -= 1
        done[start] = body
        for key in ("ik", "collision", "certify", "cpu"):
            timings[key] += spent[key]
        timings["computed"] += len(body)
        while next_count in done and len(found) < count and next_count < tries:
            outcomes = done.pop(next_count)
            for outcome in outcomes:
                if len(found) >= count or next_count >= tries:
                    break
                next_count += 1
                if isinstance(outcome, str):
                    rejected[outcome] += 1
                    continue
                found.append(outcome)
                if progress is not None:
                    progress(len(found))
    return FitResult(tuple(found), count, next_count, dict(rejected), timings)


class _Pool:
    """``size`` worker processes fed chunks of tries through one queue; results come back
    through another. Used as a context manager: leaving it terminates and joins them."""

    def __init__(self, size: int, payload: bytes, seed: int) -> None:
        self.size = size
        ctx = _context()
        self.tasks: Any = ctx.Queue()
        self.results: Any = ctx.Queue()
        self.procs = [ctx.Process(target=_worker_main, name=f"exgrasp-hand-fit-{w}",
                                  args=(w, payload, seed, self.tasks, self.results), daemon=True)
                      for w in range(size)]
        self.chunks: dict[int, int] = {}  # start -> stop, for the error messages

    def __enter__(self) -> _Pool:
        try:
            with _blas_env():
                for p in self.procs:
                    p.start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def submit(self, start: int, stop: int) -> None:
        self.chunks[start] = stop
        self.tasks.put((start, stop))

    def receive(self) -> tuple[str, int, Any, dict[str, float]]:
        """The next message of any worker; raises the worker's error, or WorkerError for a
        worker that died."""
        while True:
            try:
                msg = self.results.get(timeout=POLL)
            except queue.Empty:
                for w, p in enumerate(self.procs):
                    if p.exitcode is not None:
                        raise WorkerError(f"hand fit: worker {w} of {self.size} exited with code "
                                          f"{p.exitcode} before the fit was done") from None
                continue
            kind, w, start, body, spent = msg
            if kind != "error":
                return kind, start, body, spent
            where = ("while setting up" if start < 0
                     else f"on tries {start}-{self.chunks.get(start, start + 1) - 1}")
            exc, text, remote = body
            if isinstance(exc, ExgraspError):
                raise exc
            raise WorkerError(f"hand fit: worker {w} of {self.size} failed {where}: {text}", remote)

    def close(self) -> None:
        for p in self.procs:
            if p.pid is not None and p.exitcode is None:
                p.terminate()
        deadline = time.monotonic() + JOIN
        for p in self.procs:
            if p.pid is None:
                continue
            p.join(max(0.0, deadline - time.monotonic()))
            if p.exitcode is None:  # pragma: no cover - a worker that ignores SIGTERM
                p.kill()
                p.join()
        for q in (self.tasks, self.results):
            q.close()
            q.cancel_join_thread()


def _context() -> Any:
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        # imported once in the server, so that each worker starts in milliseconds
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - platforms without fork


@contextlib.contextmanager
def _blas_env() -> Iterator[None]:
    """BLAS thread counts of 1 in the environment that started processes inherit."""
    saved = {k: os.environ.get(k) for k in BLAS_ENV}
    os.environ.update({k: "1" for k in BLAS_ENV})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def mapping_proxy(items: dict) -> types.MappingProxyType:
    """A read-only view of ``items`` (how a pickled read-only mapping is rebuilt)."""
    return types.MappingProxyType(items)


def _reduce_mappingproxy(mp: types.MappingProxyType) -> tuple[Any, tuple[dict]]:
    return mapping_proxy, (dict(mp),)


def _dumps(obj: Any) -> bytes:
    """Pickle the fit's inputs; read-only mappings (a grasp's posture) go as dicts."""
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = {types.MappingProxyType: _reduce_mappingproxy}
    pickler.dump(obj)
    return buf.getvalue()


def _worker_main(w: int, payload: bytes, seed: int, tasks: Any, results: Any) -> None:
    """A worker: build the fit's set-up once, then run chunks of tries until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # ^C is the parent's to handle
    parent = os.getppid()
    start = -1
    try:
        # the numpy membership path: a fresh process would import numba and load the
        # compiled kernel first (0.4-0.8 s of CPU per worker and fit), and on these small
        # hand-fit batches the numpy path is as fast (20 tries: 0.21 s of CPU against 0.25)
        with single_threaded_blas(), use_kernel(False):
            t0, c0 = time.perf_counter(), time.process_time()
            family, regions, hand, obj, source, iterations = pickle.loads(payload)
            setup = prepare_fit(family, regions, hand, obj, source, iterations)
            results.put(("ready", w, -1, None, {"setup": time.perf_counter() - t0,
                                                 "cpu": time.process_time() - c0}))
            while True:
                try:
                    task = tasks.get(timeout=ORPHAN_CHECK)
                except queue.Empty:
                    if os.getppid() != parent:  # the parent died without terminating us
                        return
                    continue
                if task is None:  # pragma: no cover - the parent terminates its workers
                    return
                start, stop = task
                spent = {"ik": 0.0, "collision": 0.0, "certify": 0.0}
                c0 = time.process_time()
                body = [fit_try(setup, try_rng(seed, j), spent) for j in range(start, stop)]
                spent["cpu"] = time.process_time() - c0
                results.put(("done", w, start, body, spent))
    except BaseException as exc:  # reported to the parent, which raises it
        text = f"{type(exc).__name__}: {exc}".splitlines()[0]
        err: Any = None
        if isinstance(exc, ExgraspError):
            try:  # sent only if it survives the trip (an exception with extra arguments may not)
                pickle.loads(pickle.dumps(exc))
                err = exc
            except Exception:
                err = None
        results.put(("error", w, start, (err, text, traceback.format_exc()), {}))

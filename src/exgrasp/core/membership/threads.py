"""Threads for the compiled kernel: independent contacts decided side by side.

The kernel's loops are compiled ``nogil``, so two Python threads calling them run on
two cores. Only work that is independent by construction is split: the growth of
different contacts (:func:`~.decide.grow_all_prepared`), each on its own rows of
every array. The answer does not depend on the number of threads (tests compare 1
and 2); only the wall time does.

How many threads: the environment variable ``EXGRASP_THREADS`` (a positive
integer; 1 turns threads off), else the CPUs this process may run on, at most
:data:`MAX_THREADS`. :func:`use_threads` overrides both inside a block (tests,
benchmarks).

The worker threads are kept between calls in one pool (a thread's start costs
more than the work it would save on small calls) and forgotten in a forked child,
where they do not exist.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from ...errors import InputError

MAX_THREADS = 2
"""The most threads used by default: two halves are what was measured (the 2-core
development machine, docs/performance.md, issue 14 ninth pass). More threads may pay on more
cores, with ``EXGRASP_THREADS``; each part adds ~25 us of Python under the GIL (its kernel
call and views)."""
ENV = "EXGRASP_THREADS"

_state: dict[str, Any] = {"override": None, "pool": None, "size": 0}
_lock = threading.Lock()


def _available_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def kernel_threads() -> int:
    """Threads the kernel may use (>= 1): :func:`use_threads`, else ``EXGRASP_THREADS``, else
    the CPUs available, at most :data:`MAX_THREADS`.

    Raises
    ------
    InputError
        When ``EXGRASP_THREADS`` is set but not a positive integer.
    """
    if _state["override"] is not None:
        return int(_state["override"])
    text = os.environ.get(ENV, "").strip()
    if text:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise InputError(f"environment variable {ENV}: expected a positive integer "
                             f"(1: no threads), got {text!r}")
        return value
    return max(1, min(MAX_THREADS, _available_cpus()))


@contextlib.contextmanager
def use_threads(count: int) -> Iterator[None]:
    """Use ``count`` threads (>= 1) inside the block, whatever ``EXGRASP_THREADS`` says."""
    if int(count) < 1:
        raise ValueError(f"use_threads: expected count >= 1, got {count}")
    old = _state["override"]
    _state["override"] = int(count)
    try:
        yield
    finally:
        _state["override"] = old


def _pool(workers: int) -> ThreadPoolExecutor:
    with _lock:
        pool = _state["pool"]
        if pool is None or _state["size"] < workers:
            if pool is not None:
                pool.shutdown(wait=False)
            pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="exgrasp-kernel")
            _state["pool"], _state["size"] = pool, workers
        return pool


def _forget_pool() -> None:
    """In a forked child: the parent's worker threads were not copied, so neither is the pool."""
    global _lock
    _state["pool"], _state["size"] = None, 0
    _lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def run_all(calls: Sequence[Callable[[], Any]]) -> list[Any]:
    """The results of ``calls`` (functions of no argument), in order: the first on this
    thread, the others on the pool's threads at the same time.

    Every call is waited for before this returns or raises (the first call's exception
    if it raised one, else another's), so none is left writing into the caller's arrays;
    only an interrupt of that wait itself (a second Ctrl-C) can cut it short.
    Where the pool takes no work (the interpreter shutting down), every call runs here,
    one after another.
    """
    if len(calls) <= 1:
        return [c() for c in calls]
    futures: list[Future] = []
    try:
        pool = _pool(len(calls) - 1)
        for c in calls[1:]:
            futures.append(pool.submit(c))
    except RuntimeError:  # "cannot schedule new futures after interpreter shutdown"
        pass
    here = [calls[0], *calls[1 + len(futures):]]  # what the pool did not take
    done: list[Any] = []
    error: BaseException | None = None
    for c in here:
        try:
            done.append(c())
        except BaseException as exc:  # noqa: BLE001 - re-raised below, after the others end
            done.append(None)
            error = exc if error is None else error
    waited: list[Any] = []
    for f in futures:
        try:
            waited.append(f.result())
        except BaseException as exc:  # noqa: BLE001 - the first one is re-raised
            waited.append(None)
            error = exc if error is None else error
    if error is not None:
        raise error
    return [done[0], *waited, *done[1:]]


def split_evenly(n: int, parts: int) -> list[tuple[int, int]]:
    """``[start, stop)`` ranges covering ``range(n)`` in at most ``parts`` nonempty pieces of
    sizes differing by at most one (the first ones larger)."""
    parts = max(1, min(int(parts), int(n)))
    base, extra = divmod(int(n), parts)
    out, start = [], 0
    for k in range(parts):
        stop = start + base + (1 if k < extra else 0)
        out.append((start, stop))
        start = stop
    return out

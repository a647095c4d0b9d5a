"""BLAS on one thread while many small products run (threads only cost at these sizes)."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

_local = threading.local()


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run BLAS on one thread inside the block (re-entrant; a no-op without threadpoolctl).

    The membership products are GEMMs with inner dimension 6; OpenBLAS threads
    make them up to 30 times slower on a busy machine.
    """
    if getattr(_local, "depth", 0):
        _local.depth += 1
        try:
            yield
        finally:
            _local.depth -= 1
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional speed-up
        limiter: contextlib.AbstractContextManager = contextlib.nullcontext()
    else:
        limiter = threadpool_limits(1, user_api="blas")
    _local.depth = 1
    try:
        with limiter:
            yield
    finally:
        _local.depth = 0

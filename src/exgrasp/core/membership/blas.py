"""BLAS on one thread while many small products run (threads only cost at these sizes)."""

from __future__ import annotations

import contextlib
import sys
import threading
from collections.abc import Iterator

_local = threading.local()
_cache: dict = {}


def _controller():  # noqa: ANN202
    """threadpoolctl's view of the loaded BLAS libraries, or None without threadpoolctl.

    Finding the libraries costs about 1 ms (every shared object of the process
    is inspected), 100 times the limit itself, so the controller is kept and
    found again only when modules were imported since (a new extension may
    bring its own BLAS; a missed one would only run threaded, not wrongly).
    """
    key = len(sys.modules)
    if _cache.get("key") != key:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # pragma: no cover - optional speed-up
            _cache["controller"] = None
        else:
            _cache["controller"] = ThreadpoolController()
        _cache["key"] = len(sys.modules)
    return _cache["controller"]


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
    controller = _controller()
    limiter: contextlib.AbstractContextManager = (
        contextlib.nullcontext() if controller is None
        else controller.limit(limits=1, user_api="blas"))
    _local.depth = 1
    try:
        with limiter:
            yield
    finally:
        _local.depth = 0

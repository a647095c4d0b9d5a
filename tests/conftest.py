"""Shared test configuration: hypothesis profiles and the ``slow`` marker.

* ``ci`` (the default, ``make test``): few examples, derandomized (the same
  examples every run), no deadline;
* ``long`` (``EXGRASP_LONG=1``, ``make test-long``): many random examples.

Tests marked ``slow`` run only under ``EXGRASP_LONG=1`` or when ``-m`` selects
them explicitly; otherwise they are deselected (not skipped).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

LONG = os.environ.get("EXGRASP_LONG", "") not in ("", "0")

settings.register_profile(
    "ci", max_examples=20, deadline=None, derandomize=True, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "long", max_examples=200, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile("long" if LONG else "ci")


def pytest_collection_modifyitems(config, items):  # noqa: ANN001 - pytest hook
    if LONG or config.getoption("markexpr", ""):
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]

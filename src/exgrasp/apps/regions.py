"""The options of ``exgrasp regions``: which path a run takes and what each path accepts.

The runs themselves are :func:`exgrasp.apps.pipeline.run_regions` (3-D) and
:func:`exgrasp.apps.pipeline.run_planar_regions` (planar, issue 4).
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError


def is_planar_run(example: str, object_spec: str) -> bool:
    """Whether ``exgrasp regions`` takes the planar path: a planar example or an outline object."""
    from ..formats.planar import is_planar_example
    from ..formats.polygon import is_outline_spec

    return is_planar_example(example) or is_outline_spec(object_spec)


def check_planar_options(method: str, at: str, connected: bool = False) -> None:
    """Refuse the options a planar run does not have: ``--connected``, ``--method project``,
    ``--at vertices`` (an :class:`~exgrasp.errors.InputError` naming the option)."""
    if connected:
        raise InputError("--connected: only for 3-D examples and objects, not planar ones")
    if method != "sample":
        raise InputError(f"--method {method}: planar regions are computed by sampling the outline only")
    if at != "area":
        raise InputError(f"--at {at}: planar candidates are evenly spaced along the outline; "
                         "use the default --at area")


def region_options(method: str, wrench_samples: int | None = None,
                   construction: str = "certified", connected: bool = False,
                   radius: float | None = None) -> dict[str, Any]:
    """The method options :func:`exgrasp.regions.compute_regions` takes for a 3-D run:
    ``wrench_samples`` and ``construction`` for ``project``, ``connected`` and its neighbour
    ``radius`` (m, finite and > 0, else an :class:`~exgrasp.errors.InputError`)."""
    extra: dict[str, Any] = ({"wrench_samples": wrench_samples, "construction": construction}
                             if method == "project" else {})
    if connected:
        extra["connected"] = True
        if radius is not None:
            if not (0 < radius < float("inf")):
                raise InputError(f"--radius: expected a finite number > 0 (m), got {radius}")
            extra["radius"] = radius
    return extra

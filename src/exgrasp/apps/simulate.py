"""``exgrasp simulate``: grasps drawn from regions.json, run in MuJoCo (issue 12).

:func:`simulate_paths` says what is read and where the results go,
:func:`run_simulate` runs the grasps with the guarantee's force budget and writes
``simulate.json`` and ``simulate.png``. Needs the ``[sim]`` extra.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any


def simulate_paths(regions_file: str, out: str | None = None) -> tuple[str, str]:
    """``(regions.json, output directory)`` for ``exgrasp simulate REGIONS [--out OUT]``:
    the ``regions.json`` in a directory, and the directory of that file without ``out``.

    Raises :class:`exgrasp.sim.MissingExtraError` (an ``ExgraspError``) without MuJoCo.
    """
    from ..sim import require_mujoco

    require_mujoco()
    src = os.path.join(regions_file, "regions.json") if os.path.isdir(regions_file) else regions_file
    if out is None:
        out = os.path.dirname(os.path.abspath(src))
    return src, out


def run_simulate(src: str, out: str, count: int = 100, seed: int = 0, compare: str | None = None,
                 mass: float = 0.1, method: str = "auto",
                 progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Simulate ``count`` grasps drawn from ``src`` (and as many random ones with
    ``compare="random"``) holding an object of ``mass`` kg; write ``out/simulate.json`` and
    ``out/simulate.png``. Returns the ``simulate.json`` data
    (:mod:`exgrasp.sim.report`); ``progress`` gets the grasps simulated so far.
    """
    from ..sim.protocol import SimParams
    from ..sim.report import write_results
    from ..sim.run import simulate

    res = simulate(src, count=count, seed=seed, compare=compare, params=SimParams(mass=mass),
                   method=method, progress=progress)
    return write_results(res, out)


def simulate_summary(data: dict[str, Any], out: str) -> str:
    """The line ``exgrasp simulate`` prints: the hold rates and the file written."""
    from ..sim.report import summary_line

    return f"{summary_line(data)}; wrote {os.path.join(out, 'simulate.json')}"

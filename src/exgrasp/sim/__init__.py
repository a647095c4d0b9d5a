"""Physics check in MuJoCo: do grasps drawn from the regions hold the object?

Modules: :mod:`~exgrasp.sim.scene` (the object as a free body of convex
pieces), :mod:`~exgrasp.sim.forces` (finger forces from the budgeted LP),
:mod:`~exgrasp.sim.fingers` (the pluggable finger model), :mod:`~exgrasp.sim.protocol`
(task directions, ramp, hold criteria, one grasp-direction run) and
:mod:`~exgrasp.sim.report` (``simulate.json`` and ``simulate.png``).
See ``docs/simulation.md``. ``mujoco`` is imported only when a simulation runs:
``import exgrasp.sim`` works without the ``[sim]`` extra.
"""

from __future__ import annotations

import importlib
from typing import Any

from exgrasp.errors import ExgraspError

SIM_HINT = "pip install -e '.[sim]'"


class MissingExtraError(ExgraspError):
    """The ``[sim]`` extra (MuJoCo) is not installed."""


def require_mujoco() -> Any:
    """The ``mujoco`` module, or :class:`MissingExtraError` with the install hint."""
    try:
        import mujoco
    except ImportError as exc:
        raise MissingExtraError(
            f"simulation needs MuJoCo, which is not installed ({exc}); install it with: {SIM_HINT}"
        ) from None
    return mujoco


_EXPORTS = {
    "simulate": "run",
    "SimParams": "protocol",
    "ObjectInfo": "scene",
    "add_object": "scene",
    "convex_pieces": "scene",
}

__all__ = sorted(_EXPORTS) + ["MissingExtraError", "SIM_HINT", "require_mujoco"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'exgrasp.sim' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)

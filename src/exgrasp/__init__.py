"""exgrasp: many-contact grasp families from one example.

Implements N. S. Pollard, "Closure and Quality Equivalence for Efficient
Synthesis of Grasps from Examples": from one example grasp, contact regions such
that every grasp with one contact in each region is force-closure, partial
force-closure, or at least ``beta`` times as good as the example.

The names below are imported on first use, so ``import exgrasp`` is cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "ContactModel": "core.contact",
    "contact_wrenches": "core.contact",
    "tangent_basis": "core.contact",
    "Grasp": "core.grasp",
    "Task": "core.task",
    "ball_task": "core.task",
    "gravity_task": "core.task",
    "rotation_task": "core.task",
    "polytope_task": "core.task",
    "Hull": "core.hull",
    "quality": "core.quality",
    "quality_lp": "core.quality",
    "quality_from_hull": "core.quality",
    "is_force_closure": "core.quality",
    "assess": "core.quality",
    "QualityReport": "core.quality",
    "qualities": "core.quality_many",
    "assess_many": "core.quality_many",
    "Family": "core.family",
    "GOALS": "core.family",
    "ObjectMesh": "mesh.objects",
    "load_object": "mesh.load",
    "builtin_object": "mesh.builtin",
    "Regions": "regions",
    "compute_regions": "regions",
    "draw_grasps": "regions.draw",
    "verify_grasps": "regions.draw",
    "save_regions": "regions.file",
    "load_regions": "regions.file",
    "builtin_example": "mesh.examples",
    "ExgraspError": "errors",
    "InputError": "errors",
    "DegenerateExampleError": "errors",
    "ExgraspWarning": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


_SUBMODULES = ("io",)
"""Submodules reachable as attributes without their own import (``exgrasp.io.load_grasp``)."""


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'exgrasp' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)

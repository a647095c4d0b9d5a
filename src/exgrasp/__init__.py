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
    "ContactModel": "contact",
    "contact_wrenches": "contact",
    "tangent_basis": "contact",
    "Grasp": "grasp",
    "Task": "task",
    "ball_task": "task",
    "gravity_task": "task",
    "rotation_task": "task",
    "polytope_task": "task",
    "Hull": "hull",
    "quality": "quality",
    "quality_lp": "quality",
    "quality_from_hull": "quality",
    "is_force_closure": "quality",
    "assess": "quality",
    "QualityReport": "quality",
    "qualities": "quality_many",
    "assess_many": "quality_many",
    "Family": "family",
    "GOALS": "family",
    "ObjectMesh": "objects",
    "load_object": "objects",
    "builtin_object": "objects",
    "Regions": "regions",
    "compute_regions": "regions",
    "draw_grasps": "draw",
    "verify": "draw",
    "builtin_example": "examples",
    "ExgraspError": "errors",
    "InputError": "errors",
    "DegenerateExampleError": "errors",
    "ExgraspWarning": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'exgrasp' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)

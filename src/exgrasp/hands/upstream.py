"""Every exgrasp name the hands package uses, imported here and nowhere else in it.

One place to change when the modules move (issue 10: ``grasp``, ``contact``,
``family``, ``quality`` go to ``core/``; ``objects`` to ``mesh/``; ``results`` to
``regions/file.py``; ``render`` to ``pictures/``; ``io`` stays as the re-export of
``formats/``). Top-level names (``exgrasp.Grasp`` ...) are taken from the package, whose
lazy exports survive the move. Heavy modules (the renderer, the regions file) are
imported when first used.
"""

from __future__ import annotations

from typing import Any

from .. import ContactModel, Family, Grasp, ObjectMesh, builtin_object, load_object
from ..io import dumps, grasp_to_dict, posture_from_dict, read_json, write_atomic


def quality(wrenches: Any, task: Any) -> float:
    """:func:`exgrasp.quality.quality` (``from exgrasp import quality`` may give the module)."""
    from ..quality import quality as q

    return q(wrenches, task)


def load_regions(path: str) -> Any:
    """:func:`exgrasp.results.load_regions` (a ``RegionsFile``)."""
    from ..results import load_regions as load

    return load(path)


def renderer() -> Any:
    """The renderer module (:mod:`exgrasp.render`): ``Spheres``, ``render_scene``,
    ``region_scene``, ``compose``, ``trim_rows``, ``save_png``."""
    from .. import render

    return render


def sim_scene() -> Any:
    """:mod:`exgrasp.sim.scene` (issue 12): ``add_object``, ``convex_pieces``."""
    from ..sim import scene

    return scene


__all__ = ["ContactModel", "Family", "Grasp", "ObjectMesh", "builtin_object", "dumps",
           "grasp_to_dict", "load_object", "load_regions", "posture_from_dict", "quality",
           "read_json", "renderer", "sim_scene", "write_atomic"]

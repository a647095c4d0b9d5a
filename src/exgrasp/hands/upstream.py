"""Every exgrasp name the hands package uses, imported here and nowhere else in it.

The hands package sits beside ``pictures`` and ``sim``: it uses ``core`` (grasps,
families, quality), ``mesh`` (objects), ``formats`` (JSON, atomic files) and
``regions`` (the regions file). Heavy modules (the renderer, the regions file, the
MuJoCo scene) are imported when first used.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from ..core.contact import ContactModel
from ..core.family import Family
from ..core.grasp import Grasp
from ..core.membership.blas import single_threaded_blas
from ..core.membership.decide import decide_membership
from ..core.membership.kernel import use_kernel
from ..formats.atomic import write_atomic
from ..formats.grasp import grasp_to_dict, posture_from_dict
from ..formats.jsonfile import dumps, read_json
from ..mesh.builtin import builtin_object
from ..mesh.closest import closest_points
from ..mesh.load import load_object
from ..mesh.objects import ObjectMesh
from ..tol import LIMITS, PHYSICS, TOL


def quality(wrenches: Any, task: Any) -> float:
    """:func:`exgrasp.core.quality.quality`: ``Q`` of the wrenches (eq. 15)."""
    from ..core.quality import quality as q

    return q(wrenches, task)


def assess(wrenches: Any, task: Any) -> Any:
    """:func:`exgrasp.core.quality.assess`: ``Q`` and force closure (a ``QualityReport``)."""
    from ..core.quality import assess as a

    return a(wrenches, task)


def ball_task(radius: float = 1.0) -> Any:
    """:func:`exgrasp.core.task.ball_task`: the ball of ``radius`` in wrench space (6-D)."""
    from ..core.task import ball_task as b

    return b(radius)


def load_regions(path: str) -> Any:
    """:func:`exgrasp.regions.file.load_regions` (a ``RegionsFile``)."""
    from ..regions.file import load_regions as load

    return load(path)


def renderer() -> Any:
    """The renderer's functions (:mod:`exgrasp.pictures`): ``Spheres``, ``render_scene``,
    ``region_scene``, ``compose``, ``trim_rows``, ``save_png``."""
    from ..pictures.compose import compose, save_png, trim_rows
    from ..pictures.render import Spheres, render_scene
    from ..pictures.scene import region_scene

    return SimpleNamespace(Spheres=Spheres, render_scene=render_scene, region_scene=region_scene,
                           compose=compose, trim_rows=trim_rows, save_png=save_png)


def pictures3d() -> Any:
    """What ``hands.scene3d`` draws with: ``region_scene``, ``scene_to_trimesh``,
    ``srgb_to_linear``, ``unit_sphere``, ``Frame``, ``crease_normals``, ``to_hex``,
    ``viewer_data``, ``viewer_page``."""
    from ..pictures.glb import scene_to_trimesh, srgb_to_linear
    from ..pictures.palette import to_hex
    from ..pictures.render import Frame, crease_normals, unit_sphere
    from ..pictures.scene import region_scene
    from ..pictures.viewer import viewer_data, viewer_page

    return SimpleNamespace(region_scene=region_scene, scene_to_trimesh=scene_to_trimesh,
                           srgb_to_linear=srgb_to_linear, unit_sphere=unit_sphere, Frame=Frame,
                           crease_normals=crease_normals, to_hex=to_hex, viewer_data=viewer_data,
                           viewer_page=viewer_page)


def sim_scene() -> Any:
    """:mod:`exgrasp.sim.scene` (issue 12): ``add_object``, ``convex_pieces``."""
    from ..sim import scene

    return scene


__all__ = ["assess", "ball_task", "ContactModel", "decide_membership", "Family", "Grasp", "ObjectMesh",
           "builtin_object", "closest_points", "dumps",
           "grasp_to_dict", "load_object", "load_regions", "pictures3d", "posture_from_dict", "quality",
           "read_json", "renderer", "sim_scene", "single_threaded_blas", "LIMITS", "PHYSICS", "TOL",
           "use_kernel", "write_atomic"]

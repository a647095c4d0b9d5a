"""The hands package's one door to the rest of exgrasp (:mod:`exgrasp.hands.upstream`)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import exgrasp.hands.upstream as U
from exgrasp.core.quality import quality as core_quality
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.examples import builtin_example

HANDS = Path(U.__file__).parent


def test_every_exported_name_exists() -> None:
    for name in U.__all__:
        assert getattr(U, name) is not None, name


def test_quality_is_the_core_quality() -> None:
    w = builtin_example("mug-5-hard").extremes()[0]
    for task in (ball_task(1.0), gravity_task()):
        assert U.quality(w, task) == core_quality(w, task)


def test_assess_and_ball_task_are_the_core_ones() -> None:
    from exgrasp.core.quality import assess

    w = builtin_example("mug-5-hard").extremes()[0]
    t = U.ball_task(2.0)
    assert (t.kind, t.dim, t.radius) == ("ball", 6, 2.0)
    a, b = U.assess(w, U.ball_task()), assess(w, ball_task(1.0))
    assert (a.quality, a.force_closure, a.rank, a.facets) == (b.quality, b.force_closure, b.rank, b.facets)


def test_lazy_doors_give_the_real_functions() -> None:
    from exgrasp.pictures import compose, glb, palette, render, scene, viewer

    r = U.renderer()
    assert (r.Spheres, r.render_scene, r.region_scene) == (render.Spheres, render.render_scene,
                                                           scene.region_scene)
    assert (r.compose, r.trim_rows, r.save_png) == (compose.compose, compose.trim_rows, compose.save_png)
    p = U.pictures3d()
    assert (p.scene_to_trimesh, p.srgb_to_linear, p.to_hex) == (glb.scene_to_trimesh, glb.srgb_to_linear,
                                                                palette.to_hex)
    assert (p.viewer_data, p.viewer_page, p.Frame) == (viewer.viewer_data, viewer.viewer_page, render.Frame)
    pytest.importorskip("mujoco", reason="the sim scene needs the sim extra (mujoco)")
    import exgrasp.sim.scene

    assert U.sim_scene() is exgrasp.sim.scene


def test_load_regions_reads_the_regions_file(cylinder_regions) -> None:
    from exgrasp.regions.file import load_regions

    a, b = U.load_regions(str(cylinder_regions)), load_regions(str(cylinder_regions))
    assert (a.source, a.beta, a.guaranteed_quality) == (b.source, b.beta, b.guaranteed_quality)
    for ra, rb in zip(a.regions, b.regions, strict=True):
        np.testing.assert_array_equal(ra.positions, rb.positions)


def test_no_other_hands_module_imports_exgrasp_beyond_errors() -> None:
    """What the module docstring promises: outside upstream.py, the hands modules import from
    the rest of exgrasp only ``exgrasp.errors`` (their siblings are fine)."""
    offenders = []
    for path in sorted(HANDS.glob("*.py")):
        if path.name == "upstream.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 and node.module != "errors":
                offenders.append(f"{path.name}:{node.lineno} from {'.' * node.level}{node.module}")
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith(
                    "exgrasp") and node.module != "exgrasp.errors":
                offenders.append(f"{path.name}:{node.lineno} from {node.module}")
    assert offenders == []

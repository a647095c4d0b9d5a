"""exgrasp.apps.draw: grasps drawn from a 3-D, planar or space result file and checked
against the guarantee, called directly. Every drawn grasp's quality is recomputed here
by the LP form of Definition 5 (:func:`exgrasp.core.quality.quality_lp`), which shares
nothing with the hull code the file's guarantee came from."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.apps.draw import Drawn, draw_from_file, load_drawable, verify_drawn, write_lines
from exgrasp.apps.pipeline import run_planar_regions, run_regions
from exgrasp.apps.space import run_space
from exgrasp.core.quality import quality_lp
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.grasp import GRASP_FORMAT, grasp_from_dict

LP_RTOL = 1e-7
"""The LP (HiGHS) and the hull agree to this relative tolerance."""


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    root = tmp_path_factory.mktemp("draw")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "gravity", "quality", 0.8,
                "sample", 800, 0, str(root / "r"), render=False)
    run_planar_regions("builtin:disk-4-frictionless", "builtin:disk", "ball", "quality", 0.8,
                       300, str(root / "p"), plots=False)
    with pytest.warns(ExgraspWarning, match="not certified"):  # depth 0: pieces only
        run_space("builtin:octahedron-8-hard", str(root / "s"), "gravity", depth=0)
    return {"regions": str(root / "r" / "regions.json"), "planar": str(root / "p"),
            "space": str(root / "s" / "space.json")}


def test_each_contact_is_drawn_from_its_region_and_meets_the_guarantee(results) -> None:
    drawn = draw_from_file(results["regions"], 40, seed=3)
    rf = drawn.result
    assert isinstance(drawn, Drawn) and len(drawn.grasps) == 40
    for g in drawn.grasps:
        for n, region in enumerate(rf.regions):
            assert np.any(np.all(region.positions == g.positions[n], axis=1))
    q = np.array([quality_lp(g.extremes()[0], rf.task.points) for g in drawn.grasps])
    assert np.all(q >= rf.guaranteed_quality * (1 - LP_RTOL))
    report = verify_drawn(drawn)
    assert report.all_pass and report.failures == 0
    assert_allclose(report.qualities, q, rtol=1e-7, atol=1e-12)
    assert_allclose(report.minimum, q.min(), rtol=1e-7)


def test_lines_are_grasp_files_of_the_drawn_grasps_and_seeded(results, tmp_path: Path) -> None:
    drawn = draw_from_file(results["regions"], 5, seed=11)
    lines = drawn.lines().splitlines()
    assert len(lines) == 5
    for line, g in zip(lines, drawn.grasps, strict=True):
        doc = json.loads(line)
        assert doc["format"] == GRASP_FORMAT
        assert_allclose(grasp_from_dict(doc).positions, g.positions, rtol=0, atol=1e-15)
    assert draw_from_file(results["regions"], 5, seed=11).lines() == drawn.lines()
    assert draw_from_file(results["regions"], 5, seed=12).lines() != drawn.lines()
    out = tmp_path / "s.jsonl"
    old = os.umask(0o027)
    try:
        write_lines(drawn, str(out))
    finally:
        os.umask(old)
    assert out.read_text() == drawn.lines()
    assert out.stat().st_mode & 0o777 == 0o640


def test_progress_counts_every_checked_grasp(results) -> None:
    drawn = draw_from_file(results["regions"], 30, seed=0)
    done: list[int] = []
    verify_drawn(drawn, done.append)
    assert done and done[-1] == 30 and done == sorted(done)


def test_planar_results_draw_planar_grasps(results) -> None:
    rf, _, to_dict = load_drawable(results["planar"] + "/regions.json")
    drawn = draw_from_file(results["planar"] + "/regions.json", 20, seed=1)
    assert drawn.to_dict is to_dict
    assert {json.loads(x)["format"] for x in drawn.lines().splitlines()} == {"exgrasp.grasp2d/1"}
    assert drawn.grasps[0].positions.shape[1] == 2
    report = verify_drawn(drawn)
    assert report.all_pass and report.guarantee == rf.guaranteed_quality


def test_space_results_draw_from_certified_pieces_only(results) -> None:
    drawn = draw_from_file(results["space"], 20, seed=2)
    rf = drawn.result
    assert {json.loads(x)["format"] for x in drawn.lines().splitlines()} == {GRASP_FORMAT}
    q = np.array([quality_lp(g.extremes()[0], rf.task.points) for g in drawn.grasps])
    assert np.all(q >= rf.guaranteed_quality * (1 - LP_RTOL))
    assert verify_drawn(drawn).all_pass


def test_a_file_that_is_no_result_is_input_error_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "exgrasp.regions/1"}')
    with pytest.raises(InputError, match="bad.json"):
        draw_from_file(str(bad), 3)
    with pytest.raises(InputError, match="nosuch.json"):
        draw_from_file(str(tmp_path / "nosuch.json"), 3)

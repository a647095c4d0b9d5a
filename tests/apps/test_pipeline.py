"""The regions pipeline (3-D and planar): what it writes, and that no stale picture survives."""

from __future__ import annotations

import json
import os

import pytest

from exgrasp.apps.pipeline import PICTURES, remove_stale_pictures, run_planar_regions, run_regions


def test_planar_rerun_deletes_stale_pictures(tmp_path) -> None:
    out = str(tmp_path)
    first = run_planar_regions("builtin:disk-3-frictionless", "builtin:disk", "ball", "closure", 0.5,
                               120, out, plots=True)
    assert {os.path.basename(p) for k, p in first["files"].items() if k != "regions"} == \
        {"force_space.png", "outline.png"}
    with open(os.path.join(out, "regions.png"), "wb") as fh:  # a 3-D picture left from before
        fh.write(b"old")
    run_planar_regions("builtin:disk-3-frictionless", "builtin:disk", "ball", "closure", 0.5, 120, out,
                       plots=False)
    assert sorted(os.listdir(out)) == ["regions.json"]
    with open(os.path.join(out, "regions.json")) as fh:
        assert json.load(fh)["format"] == "exgrasp.regions2d/1"


def test_3d_rerun_deletes_stale_pictures(tmp_path) -> None:
    out = str(tmp_path)
    for name in PICTURES:
        with open(os.path.join(out, name), "wb") as fh:
            fh.write(b"old")
    summary = run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "gravity", "quality", 0.8,
                          "sample", 300, 0, out, render=False)
    assert sorted(os.listdir(out)) == ["regions.json"] and summary["pictures"] == []
    assert summary["guaranteed_quality"] == pytest.approx(0.8 * summary["example_quality"], rel=1e-12)


def test_remove_stale_pictures_leaves_other_files(tmp_path) -> None:
    (tmp_path / "outline.png").write_bytes(b"x")
    (tmp_path / "notes.txt").write_text("keep")
    remove_stale_pictures(str(tmp_path))
    remove_stale_pictures(str(tmp_path))  # nothing to delete is not an error
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]

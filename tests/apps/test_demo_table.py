"""Issue 11 item 16: the demo table shows beta, one area unit (cm^2, as the pictures' legends)
and says why the cross-object case's example contacts float in mid-air."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import exgrasp.apps.demo as demo
from exgrasp.pictures.scene import cross_object_note, fmt_area, region_scene


@pytest.fixture(scope="module")
def small_demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    by_name = {c.name: c for c in demo.CASES}
    cases = tuple(dataclasses.replace(by_name[n], samples=1500)
                  for n in ("octahedron-to-bowl", "octahedron-closure", "mug-gravity"))
    out = tmp_path_factory.mktemp("demo")
    lines: list[str] = []
    mp = pytest.MonkeyPatch()
    mp.setattr(demo, "CASES", cases)
    try:
        demo.run_demo(str(out), 20, echo=lines.append)  # at 1500 samples a bowl region may be empty
    finally:
        mp.undo()
    return out, lines


def test_item16_demo_table_has_a_beta_column_and_cm2_areas(small_demo) -> None:
    out, lines = small_demo
    header = lines[0].split()
    assert header[:7] == ["case", "example", "object", "task", "goal", "beta", "Q(G)"]
    rows = {ln.split()[0]: ln.split() for ln in lines[2:5]}
    assert rows["octahedron-to-bowl*"][5] == "0.8" and rows["mug-gravity"][5] == "0.8"
    assert rows["octahedron-closure"][5] == "-"  # the closure goal has no beta
    summary = json.loads((out / "summary.json").read_text())
    for case in summary["cases"]:
        row = rows[case["case"] + ("*" if case["note"] else "")]
        lo, hi = float(row[8]), float(row[10])
        cm2 = np.array(case["areas_m2"]) * 1e4
        np.testing.assert_allclose([lo, hi], [cm2.min(), cm2.max()], rtol=5e-3)
        # the picture's legend gives each area in the same unit, cm^2
        legend = [e.text for e in region_scene(out / case["case"] / "regions.json").legend()]
        for n, a in enumerate(case["areas_m2"]):
            if a > 0:
                assert f"area {a * 1e4:.3g} cm²" in legend[n]
    assert any("areas in cm^2, as in the legends" in ln for ln in lines)


def test_item16_basket_sized_areas_are_cm2_not_m2() -> None:
    assert fmt_area(0.0157) == "157 cm²"  # the basket's regions: m² before
    assert fmt_area(3.4e-5) == "0.34 cm²"


def test_item16_cross_object_note_in_table_summary_and_picture(small_demo) -> None:
    out, lines = small_demo
    notes = [ln for ln in lines if ln.startswith("* ")]
    assert notes == [f"* octahedron-to-bowl: {demo.CROSS_OBJECT}"]
    assert "float in mid-air" in notes[0]
    summary = {c["case"]: c for c in json.loads((out / "summary.json").read_text())["cases"]}
    assert summary["octahedron-to-bowl"]["note"] == demo.CROSS_OBJECT
    assert summary["mug-gravity"]["note"] == ""
    bowl = region_scene(out / "octahedron-to-bowl" / "regions.json")
    assert "builtin:octahedron, the object it was made for" in bowl.title
    assert "float off this one" in bowl.title
    assert "float" not in region_scene(out / "mug-gravity" / "regions.json").title
    # the note is about the example's own object, not a guess: the contacts really are off the bowl
    import trimesh

    bowl_mesh = bowl.mesh.to_trimesh()
    _, dist, _ = trimesh.proximity.closest_point(bowl_mesh, bowl.contacts)
    assert dist.max() > 0.01 * bowl.diagonal
    assert cross_object_note("builtin:mug-5-hard", "builtin:mug") == ""
    assert cross_object_note("my_grasp.json", "builtin:mug") == ""

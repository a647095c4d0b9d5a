"""exgrasp.apps.demo: ``run_demo`` on a small set of cases, called directly (the table's
columns and notes are pinned in tests/apps/test_demo_table.py). Each case's check is
redone here with a quality computed from scratch (:func:`tests.helpers.independent_quality`)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exgrasp.apps.demo as demo
from exgrasp.core.task import ball_task
from exgrasp.regions.draw import draw_grasps
from exgrasp.regions.file import load_regions
from tests.helpers import independent_quality

GOOD = dataclasses.replace(demo.CASES[0], samples=1500)
"""octahedron-ball at fewer samples."""
EMPTY = demo.DemoCase("tiny", "builtin:octahedron-8-hard", "builtin:octahedron", "ball",
                      "quality", 0.999, samples=20)
"""beta near 1 and 20 samples per contact: some region holds no sample."""


def _run(out: Path, cases: tuple, count: int) -> tuple[bool, list[str]]:
    lines: list[str] = []
    mp = pytest.MonkeyPatch()
    mp.setattr(demo, "CASES", cases)
    try:
        ok = demo.run_demo(str(out), count, echo=lines.append)
    finally:
        mp.undo()
    return ok, lines


def test_every_case_is_written_and_its_check_redone_independently(tmp_path: Path) -> None:
    ok, lines = _run(tmp_path, (GOOD,), 25)
    assert ok is True
    assert lines[-1] == (f"every drawn grasp meets its guarantee: yes (25 grasps per case); "
                         f"outputs in {tmp_path}/")
    rows = json.loads((tmp_path / "summary.json").read_text())["cases"]
    assert [r["case"] for r in rows] == [GOOD.name] and rows[0]["all_pass"] is True
    case = tmp_path / GOOD.name
    rf = load_regions(str(case / "regions.json"))
    verify = json.loads((case / "verify.json").read_text())
    assert verify["count"] == 25
    q = [independent_quality(g, ball_task()) for g in draw_grasps(rf.example, rf.regions, 25, 1)]
    assert_allclose(rows[0]["min_drawn_quality"], min(q), rtol=1e-9)
    assert_allclose(rows[0]["median_drawn_quality"], float(np.median(q)), rtol=1e-9)
    assert min(q) >= rows[0]["guaranteed_quality"] * (1 - 1e-9)
    assert_allclose(rows[0]["guaranteed_quality"], GOOD.beta * rows[0]["example_quality"],
                    rtol=1e-12)
    assert_allclose(rows[0]["example_quality"], independent_quality(rf.example, ball_task()),
                    rtol=1e-9)


def test_a_case_with_an_empty_region_fails_the_demo(tmp_path: Path) -> None:
    with pytest.warns(UserWarning):  # the empty region's reason
        ok, lines = _run(tmp_path, (EMPTY,), 10)
    assert ok is False
    assert lines[-1].startswith("every drawn grasp meets its guarantee: NO")
    row = json.loads((tmp_path / "summary.json").read_text())["cases"][0]
    assert row["empty_regions"] and row["all_pass"] is False
    assert row["min_drawn_quality"] is None and not (tmp_path / "tiny" / "verify.json").exists()
    table_row = next(ln for ln in lines if ln.startswith("tiny "))
    assert table_row.split()[-3:-1] == ["-", "-"]  # no drawn qualities

"""exgrasp.apps.space: ``exgrasp space``'s work called directly: the family, the space
regions, ``space.json`` written and the summary read back from it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

from exgrasp.apps.space import run_space, space_summary
from exgrasp.core.task import ball_task
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.grasp import load_grasp
from tests.helpers import independent_quality

EXAMPLE = "builtin:octahedron-8-hard"


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, list[str], Path]:
    out = tmp_path_factory.mktemp("space")
    lines: list[str] = []
    with pytest.warns(ExgraspWarning, match="not certified"):  # depth 0: certified pieces only
        summary = run_space(EXAMPLE, str(out), "ball", "quality", 0.8, depth=0, info=lines.append)
    return summary, lines, out


def test_summary_is_read_from_the_file_written(ran) -> None:
    summary, _, out = ran
    path = out / "space.json"
    assert summary["out"] == str(path)
    doc = json.loads(path.read_text())
    assert doc["format"].startswith("exgrasp.space/")
    assert summary == space_summary(doc, str(path))
    assert len(summary["volumes"]) == load_grasp(EXAMPLE).n_contacts


def test_guarantee_is_beta_times_the_examples_quality_by_an_independent_hull(ran) -> None:
    summary, _, _ = ran
    q = independent_quality(load_grasp(EXAMPLE), ball_task())
    assert_allclose(summary["guaranteed_quality"], 0.8 * q, rtol=1e-9)


def test_certified_pieces_lie_inside_the_outer_bound(ran) -> None:
    summary, _, _ = ran
    for cert, outer, status in zip(summary["certified_volumes"], summary["outer_bound_volumes"],
                                   summary["status"], strict=True):
        assert status in ("partial", "certified")
        assert 0 < cert
        if outer is not None:
            assert cert <= outer * (1 + 1e-9)


def test_info_says_each_stage(ran) -> None:
    _, lines, out = ran
    assert len(lines) == 3
    assert lines[0].startswith(f"family of {EXAMPLE}: 8 contacts, example quality ")
    assert lines[1].startswith("space regions of 8 contacts (depth 0): 0 ")
    assert lines[2] == f"wrote {out / 'space.json'}"


def test_space_summary_lists_empty_failed_and_missing_outer_bounds() -> None:
    contacts = [
        {"index": 0, "volume": 2.0, "status": "certified", "certified": True,
         "certified_volume": 2.0, "empty": False},
        {"index": 1, "volume": 0.0, "status": "failed", "certified": False,
         "certified_volume": 0.0, "empty": True, "outer_bound": {"volume": 5.0}},
    ]
    doc = {"guaranteed_quality": 0.5, "contacts": contacts, "note": "n", "timings": {"t": 1.0}}
    s = space_summary(doc, "x/space.json")
    assert s == {"out": "x/space.json", "guaranteed_quality": 0.5, "volumes": [2.0, 0.0],
                 "status": ["certified", "failed"], "certified": [True, False],
                 "certified_volumes": [2.0, 0.0], "outer_bound_volumes": [None, 5.0],
                 "empty_regions": [1], "failed_regions": [1], "note": "n",
                 "timings": {"t": 1.0}}


def test_bad_example_is_input_error_and_writes_nothing(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="builtin:nosuch"):
        run_space("builtin:nosuch", str(tmp_path))
    assert list(tmp_path.iterdir()) == []

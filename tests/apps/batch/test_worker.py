"""One batch job in a worker (:mod:`exgrasp.apps.batch.worker`): records, errors, files."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from exgrasp.apps.batch.worker import clean_tmp, job_qualities, jsonable, one_line, run_job
from exgrasp.errors import InputError


def _payload(tmp_path: Path, **over: object) -> dict:
    base = {"id": "job-1", "dir": str(tmp_path / "jobs" / "job-1"),
            "example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron",
            "task": "ball", "goal": "quality", "beta": 0.5, "method": "sample", "samples": 100,
            "seed": 3, "at": "area", "epsilon": None, "options": {}, "render": False,
            "fault": None, "hand": None}
    base.update(over)
    return base


def test_one_line_names_foreign_exceptions_and_joins_lines() -> None:
    assert one_line(InputError("a.json: beta:\n  expected  a number")) == "a.json: beta: expected a number"
    assert one_line(ValueError("bad\nvalue")) == "ValueError: bad value"
    assert one_line(KeyError()) == "KeyError"
    assert one_line(InputError("")) == "InputError"


def test_job_qualities_null_example_quality_is_infinite() -> None:
    assert job_qualities(None, None) == (math.inf, None)
    assert job_qualities(0.25, 0.125) == (0.25, 0.125)


def test_jsonable_writes_infinite_quality_as_text() -> None:
    out = jsonable({"example_quality": math.inf, "guaranteed_quality": math.nan, "seed": 1})
    assert out == {"example_quality": "inf", "guaranteed_quality": None, "seed": 1}


def test_clean_tmp_removes_only_hidden_tmp_files(tmp_path: Path) -> None:
    (tmp_path / ".regions.json.x.tmp").write_text("{")
    (tmp_path / "regions.json").write_text("{}")
    (tmp_path / "keep.tmp").write_text("")
    clean_tmp(str(tmp_path))
    assert sorted(os.listdir(tmp_path)) == ["keep.tmp", "regions.json"]


def test_run_job_ok_writes_regions_and_a_matching_record(tmp_path: Path) -> None:
    payload = _payload(tmp_path)
    record = run_job(payload)
    assert record["status"] == "ok", record["error"]
    assert record["error"] == "" and record["job"] == "job-1" and record["pid"] == os.getpid()
    doc = json.loads((Path(payload["dir"]) / "regions.json").read_text())
    on_disk = json.loads((Path(payload["dir"]) / "job.json").read_text())
    assert on_disk == json.loads(json.dumps(jsonable(record)))
    # the record's numbers are those of the regions file (read independently here)
    assert record["example_quality"] == doc["example_quality"]
    assert record["guaranteed_quality"] == doc["guaranteed_quality"]
    assert record["areas"] == [c["area"] for c in doc["contacts"]]
    assert record["empty_regions"] == [n for n, c in enumerate(doc["contacts"]) if not c["samples"]]
    assert (record["hand"], record["found"]) == (None, None)


def test_run_job_failure_is_recorded_not_raised_and_leaves_no_result(tmp_path: Path) -> None:
    payload = _payload(tmp_path, example=str(tmp_path / "missing.json"))
    Path(payload["dir"]).mkdir(parents=True)
    (Path(payload["dir"]) / "regions.json").write_text("{}")  # stale, from an earlier run
    record = run_job(payload)
    assert record["status"] == "failed"
    assert record["error"] == f"{tmp_path / 'missing.json'}: no such file"
    assert record["example_quality"] is None and record["guaranteed_quality"] is None
    assert not (Path(payload["dir"]) / "regions.json").exists()
    assert json.loads((Path(payload["dir"]) / "job.json").read_text())["status"] == "failed"


def test_run_job_fault_hook_ignores_other_ids_and_used_markers(tmp_path: Path) -> None:
    """The test hook kills only a matching job; a marker that exists already disarms it."""
    marker = tmp_path / "once"
    marker.write_text("")
    payload = _payload(tmp_path, fault=f"other-*,job-*@{marker}")
    assert run_job(payload)["status"] == "ok"


@pytest.mark.parametrize(("bad", "error"), [
    ({"beta": -1.0}, "beta: expected a number > 0, got -1.0"),
    ({"task": "nope"}, "task: unknown task 'nope'; expected ball, gravity, rotation or a task JSON file"),
])
def test_run_job_bad_parameters_give_one_line_errors(tmp_path: Path, bad: dict, error: str) -> None:
    record = run_job(_payload(tmp_path, **bad))
    assert (record["status"], record["error"]) == ("failed", error)

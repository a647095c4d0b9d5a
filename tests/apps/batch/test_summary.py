"""The batch summary (:mod:`exgrasp.apps.batch.summary`): throttled rewrites, region columns."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.apps.batch import summary as S
from exgrasp.cli import main


def test_summary_rows_reach_disk_without_waiting_for_the_next_job(tmp_path: Path, manifest) -> None:
    """Rewrites are throttled, but a row that came in a burst is written by a timer."""
    jobs = manifest.jobs[:3]
    summary = S.SummaryFile(str(tmp_path), {j.id: i for i, j in enumerate(jobs)}, interval=0.3)
    record = {"status": "failed", "seconds": 0.0, "error": "x", "warnings": ""}
    summary.add(S.summary_row(jobs[0], record))  # first: written at once
    assert [r["job"] for r in B.read_summary(tmp_path / "summary.csv")] == [jobs[0].id]
    summary.add(S.summary_row(jobs[2], record))  # a burst: deferred
    summary.add(S.summary_row(jobs[1], record))
    deadline = time.monotonic() + 10
    while len(B.read_summary(tmp_path / "summary.csv")) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert [r["job"] for r in B.read_summary(tmp_path / "summary.csv")] == [j.id for j in jobs]
    summary.flush()



# Issue 11 item 14: the batch summary shows empty regions and the region areas in columns.


def _manifest(tmp_path: Path) -> Path:
    path = tmp_path / "m.json"
    path.write_text(json.dumps({
        "format": "exgrasp.batch/1", "defaults": {"samples": 300, "seed": 7},
        "jobs": [
            # a full family: no empty region
            {"example": "builtin:mug-5-hard", "object": "builtin:mug", "task": "gravity"},
            # an "ok" job whose 8 regions are all empty (the octahedron's grasp on a mug)
            {"example": "builtin:octahedron-8-hard", "object": "builtin:mug", "task": "ball"},
            # a failed job: the region columns are empty
            {"example": "missing.json", "object": "builtin:box"},
        ],
    }))
    return path


def _expected(job_dir: Path) -> tuple[int, float, float]:
    """From the job's own regions.json, read independently of the summary code."""
    doc = json.loads((job_dir / "regions.json").read_text())
    areas = [c["area"] for c in doc["contacts"]]
    empty = sum(1 for c in doc["contacts"] if len(c["samples"]) == 0)
    return empty, min(areas), max(areas)


def _check(out: Path) -> list[dict]:
    rows = B.read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "failed"]
    for row in rows[:2]:
        empty, lo, hi = _expected(out / "jobs" / row["job"])
        assert row["empty_regions"] == empty
        assert row["min_region_area"] == pytest.approx(lo, rel=1e-12, abs=0.0)
        assert row["max_region_area"] == pytest.approx(hi, rel=1e-12, abs=0.0)
    assert (rows[0]["empty_regions"], rows[1]["empty_regions"]) == (0, 8)
    assert rows[0]["min_region_area"] > 0.0
    assert rows[1]["min_region_area"] == rows[1]["max_region_area"] == 0.0
    failed = rows[2]
    assert (failed["empty_regions"], failed["min_region_area"], failed["max_region_area"]) == (
        None, None, None)
    return rows


def test_item14_batch_summary_empty_regions_and_area_columns(tmp_path: Path) -> None:
    path = _manifest(tmp_path)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as code:
        main(["-q", "batch", str(path), "--out", str(out), "--workers", "1"])
    assert code.value.code == 1  # the missing example
    header = (out / "summary.csv").read_text().splitlines()[0].split(",")
    assert {"empty_regions", "min_region_area", "max_region_area"} <= set(header)
    rows = _check(out)

    pq = pytest.importorskip("pyarrow.parquet", reason="summary.parquet is written only with pyarrow")
    table = pq.read_table(out / "summary.parquet")
    assert str(table.schema.field("empty_regions").type) == "int64"
    assert str(table.schema.field("min_region_area").type) == "double"
    got = table.to_pylist()
    for prow, crow in zip(got, rows, strict=True):
        assert prow["empty_regions"] == crow["empty_regions"]
        for key in ("min_region_area", "max_region_area"):
            if crow[key] is None:
                assert prow[key] is None
            else:
                assert math.isclose(prow[key], crow[key], rel_tol=1e-15)

    # a resumed run keeps the finished jobs and rebuilds their rows from regions.json
    with pytest.raises(SystemExit):
        main(["-q", "batch", str(path), "--out", str(out), "--workers", "1", "--resume"])
    keys = ("job", "status", "empty_regions", "min_region_area", "max_region_area")
    assert [[r[k] for k in keys] for r in _check(out)] == [[r[k] for k in keys] for r in rows]

"""Batch engines (:mod:`exgrasp.apps.batch.engines`): local pool and Dask, dying workers."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.cli import main

from .support import MANIFEST, N_JOBS, check_results, descendants, needs_proc, wait_no_strays


@needs_proc
def test_local_engine_matches_single_runs(local_run, manifest, reference) -> None:
    out, report, seen = local_run
    assert (report.total, report.ok, report.failed, report.resumed) == (N_JOBS, N_JOBS - 2, 2, 0)
    rows = check_results(out, manifest, reference)
    assert list(report.rows) == rows
    # progress: once before the first job, then once per job, failures counted as they come
    assert seen[0] == (0, N_JOBS, 0) and seen[-1] == (N_JOBS, N_JOBS, 2)
    assert [s[0] for s in seen] == list(range(N_JOBS + 1))
    plan = json.loads((out / "plan.json").read_text())
    assert [j["job"] for j in plan["jobs"]] == [j.id for j in manifest.jobs]
    pq = pytest.importorskip("pyarrow.parquet", reason="Parquet output needs pyarrow (test extra)")
    table = pq.read_table(out / "summary.parquet").to_pylist()
    assert table == rows


@needs_proc
def test_local_pool_recovers_from_dying_workers(tmp_path: Path, manifest, reference,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    once = "mug__mug-5-hard__gravity__*"
    always = "cylinder__mug-5-mu07__ball__*"
    monkeypatch.setenv("EXGRASP_BATCH_FAULT", f"{once}@{tmp_path / 'killed-once'},{always}")
    before = descendants(os.getpid())
    report = B.run_batch(MANIFEST, tmp_path / "out", workers=2)
    assert (tmp_path / "killed-once").exists()  # a worker really died
    assert (report.ok, report.failed) == (N_JOBS - 3, 3)
    check_results(tmp_path / "out", manifest, reference,
                   {always: "a worker process died while running this job, 3 time(s)"})
    assert wait_no_strays(before) == []


@needs_proc
def test_dask_engine_matches_single_runs(tmp_path: Path, manifest, reference) -> None:
    pytest.importorskip("distributed", reason="the dask engine needs the dask extra")
    before = descendants(os.getpid())
    report = B.run_batch(MANIFEST, tmp_path / "out", workers=2, engine="dask")
    assert (report.engine, report.workers, report.ok, report.failed) == ("dask", 2, N_JOBS - 2, 2)
    check_results(tmp_path / "out", manifest, reference)
    assert wait_no_strays(before) == []  # the LocalCluster and its workers are gone


@needs_proc
def test_dask_retries_a_job_whose_worker_died(tmp_path: Path, manifest, reference,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Against a scheduler given by address (a loopback LocalCluster made here)."""
    distributed = pytest.importorskip("distributed", reason="the dask engine needs the dask extra")
    import logging

    once = "hexprism__mug-5-hard__ball__*"
    always = "mug__mug-5-mu07__gravity__*"
    monkeypatch.setenv("EXGRASP_BATCH_FAULT", f"{once}@{tmp_path / 'killed-once'},{always}")
    before = descendants(os.getpid())
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}), distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=logging.CRITICAL,
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"}) as cluster:
        report = B.run_batch(MANIFEST, tmp_path / "out", engine="dask",
                             scheduler=cluster.scheduler_address)
    assert (tmp_path / "killed-once").exists()
    assert (report.workers, report.ok, report.failed) == (None, N_JOBS - 3, 3)
    check_results(tmp_path / "out", manifest, reference,
                   {always: "a worker process died while running this job, 2 time(s) (Dask KilledWorker"})
    assert wait_no_strays(before) == []


def test_dask_engine_without_dask_says_how_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"format": "exgrasp.batch/1", "jobs": [
        {"example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron"}]}))
    with pytest.raises(SystemExit) as code:
        main(["batch", str(path), "--out", str(tmp_path / "out"), "--engine", "dask"])
    assert code.value.code == 2
    assert capsys.readouterr().err == ("exgrasp: error: --engine dask: dask.distributed is not "
                                       "installed; pip install -e '.[dask]' (in the exgrasp "
                                       "checkout; .venv/bin/pip after make demo)\n")

"""The batch driver (:mod:`exgrasp.apps.batch.driver`): resume, interrupts, the output lock."""

from __future__ import annotations

import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.errors import InputError

from .support import MANIFEST, N_JOBS, check_results, descendants, needs_proc, stat


def test_resume_keeps_complete_results_and_redoes_the_rest(local_run, tmp_path: Path, manifest,
                                                           reference) -> None:
    out = tmp_path / "out"
    shutil.copytree(local_run[0], out)
    good = [j.id for j in manifest.jobs if j.id in reference]
    partial, missing, stale, older = good[0], good[5], good[10], good[15]
    text = (out / "jobs" / partial / "regions.json").read_text()
    (out / "jobs" / partial / "regions.json").write_text(text[: len(text) // 2])
    (out / "jobs" / missing / "regions.json").unlink()
    doc = json.loads((out / "jobs" / stale / "regions.json").read_text())
    doc["seed"] += 1
    (out / "jobs" / stale / "regions.json").write_text(json.dumps(doc))
    doc = json.loads((out / "jobs" / older / "regions.json").read_text())
    doc["provenance"]["exgrasp_version"] = "0.0.1"  # made by another exgrasp
    (out / "jobs" / older / "regions.json").write_text(json.dumps(doc))
    (out / "jobs" / good[1] / ".regions.json.x.tmp").write_text("{")  # left by a killed worker
    (out / "summary.csv").unlink()
    kept = {j: os.stat(out / "jobs" / j / "regions.json").st_mtime_ns for j in good
            if j not in (partial, missing, stale, older)}

    with pytest.raises(InputError, match="holds a batch already.*--resume"):
        B.run_batch(MANIFEST, out, workers=2)
    report = B.run_batch(MANIFEST, out, workers=2, resume=True)
    assert report.resumed == len(kept) == N_JOBS - 6
    assert {j: os.stat(out / "jobs" / j / "regions.json").st_mtime_ns for j in kept} == kept
    rows = check_results(out, manifest, reference)
    assert [{k: v for k, v in r.items() if k != "seconds"} for r in rows] == [
        {k: v for k, v in r.items() if k != "seconds"} for r in local_run[1].rows]


@needs_proc
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGINT"])
def test_killed_driver_then_resume_equals_an_uninterrupted_run(local_run, tmp_path: Path, manifest,
                                                               reference, sig: str) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "exgrasp.cli", "batch", str(MANIFEST), "--out", str(out),
         "--workers", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while len(glob.glob(str(out / "jobs" / "*" / "job.json"))) < 4 and proc.poll() is None:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    helpers = descendants(proc.pid)
    os.kill(proc.pid, getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    finished = glob.glob(str(out / "jobs" / "*" / "job.json"))
    assert 4 <= len(finished) < N_JOBS  # killed mid-batch
    if sig == "SIGINT":
        assert proc.returncode == 130 and "exgrasp: error: interrupted" in err
        # the summary was written on the way out; it lacks at most the one job (one worker)
        # whose files were written after the driver stopped collecting
        rows = B.read_summary(out / "summary.csv")
        assert {r["job"] for r in rows} <= {Path(f).parent.name for f in finished}
        assert len(rows) >= len(finished) - 1
    else:
        assert proc.returncode == -signal.SIGKILL
    # the pool's processes do not outlive the driver
    deadline = time.monotonic() + 15
    while any((stat(p) or ("Z",))[0] != "Z" for p in helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [p for p in helpers if (stat(p) or ("Z",))[0] != "Z"] == []

    report = B.run_batch(MANIFEST, out, workers=2, resume=True)
    assert report.resumed >= 2  # the two bad jobs come first and are always redone
    rows = check_results(out, manifest, reference)
    assert [{k: v for k, v in r.items() if k != "seconds"} for r in rows] == [
        {k: v for k, v in r.items() if k != "seconds"} for r in local_run[1].rows]


def test_two_drivers_cannot_share_an_output_directory(tmp_path: Path) -> None:
    fcntl = pytest.importorskip("fcntl", reason="the output lock uses flock (POSIX)")
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"format": "exgrasp.batch/1", "jobs": [
        {"example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron"}]}))
    (tmp_path / "out").mkdir()
    with open(tmp_path / "out" / ".batch.lock", "a+") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)  # another driver holds it
        with pytest.raises(InputError, match="another exgrasp batch is running in this directory"):
            B.run_batch(path, tmp_path / "out", workers=1)
    assert not (tmp_path / "out" / "plan.json").exists()


def test_a_script_without_a_main_guard_gets_told(tmp_path: Path) -> None:
    """Worker processes import the main module; an unguarded run_batch call must say so, not hang."""
    script = tmp_path / "unguarded.py"
    script.write_text("from exgrasp.apps.batch.driver import run_batch\n"
                      f"run_batch({str(MANIFEST)!r}, {str(tmp_path / 'out')!r}, workers=1, force=True)\n")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 1
    assert ('ExgraspError: the local engine\'s worker processes die while starting, before any job: '
            'when run_batch is called from a script, call it under `if __name__ == "__main__":`'
            in res.stderr)

"""``exgrasp batch`` on the command line: exit codes, flags, the console script, the progress bar.

The library parts have their own files under tests/apps/batch/ (manifest, engines, driver,
summary, worker, handjob).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.cli import main


def test_cli_batch_summary_exit_code_and_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "m.json"
    path.write_text(json.dumps({
        "format": "exgrasp.batch/1", "defaults": {"samples": 100},
        "jobs": [{"example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron"},
                 {"example": "missing.json", "object": "builtin:box"}],
    }))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as code:
        main(["-q", "batch", str(path), "--out", str(out), "--workers", "1"])
    assert code.value.code == 1
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert (summary["jobs"], summary["ok"], summary["failed"]) == (2, 1, 1)
    assert captured.err == f"exgrasp: check failed: 1 of 2 jobs failed; see {out / 'summary.csv'}\n"
    rows = B.read_summary(out / "summary.csv")
    assert rows[1]["error"] == f"{tmp_path / 'missing.json'}: no such file"

    first = os.stat(out / "jobs" / rows[0]["job"] / "regions.json").st_mtime_ns
    with pytest.raises(SystemExit) as code:
        main(["-q", "batch", str(path), "--out", str(out), "--workers", "1", "--force"])
    assert code.value.code == 1
    assert json.loads(capsys.readouterr().out)["resumed"] == 0
    assert os.stat(out / "jobs" / rows[0]["job"] / "regions.json").st_mtime_ns > first

    for args, message in [
        (["--resume", "--force"], "--resume and --force exclude each other"),
        (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler: only with --engine dask"),
        (["--workers", "0"], "--workers: expected an integer >= 1, got 0"),
    ]:
        with pytest.raises(SystemExit) as code:
            main(["batch", str(path), "--out", str(out), *args])
        assert code.value.code == 2
        assert capsys.readouterr().err == f"exgrasp: error: {message}\n"


def test_entry_point_runs_a_batch(tmp_path: Path) -> None:
    """The installed console script, end to end (two small jobs, with their pictures)."""
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"format": "exgrasp.batch/1", "defaults": {"samples": 100, "render": True},
                                "product": {"objects": ["builtin:octahedron"],
                                            "examples": ["builtin:octahedron-8-frictionless"],
                                            "tasks": ["ball", "gravity"]}}))
    exe = Path(sys.executable).parent / "exgrasp"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "exgrasp.cli"]
    res = subprocess.run([*cmd, "batch", str(path), "--out", str(tmp_path / "out"), "--workers", "2"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["ok"] == 2
    rows = B.read_summary(tmp_path / "out" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for r in rows:  # pictures beside the result, as `exgrasp regions` draws them
        assert (tmp_path / "out" / "jobs" / r["job"] / "regions.png").stat().st_size > 0


def test_progress_bar_on_a_terminal_only(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    from exgrasp import cli

    update, close = cli._batch_bar()
    assert update is None  # captured stderr is not a terminal
    close()
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    update, close = cli._batch_bar()
    update(3, 20, 0)  # three resumed jobs
    update(4, 20, 1)
    close()
    err = capsys.readouterr().err
    assert "batch" in err and "4/20" in err and "failed 1" in err

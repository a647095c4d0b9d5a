"""Issue 11, item 11: -v says what is done (stages, counts, timings) for space, batch and figures;
-q says nothing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from exgrasp.cli import main


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code), out, err


SECONDS = r"\(\d+\.\d+ s\)"


def test_item11_space_verbose_stages_and_quiet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["space", "builtin:octahedron-8-hard", "--depth", "0", "--out", str(tmp_path / "s")]
    code, out, err = _run(["-v", *args], capsys)
    assert code == 0
    summary = json.loads(out)
    lines = err.splitlines()
    assert "exgrasp: expected normals: each contact's own example normal" in lines
    fam = [x for x in lines if x.startswith("exgrasp: family of builtin:octahedron-8-hard: 8 contacts, ")]
    assert len(fam) == 1 and re.search(SECONDS + "$", fam[0])
    assert f"guarantee {summary['guaranteed_quality']:.6g}" in fam[0]
    reg = [x for x in lines if x.startswith("exgrasp: space regions of 8 contacts (depth 0): ")]
    assert len(reg) == 1 and re.search(SECONDS + "$", reg[0])
    for n, status in enumerate(summary["status"]):
        assert f"{n} {status}" in reg[0]
    assert f"exgrasp: wrote {summary['out']}" in lines
    code, out, err = _run(["-q", *args, "--force"], capsys)
    assert (code, err) == (0, "") and json.loads(out)["status"] == summary["status"]


def test_item11_batch_verbose_stages_and_quiet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps({
        "format": "exgrasp.batch/1", "defaults": {"samples": 100},
        "jobs": [{"example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron"},
                 {"example": "missing.json", "object": "builtin:box"}],
    }))
    args = ["batch", str(manifest), "--out", str(tmp_path / "out"), "--workers", "1"]
    code, out, err = _run(["-v", *args], capsys)
    assert code == 1  # one job fails (missing example): recorded, and said
    lines = err.splitlines()
    assert lines[0] == f"exgrasp: batch {manifest}: 2 jobs, 0 kept by --resume, 2 to run (engine local)"
    finished = [x for x in lines if x.startswith("exgrasp: job ")]
    assert [x.split(" finished")[0] for x in finished] == ["exgrasp: job 1 of 2", "exgrasp: job 2 of 2"]
    assert finished[-1].endswith("(1 failed so far)")
    done = [x for x in lines if x.startswith("exgrasp: batch done: ")]
    assert len(done) == 1
    assert re.fullmatch(r"exgrasp: batch done: 1 of 2 jobs ok, 1 failed, 0 kept by --resume "
                        r"\(\d+\.\d s\)", done[0])
    assert json.loads(out)["failed"] == 1
    # --resume: the finished job is kept, the failed one redone
    code, _, err = _run(["-v", *args, "--resume"], capsys)
    assert code == 1
    assert err.splitlines()[0].endswith(": 2 jobs, 1 kept by --resume, 1 to run (engine local)")
    # -q: the failure line only (it is the exit status's reason, not a stage line)
    code, _, err = _run(["-q", *args, "--force"], capsys)
    assert code == 1
    assert err == f"exgrasp: check failed: 1 of 2 jobs failed; see {tmp_path / 'out' / 'summary.csv'}\n"


def test_item11_figures_verbose_stages_and_quiet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "g"
    code, out, err = _run(["-v", "figures", "--fast", "--only", "7", "--out", str(out_dir)], capsys)
    assert code == 0
    lines = err.splitlines()
    assert lines[0] == f"exgrasp: making 1 figure(s) in {out_dir} (--fast)"
    assert any(x.startswith("exgrasp: figure 7: fig07.png (") for x in lines)
    assert re.fullmatch(r"exgrasp: made 1 figure\(s\) \(\d+\.\d s\); wrote " + re.escape(
        str(out_dir / "index.html")), lines[-1])
    assert json.loads(out)["figures"][0]["id"] == "7"
    code, out, err = _run(["-q", "figures", "--fast", "--only", "7", "--out", str(out_dir), "--force"],
                          capsys)
    assert (code, err) == (0, "")

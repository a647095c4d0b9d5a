"""exgrasp.formats.atomic: atomic output files with the umask's mode (issue 11 item 13)."""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from exgrasp.cli import main
from exgrasp.formats.atomic import current_umask, remove_stale_temporaries, write_atomic

UMASKS = [0o022, 0o077, 0o002]


@pytest.fixture(params=UMASKS, ids=lambda m: f"umask-{m:03o}")
def umask(request: pytest.FixtureRequest) -> Iterator[int]:
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_item13_current_umask_reads_without_changing_it(umask: int) -> None:
    assert current_umask() == umask
    assert current_umask() == umask  # unchanged by reading it


def test_item13_write_atomic_respects_the_umask(umask: int, tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    write_atomic(path, "{}\n")
    assert _mode(path) == 0o666 & ~umask
    # the same as an ordinary open() would give
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert _mode(path) == _mode(plain)
    # an existing file with another mode is replaced by one with the umask's mode
    os.chmod(path, 0o600)
    write_atomic(path, b"{}\n")
    assert _mode(path) == 0o666 & ~umask and path.read_bytes() == b"{}\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


@pytest.mark.parametrize("mask", [0o022, 0o077], ids=["umask-022", "umask-077"])
def test_item13_output_files_respect_the_umask(mask: int, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """regions.json, PNG, GLB, HTML, JSON lines, space.json, figures and batch outputs."""
    old = os.umask(mask)
    try:
        def run(*args: str) -> None:
            with pytest.raises(SystemExit) as exc:
                main(["-q", *args])
            assert exc.value.code == 0, capsys.readouterr().err
        out = tmp_path / "mug"
        run("regions", "builtin:mug-5-hard", "--object", "builtin:mug", "--task", "gravity",
            "--samples", "300", "--out", str(out))
        run("render", str(out), "--out", str(out / "again.png"), "--size", "64x64",
            "--supersample", "1", "--glb", str(out / "again.glb"))
        run("view", str(out))
        run("sample", str(out / "regions.json"), "--count", "3", "--out", str(out / "g.jsonl"))
        planar = tmp_path / "planar"
        run("regions", "builtin:disk-3-frictionless", "--object", "builtin:disk", "--samples", "200",
            "--out", str(planar))
        figs = tmp_path / "figs"
        run("figures", "--fast", "--only", "5", "--out", str(figs))
        manifest = tmp_path / "m.json"
        manifest.write_text(json.dumps({
            "format": "exgrasp.batch/1", "defaults": {"samples": 100, "render": True},
            "jobs": [{"example": "builtin:octahedron-8-frictionless",
                      "object": "builtin:octahedron"}]}))
        run("batch", str(manifest), "--out", str(tmp_path / "batch"), "--workers", "1")
    finally:
        os.umask(old)
    capsys.readouterr()
    expected = {"mug": {"regions.json", "regions.png", "regions.glb", "again.png", "again.glb",
                        "regions.html", "g.jsonl"},
                "planar": {"regions.json", "force_space.png", "outline.png"},
                "figs": {"index.html", "figures.json", "fig05.png"}}
    for sub, names in expected.items():
        assert {p.name for p in (tmp_path / sub).iterdir()} == names
    written = [p for p in tmp_path.rglob("*") if p.is_file() and p != manifest]
    batch_files = {p.name for p in written if "batch" in p.parts}
    assert {"summary.csv", "plan.json", "job.json", "regions.json", "regions.png"} <= batch_files
    wrong = {str(p.relative_to(tmp_path)): oct(_mode(p)) for p in written
             if _mode(p) != 0o666 & ~mask}
    assert wrong == {}


def test_item13_batch_workers_use_the_drivers_umask(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """The pool's workers fork from a forkserver that keeps the umask it started under."""
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps({
        "format": "exgrasp.batch/1", "defaults": {"samples": 100},
        "jobs": [{"example": "builtin:octahedron-8-frictionless", "object": "builtin:octahedron"}]}))
    for mask in (0o022, 0o077, 0o002):  # the first run may start the forkserver under 022
        old = os.umask(mask)
        try:
            with pytest.raises(SystemExit) as exc:
                main(["-q", "batch", str(manifest), "--out", str(tmp_path / f"b{mask:03o}"),
                      "--workers", "1"])
        finally:
            os.umask(old)
        assert exc.value.code == 0, capsys.readouterr().err
        files = [p for p in (tmp_path / f"b{mask:03o}").rglob("*") if p.is_file()]
        assert {"job.json", "regions.json", "summary.csv"} <= {p.name for p in files}
        assert {p.name: oct(_mode(p)) for p in files if _mode(p) != 0o666 & ~mask} == {}
    capsys.readouterr()


def test_write_atomic_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "a.json"
    write_atomic(target, "one")
    write_atomic(target, b"two")
    assert target.read_text() == "two"
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.json"]


def test_write_atomic_cleans_up_when_interrupted(tmp_path, monkeypatch):
    target = tmp_path / "a.json"
    target.write_text("old")

    def boom(fd):  # noqa: ANN001, ARG001
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def _dead_pid() -> int:
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    return int(proc.stdout)


def test_stale_temporaries_of_dead_writers_are_removed_and_others_kept(tmp_path: Path) -> None:
    target = tmp_path / "regions.json"
    dead = _dead_pid()
    stale = tmp_path / f".regions.json.{dead}.abc123.tmp"
    live = tmp_path / f".regions.json.{os.getpid()}.def456.tmp"  # a writer still running
    other = tmp_path / f".other.json.{dead}.abc123.tmp"  # another file's temporary
    unrelated = tmp_path / ".regions.json.notapid.tmp"
    for p in (stale, live, other, unrelated):
        p.write_text("partial")
    assert remove_stale_temporaries(target) == [str(stale)]
    assert not stale.exists() and live.exists() and other.exists() and unrelated.exists()
    assert remove_stale_temporaries(tmp_path / "missing" / "x.json") == []
    # write_atomic cleans up the same way before it writes
    stale.write_text("partial")
    write_atomic(target, "{}")
    assert not stale.exists() and live.exists() and target.read_text() == "{}"


def test_write_atomic_keeps_the_old_file_when_the_write_fails(tmp_path: Path, monkeypatch) -> None:
    """An exception while writing (a full disk) leaves the old content and no temporary."""
    target = tmp_path / "a.json"
    target.write_bytes(b"old")

    real_fdopen = os.fdopen

    class Failing:
        def __init__(self, fh) -> None:  # noqa: ANN001
            self.fh = fh

        def __enter__(self):  # noqa: ANN204
            return self

        def __exit__(self, *exc) -> None:  # noqa: ANN002
            self.fh.close()

        def fileno(self) -> int:
            return self.fh.fileno()

        def write(self, data: bytes) -> None:
            self.fh.write(data[: len(data) // 2])
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: Failing(real_fdopen(fd, mode)))
    with pytest.raises(OSError, match="No space left"):
        write_atomic(target, "new content")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_write_atomic_writes_text_as_utf8_and_bytes_as_given(tmp_path: Path) -> None:
    target = tmp_path / "deep" / "er" / "t.txt"  # parents are created
    write_atomic(target, "Ünïcode ✓\n")
    assert target.read_bytes() == "Ünïcode ✓\n".encode()
    write_atomic(target, b"\x00\xff")
    assert target.read_bytes() == b"\x00\xff"

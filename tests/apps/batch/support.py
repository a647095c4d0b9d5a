"""Shared helpers of the batch tests: the test manifest, process checks, result checks."""

from __future__ import annotations

import glob
import json
import os
import time
from pathlib import Path

import pytest

import exgrasp.apps.batch as B

from ...helpers import TESTS_DIR

DATA = TESTS_DIR / "data" / "batch"


MANIFEST = DATA / "manifest.json"


CORRUPT = "corrupt__mug-5-hard__gravity__*"


DEGENERATE = "cylinder__degenerate__ball__*"


N_JOBS = 20


def doc(path: str | Path) -> dict:
    """A regions.json without its timings (the only part that differs between runs)."""
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    doc.pop("timings")
    return doc


def stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of a process from /proc, or None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1])


def descendants(root: int) -> dict[int, int]:
    """Live (non-zombie) descendants of ``root``: pid -> parent pid (Linux /proc; psutil-free)."""
    parents = {}
    for entry in glob.glob("/proc/[0-9]*"):
        st = stat(int(entry.rsplit("/", 1)[1]))
        if st is not None and st[0] != "Z":
            parents[int(entry.rsplit("/", 1)[1])] = st[1]
    out, todo = {}, [root]
    while todo:
        p = todo.pop()
        for child, parent in parents.items():
            if parent == p and child not in out:
                out[child] = parent
                todo.append(child)
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def stray_processes(before: dict[int, int]) -> list[str]:
    """New live descendants of this process, except multiprocessing's per-process helpers
    (the forkserver and the resource tracker, which live as long as this process)."""
    me = os.getpid()
    out = []
    for pid, parent in descendants(me).items():
        if pid in before:
            continue
        cmd = cmdline(pid)
        helper = parent == me and ("multiprocessing.forkserver" in cmd or "resource_tracker" in cmd)
        if not helper:
            out.append(f"{pid}: {cmd[:120]}")
    return out


def wait_no_strays(before: dict[int, int], seconds: float = 15.0) -> list[str]:
    deadline = time.monotonic() + seconds
    strays = stray_processes(before)
    while strays and time.monotonic() < deadline:
        time.sleep(0.05)
        strays = stray_processes(before)
    return strays


needs_proc = pytest.mark.skipif(not os.path.isdir("/proc/self"),
                                reason="process checks read /proc (Linux only)")


def check_results(out: Path, manifest: B.Manifest, reference: dict[str, dict],
                   failed_extra: dict[str, str] | None = None) -> list[dict]:
    """Every good job identical to its single run; the two bad ones failed with their messages."""
    failed_extra = failed_extra or {}
    rows = B.read_summary(out / "summary.csv")
    assert [r["job"] for r in rows] == [j.id for j in manifest.jobs]  # one row per job, in order
    assert sorted(os.listdir(out / "jobs")) == sorted(j.id for j in manifest.jobs)
    assert glob.glob(str(out / "**" / ".*.tmp"), recursive=True) == []
    by_id = {r["job"]: r for r in rows}
    for job in manifest.jobs:
        row = by_id[job.id]
        assert (row["object"], row["example"], row["task"]) == (job.object, job.example, job.task)
        assert (row["goal"], row["beta"], row["method"], row["seed"]) == (job.goal, job.beta,
                                                                        job.method, job.seed)
        result = out / "jobs" / job.id / "regions.json"
        extra = next((msg for pat, msg in failed_extra.items() if Path(job.id).match(pat)), None)
        if job.id in reference and extra is None:
            assert row["status"] == "ok", row["error"]
            assert row["error"] == ""
            assert doc(result) == reference[job.id]  # samples, membership, areas: exact
            # Qualities are written with repr(): equal to the single run's, exactly.
            assert row["example_quality"] == reference[job.id]["example_quality"]
            assert row["guaranteed_quality"] == reference[job.id]["guaranteed_quality"]
            assert row["force_closure"] is reference[job.id]["force_closure"]
        else:
            assert row["status"] == "failed"
            assert not result.exists()
            record = json.loads((out / "jobs" / job.id / "job.json").read_text())
            assert record["status"] == "failed" and record["error"] == row["error"]
            assert row["example_quality"] is None and row["guaranteed_quality"] is None
            if extra is not None:
                assert extra in row["error"]
            elif job.id.startswith("corrupt__"):
                assert row["error"] == (f"{DATA / 'meshes' / 'corrupt.stl'}: mesh is empty: the file "
                                        "contains no triangles")
            else:
                assert row["error"].startswith("the example's wrenches do not span R^6: missing "
                                               "direction(s)")
            assert "\n" not in row["error"]
    return rows

"""Batch runs: manifests, both engines, failures recorded, worker and driver deaths, --resume."""

from __future__ import annotations

import copy
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.apps.batch import summary as S
from exgrasp.apps.pipeline import run_regions
from exgrasp.cli import main
from exgrasp.errors import InputError

from ..helpers import TESTS_DIR

DATA = TESTS_DIR / "data" / "batch"
MANIFEST = DATA / "manifest.json"
CORRUPT = "corrupt__mug-5-hard__gravity__*"
DEGENERATE = "cylinder__degenerate__ball__*"
N_JOBS = 20


# --------------------------------------------------------------------------- helpers


def _doc(path: str | Path) -> dict:
    """A regions.json without its timings (the only part that differs between runs)."""
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    doc.pop("timings")
    return doc


def _stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of a process from /proc, or None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1])


def _descendants(root: int) -> dict[int, int]:
    """Live (non-zombie) descendants of ``root``: pid -> parent pid (Linux /proc; psutil-free)."""
    parents = {}
    for entry in glob.glob("/proc/[0-9]*"):
        st = _stat(int(entry.rsplit("/", 1)[1]))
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


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _strays(before: dict[int, int]) -> list[str]:
    """New live descendants of this process, except multiprocessing's per-process helpers
    (the forkserver and the resource tracker, which live as long as this process)."""
    me = os.getpid()
    out = []
    for pid, parent in _descendants(me).items():
        if pid in before:
            continue
        cmd = _cmdline(pid)
        helper = parent == me and ("multiprocessing.forkserver" in cmd or "resource_tracker" in cmd)
        if not helper:
            out.append(f"{pid}: {cmd[:120]}")
    return out


def _wait_no_strays(before: dict[int, int], seconds: float = 15.0) -> list[str]:
    deadline = time.monotonic() + seconds
    strays = _strays(before)
    while strays and time.monotonic() < deadline:
        time.sleep(0.05)
        strays = _strays(before)
    return strays


needs_proc = pytest.mark.skipif(not os.path.isdir("/proc/self"),
                                reason="process checks read /proc (Linux only)")


@pytest.fixture(scope="module")
def manifest() -> B.Manifest:
    return B.load_manifest(MANIFEST)


@pytest.fixture(scope="module")
def reference(manifest: B.Manifest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """Single ``run_regions`` calls with each good job's parameters and seed: id -> regions doc."""
    root = tmp_path_factory.mktemp("single")
    out = {}
    for job in manifest.jobs:
        if job.id.startswith(("corrupt__", "cylinder__degenerate__")):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run_regions(job.example_path, job.object_path, job.task_path, job.goal, job.beta,
                        job.method, job.samples, job.seed, str(root / job.id), at=job.at,
                        epsilon=job.epsilon, render=False)
        out[job.id] = _doc(root / job.id / "regions.json")
    assert len(out) == N_JOBS - 2
    return out


def _check_results(out: Path, manifest: B.Manifest, reference: dict[str, dict],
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
            assert _doc(result) == reference[job.id]  # samples, membership, areas: exact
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


# --------------------------------------------------------------------------- manifests


def test_the_test_manifest_expands_to_20_jobs(manifest: B.Manifest) -> None:
    jobs = manifest.jobs
    assert len(jobs) == N_JOBS
    # explicit jobs first, then the product with objects outermost
    assert jobs[0].object == "meshes/corrupt.stl" and jobs[1].example == "examples/degenerate.json"
    assert [j.object for j in jobs[2::6]] == ["builtin:mug", "builtin:cylinder", "meshes/hexprism.obj"]
    assert [j.task for j in jobs[2:5]] == ["ball", "gravity", "tasks/tilted-gravity.json"]
    assert jobs[-1].object_path == str(DATA / "meshes" / "hexprism.obj")  # the glob, resolved
    assert jobs[-1].task_path == str(DATA / "tasks" / "tilted-gravity.json")
    assert jobs[2].object_path == "builtin:mug" and jobs[2].task_path == "ball"
    assert {j.samples for j in jobs} == {300} and {j.goal for j in jobs} == {"quality"}
    assert len({j.id for j in jobs}) == N_JOBS and len({j.seed for j in jobs}) == N_JOBS
    assert jobs[2].id.startswith("mug__mug-5-hard__ball__")


def test_ids_and_seeds_depend_on_the_description_only(tmp_path: Path) -> None:
    before = {(j.id, j.seed) for j in B.load_manifest(MANIFEST).jobs}
    moved = tmp_path / "elsewhere"
    shutil.copytree(DATA, moved)
    data = json.loads((moved / "manifest.json").read_text())
    data["jobs"].reverse()
    data["product"]["objects"].reverse()
    (moved / "manifest.json").write_text(json.dumps(data))
    assert {(j.id, j.seed) for j in B.load_manifest(moved / "manifest.json").jobs} == before
    data["defaults"]["seed"] = 8
    (moved / "manifest.json").write_text(json.dumps(data))
    after = B.load_manifest(moved / "manifest.json").jobs
    assert not {j.seed for j in after} & {s for _, s in before}
    assert not {j.id for j in after} & {i for i, _ in before}


def test_jobs_form_defaults_and_explicit_seed(tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    path.write_text(json.dumps({
        "format": "exgrasp.batch/1",
        "defaults": {"task": "gravity", "samples": 50, "beta": 0.5},
        "jobs": [
            {"example": "builtin:mug-5-hard", "object": "builtin:mug"},
            {"example": "builtin:mug-5-hard", "object": "builtin:mug", "seed": 3, "goal": "closure",
             "epsilon": 0.01, "at": "vertices", "task": "builtin:ball"},
        ],
    }))
    a, b = B.load_manifest(path).jobs
    assert (a.task, a.samples, a.beta, a.goal, a.method, a.at, a.epsilon) == (
        "gravity", 50, 0.5, "quality", "sample", "area", None)
    assert (b.seed, b.goal, b.epsilon, b.at, b.task) == (3, "closure", 0.01, "vertices", "ball")
    assert a.id != b.id
    # the derived seed is the documented function of the canonical description
    desc = {"object": "builtin:mug", "example": "builtin:mug-5-hard", "task": "gravity",
            "goal": "quality", "beta": 0.5, "method": "sample", "samples": 50, "at": "area",
            "epsilon": None, "options": {}, "base_seed": 0}
    assert B.job_identity(desc) == (a.id, a.seed)


def _mutate(data: dict, path: str, value: object) -> dict:
    data = copy.deepcopy(data)
    *parents, last = path.split("/")
    node = data
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is KeyError:
        del node[last]
    else:
        node[int(last) if isinstance(node, list) else last] = value
    return data


# (where, new value, JSON path and start of the message, the value as the message shows it
#  (quotes aside), does the JSON schema reject it too)
BAD = [
    ("format", "exgrasp.batch/2", 'format: expected "exgrasp.batch/1"', "exgrasp.batch/2", True),
    ("jobs/0/beta", -1, "jobs[0].beta: expected a finite number > 0", "-1", True),
    ("jobs/1/goal", "best", "jobs[1].goal: expected one of quality, any-task, closure", "best", True),
    ("jobs/0/object", KeyError, "jobs[0].object: expected a value (required field is missing)", "",
     True),
    ("jobs/0/sample", 10, "jobs[0].sample: unknown field", "sample", True),
    ("defaults/samples", 0, "defaults.samples: expected an integer >= 1", "0", True),
    ("product/betas", [], "product.betas: expected a non-empty list", "[]", True),
    ("product/objects/2", "meshes/*.ply", "product.objects[2]: expected a glob that matches at least "
                                          "one file", "meshes/*.ply", False),
    ("product/examples/0", "builtin:nope", "product.examples[0]: expected a built-in example",
     "builtin:nope", False),
    ("jobs/0/object", "meshes/*.stl", "jobs[0].object: expected a path (globs are allowed in product "
                                      "lists only)", "meshes/*.stl", False),
    ("jobs/1", {"example": "builtin:mug-5-hard", "object": "meshes/corrupt.stl", "task": "gravity"},
     "jobs[1]: describes the same job as jobs[0]", "corrupt__mug-5-hard__gravity__", False),
    ("jobs/0/method", "magic", "jobs[0].method: expected one of sample", "magic", False),
]


@pytest.mark.parametrize(("where", "value", "message", "shown", "in_schema"), BAD,
                         ids=[f"{b[0]}={b[1]}" for b in BAD])
def test_bad_manifests_give_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            where: str, value: object, message: str, shown: str,
                                            in_schema: bool) -> None:
    import jsonschema

    target = tmp_path / "data"
    shutil.copytree(DATA, target)
    data = _mutate(json.loads(MANIFEST.read_text()), where, value)
    path = target / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        B.load_manifest(path)
    text = str(info.value)
    assert text.startswith(f"{path}: {message}") and shown in text.split(message, 1)[1]
    with pytest.raises(SystemExit) as code:
        main(["batch", str(path), "--out", str(tmp_path / "out")])
    assert code.value.code == 2
    err = capsys.readouterr().err
    assert err == f"exgrasp: error: {text}\n"
    assert not (tmp_path / "out").exists()
    schema = json.loads((Path(B.__file__).parents[2] / "schemas" / "batch.json").read_text())
    valid = jsonschema.Draft202012Validator(schema).is_valid(data)
    if in_schema:
        assert not valid
    elif "method" not in where:  # methods are open in the schema (later issues add some)
        assert valid


def test_schema_accepts_the_test_manifest() -> None:
    import jsonschema

    schema = json.loads((Path(B.__file__).parents[2] / "schemas" / "batch.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.validate(json.loads(MANIFEST.read_text()), schema,
                        cls=jsonschema.Draft202012Validator)


# --------------------------------------------------------------------------- the engines


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, B.BatchReport, list]:
    out = tmp_path_factory.mktemp("local") / "out"
    seen = []
    report = B.run_batch(MANIFEST, out, workers=2, engine="local",
                         progress=lambda d, t, f: seen.append((d, t, f)))
    return out, report, seen


@needs_proc
def test_local_engine_matches_single_runs(local_run, manifest, reference) -> None:
    out, report, seen = local_run
    assert (report.total, report.ok, report.failed, report.resumed) == (N_JOBS, N_JOBS - 2, 2, 0)
    rows = _check_results(out, manifest, reference)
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
    before = _descendants(os.getpid())
    report = B.run_batch(MANIFEST, tmp_path / "out", workers=2)
    assert (tmp_path / "killed-once").exists()  # a worker really died
    assert (report.ok, report.failed) == (N_JOBS - 3, 3)
    _check_results(tmp_path / "out", manifest, reference,
                   {always: "a worker process died while running this job, 3 time(s)"})
    assert _wait_no_strays(before) == []


@needs_proc
def test_dask_engine_matches_single_runs(tmp_path: Path, manifest, reference) -> None:
    pytest.importorskip("distributed", reason="the dask engine needs the dask extra")
    before = _descendants(os.getpid())
    report = B.run_batch(MANIFEST, tmp_path / "out", workers=2, engine="dask")
    assert (report.engine, report.workers, report.ok, report.failed) == ("dask", 2, N_JOBS - 2, 2)
    _check_results(tmp_path / "out", manifest, reference)
    assert _wait_no_strays(before) == []  # the LocalCluster and its workers are gone


@needs_proc
def test_dask_retries_a_job_whose_worker_died(tmp_path: Path, manifest, reference,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Against a scheduler given by address (a loopback LocalCluster made here)."""
    distributed = pytest.importorskip("distributed", reason="the dask engine needs the dask extra")
    import logging

    once = "hexprism__mug-5-hard__ball__*"
    always = "mug__mug-5-mu07__gravity__*"
    monkeypatch.setenv("EXGRASP_BATCH_FAULT", f"{once}@{tmp_path / 'killed-once'},{always}")
    before = _descendants(os.getpid())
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
    _check_results(tmp_path / "out", manifest, reference,
                   {always: "a worker process died while running this job, 2 time(s) (Dask KilledWorker"})
    assert _wait_no_strays(before) == []


# --------------------------------------------------------------------------- resume and interrupts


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
    rows = _check_results(out, manifest, reference)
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
    helpers = _descendants(proc.pid)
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
    while any((_stat(p) or ("Z",))[0] != "Z" for p in helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [p for p in helpers if (_stat(p) or ("Z",))[0] != "Z"] == []

    report = B.run_batch(MANIFEST, out, workers=2, resume=True)
    assert report.resumed >= 2  # the two bad jobs come first and are always redone
    rows = _check_results(out, manifest, reference)
    assert [{k: v for k, v in r.items() if k != "seconds"} for r in rows] == [
        {k: v for k, v in r.items() if k != "seconds"} for r in local_run[1].rows]


# --------------------------------------------------------------------------- the command line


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

"""Batch runs: many objects, examples, tasks and quality levels from one manifest.

A manifest (``exgrasp.batch/1``, JSON, schema ``schemas/batch.json``) lists jobs
explicitly (``jobs``), as a Cartesian product (``product``), or both. Each job is
one :func:`exgrasp.pipeline.run_regions` call; its result goes to
``OUT/jobs/<job-id>/regions.json`` (atomically) next to ``job.json`` (status,
seconds, error, warnings), and ``OUT/summary.csv`` (and ``summary.parquet`` when
pyarrow is importable) holds one row per finished job.

Job ids and seeds are functions of the job's canonical description (its paths as
written relative to the manifest, every parameter, and the manifest's base seed),
so they do not depend on the order of the jobs, on the engine or on the machine:
a rerun, a ``--resume`` and a single ``exgrasp regions`` call with the same seed
give the same regions.

Engines: ``local`` (a :class:`concurrent.futures.ProcessPoolExecutor`; a worker
that dies breaks the pool, the finished jobs are kept and the unfinished ones are
resubmitted on a fresh pool, at most :data:`MAX_ATTEMPTS` times each) and
``dask`` (``dask.distributed``: a loopback ``LocalCluster`` or ``Client(ADDRESS)``;
the scheduler retries a job whose worker died).

A worker that dies while running a job charges that job and every job running
beside it; the local engine then reruns each charged job alone, so a job that
kills its worker fails after :data:`MAX_ATTEMPTS` lone runs and the jobs that only
happened to share the pool with it are not failed.

Fault injection for tests: when the environment variable ``EXGRASP_BATCH_FAULT``
is a comma-separated list of ``PATTERN`` or ``PATTERN@MARKER`` in the driver, a
worker that starts a job whose id matches the shell pattern ``PATTERN`` kills
itself with SIGKILL; with ``@MARKER`` only if it can create the file ``MARKER``
(so only the first time).
"""

from __future__ import annotations

import csv
import glob
import hashlib
import io as _stdio
import itertools
import json
import math
import os
import re
import socket
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ... import __version__
from ...errors import ExgraspError, ExgraspWarning, InputError
from ...formats.atomic import write_atomic
from ...formats.fields import Ctx, as_number, as_object
from ...formats.jsonfile import dumps, read_json

BATCH_FORMAT = "exgrasp.batch/1"
JOB_FORMAT = "exgrasp.batch-job/1"
PLAN_FORMAT = "exgrasp.batch-plan/1"
ENGINES: tuple[str, ...] = ("local", "dask")
MAX_ATTEMPTS = 3
"""Times a job may be running when its worker dies before that counts as the job's failure."""
MAX_JOBS = 1_000_000
"""Most jobs one manifest may expand to."""

SUMMARY_COLUMNS: tuple[str, ...] = (
    "job", "object", "example", "task", "goal", "beta", "method", "samples", "at", "seed",
    "status", "example_quality", "guaranteed_quality", "force_closure", "seconds", "error",
    "warnings",
)
"""Columns of ``summary.csv`` / ``summary.parquet``, in order."""

DEFAULTS: dict[str, Any] = {
    "task": "ball", "goal": "quality", "beta": 0.8, "method": "sample", "samples": 20000,
    "at": "area", "epsilon": None, "seed": 0, "options": {}, "render": False,
}
"""Values of the job fields a manifest's ``defaults`` and jobs leave out.

``seed`` in ``defaults`` is the base seed from which every job's seed is derived;
``seed`` in a job is that job's seed, used as is.
"""

_JOB_KEYS = {"example", "object", "task", "goal", "beta", "method", "samples", "at", "epsilon",
             "seed", "options"}
_DEFAULT_KEYS = set(DEFAULTS)
_PRODUCT_KEYS = {"objects": "object", "examples": "example", "tasks": "task", "goals": "goal",
                 "betas": "beta", "methods": "method"}
_TOP_KEYS = {"format", "jobs", "product", "defaults", "name", "description"}
_TASK_NAMES = ("ball", "gravity", "rotation")
_GLOB_CHARS = re.compile(r"[*?\[]")
_FAULT_ENV = "EXGRASP_BATCH_FAULT"


# --------------------------------------------------------------------------- jobs and manifests


@dataclass(frozen=True)
class Job:
    """One run of the method, fully specified.

    Attributes
    ----------
    id : str
        ``<object>__<example>__<task>__<hash>``: readable stems and 10 hex digits of
        the SHA-256 of the canonical description.
    object, example, task : str
        As the manifest names them: ``builtin:NAME``, a task name, or a path
        relative to the manifest (POSIX separators) or absolute.
    object_path, example_path, task_path : str
        What the worker loads: built-ins and task names as they are, files as
        absolute paths.
    goal : str
    beta : float
    method : str
    samples : int
    at : str
    epsilon : float or None
    seed : int
        The surface sampler's seed.
    options : dict
        Extra method options, passed to ``run_regions(extra_options=...)``.
    render : bool
        Ask ``run_regions`` for pictures (only where it can draw them).
    where : str
        Where the job comes from in the manifest (a JSON path), for messages.
    """

    id: str
    object: str
    example: str
    task: str
    object_path: str
    example_path: str
    task_path: str
    goal: str
    beta: float
    method: str
    samples: int
    at: str
    epsilon: float | None
    seed: int
    options: dict = field(default_factory=dict)
    render: bool = False
    where: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The job as it appears in ``plan.json``."""
        return {
            "job": self.id, "object": self.object, "example": self.example, "task": self.task,
            "goal": self.goal, "beta": self.beta, "method": self.method, "samples": self.samples,
            "at": self.at, "epsilon": self.epsilon, "seed": self.seed, "options": self.options,
            "where": self.where,
        }


@dataclass(frozen=True)
class Manifest:
    """A loaded, validated and expanded batch manifest.

    Attributes
    ----------
    source : str
        The manifest file as named.
    base_dir : str
        Absolute directory relative paths are resolved against.
    jobs : tuple of Job
        Explicit ``jobs`` first (in order), then the ``product`` in row-major order
        (objects outermost, methods innermost).
    name : str
    """

    source: str
    base_dir: str
    jobs: tuple[Job, ...]
    name: str = ""


def _canonical_json(data: Any) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _stem(spec: str) -> str:
    if spec.startswith("builtin:"):
        base = spec[len("builtin:"):]
    else:
        base = Path(spec).stem if spec not in _TASK_NAMES else spec
    return re.sub(r"[^A-Za-z0-9.-]+", "-", base).strip("-.")[:32] or "x"


def job_identity(desc: dict[str, Any]) -> tuple[str, int]:
    """Job id and seed of a canonical job description.

    Parameters
    ----------
    desc : dict
        ``object``, ``example``, ``task`` (as written, normalised), ``goal``,
        ``beta``, ``method``, ``samples``, ``at``, ``epsilon``, ``options`` and
        either ``seed`` (explicit) or ``base_seed``.

    Returns
    -------
    id : str
    seed : int
        The explicit seed, or 31 bits of SHA-256 of ``"seed:" + description``.
    """
    text = _canonical_json(desc)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    if "seed" in desc:
        seed = int(desc["seed"])
    else:
        seed = int(hashlib.sha256(b"seed:" + text.encode("utf-8")).hexdigest()[:8], 16) & 0x7FFFFFFF
    jid = f"{_stem(desc['object'])}__{_stem(desc['example'])}__{_stem(desc['task'])}__{digest[:10]}"
    return jid, seed


class _Resolver:
    """Turns names in a manifest into canonical strings and loadable paths."""

    def __init__(self, base_dir: str) -> None:
        from ...mesh.builtin import BUILTIN_OBJECTS
        from ...mesh.examples import BUILTIN_EXAMPLES

        self.base_dir = base_dir
        self.builtins = {"object": set(BUILTIN_OBJECTS), "example": set(BUILTIN_EXAMPLES)}

    def one(self, ctx: Ctx, kind: str, value: Any, allow_glob: bool) -> list[tuple[str, str]]:
        """``[(canonical, path)]`` for one manifest entry (several for a glob)."""
        if not isinstance(value, str) or not value.strip():
            what = {"object": "a mesh path or builtin:NAME", "example": "a grasp JSON path or builtin:NAME",
                    "task": "ball, gravity, rotation or a task JSON path"}[kind]
            raise ctx.fail(what, value)
        if kind == "task" and (value in _TASK_NAMES or value.startswith("builtin:")):
            name = value[len("builtin:"):] if value.startswith("builtin:") else value
            if name not in _TASK_NAMES:
                raise ctx.fail(f"a task name ({', '.join(_TASK_NAMES)}) after builtin:", value)
            return [(name, name)]
        if value.startswith("builtin:"):
            name = value[len("builtin:"):]
            if name not in self.builtins[kind]:
                raise ctx.fail(f"a built-in {kind} ({', '.join(sorted(self.builtins[kind]))})", value)
            return [(value, value)]
        full = os.path.normpath(os.path.join(self.base_dir, value))
        if _GLOB_CHARS.search(value) and not os.path.exists(full):
            if not allow_glob:
                raise ctx.fail("a path (globs are allowed in product lists only)", value)
            pattern = value if os.path.isabs(value) else os.path.join(glob.escape(self.base_dir), value)
            hits = sorted(os.path.normpath(p) for p in glob.glob(pattern, recursive=True)
                          if os.path.isfile(p))
            if not hits:
                raise ctx.fail("a glob that matches at least one file", value)
            absolute = os.path.isabs(value)
            return [(self._canonical(p, absolute), p) for p in hits]
        return [(self._canonical(full, os.path.isabs(value)), full)]

    def _canonical(self, full: str, absolute: bool) -> str:
        if absolute:
            return Path(full).as_posix()
        return Path(os.path.relpath(full, self.base_dir)).as_posix()


def _check_keys(ctx: Ctx, obj: dict, allowed: set[str]) -> None:
    for key in obj:
        if key not in allowed:
            raise InputError(f"{ctx.source}: {ctx.at(key).path}: unknown field {json.dumps(key)}; "
                             f"expected one of {', '.join(sorted(allowed))}")


def _param(c: Ctx, key: str, value: Any, goals: Sequence[str], methods: Sequence[str]) -> Any:
    """Validate the job parameter ``key`` found at ``c``; returns its canonical value."""
    if key == "goal":
        if value not in goals:
            raise c.fail(f"one of {', '.join(goals)}", value)
        return value
    if key == "method":
        if value not in methods:
            raise c.fail(f"one of {', '.join(methods)}", value)
        return value
    if key == "beta":
        return float(as_number(c, value, minimum=0.0, exclusive=True))
    if key == "samples":
        return int(as_number(c, value, minimum=1, integer=True))
    if key == "seed":
        v = as_number(c, value, minimum=0, integer=True)
        if v > 2**32 - 1:
            raise c.fail("an integer in [0, 2**32 - 1]", value)
        return int(v)
    if key == "at":
        if value not in ("area", "vertices"):
            raise c.fail("one of area, vertices", value)
        return value
    if key == "epsilon":
        return None if value is None else float(as_number(c, value, minimum=0.0, exclusive=True))
    if key == "options":
        obj = as_object(c, value)
        try:
            _canonical_json(obj)
        except ValueError:
            raise c.fail("JSON values without NaN or infinity", value) from None
        return obj
    if key == "render":
        if not isinstance(value, bool):
            raise c.fail("true or false", value)
        return value
    raise c.fail("a known field", key)  # pragma: no cover - keys are checked before


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Read, validate and expand a batch manifest.

    Parameters
    ----------
    path : str or path-like
        The ``exgrasp.batch/1`` JSON file. Relative paths inside it are relative
        to its directory.

    Returns
    -------
    Manifest

    Raises
    ------
    InputError
        One line naming the manifest, the JSON path and the offending value.
    """
    from ...core.family import GOALS
    from ...regions.base import METHODS

    source = os.fspath(path)
    data = read_json(source)
    ctx = Ctx(source)
    top = as_object(ctx, data)
    if top.get("format") != BATCH_FORMAT:
        raise ctx.at("format").fail(f'"{BATCH_FORMAT}"', top.get("format"))
    _check_keys(ctx, top, _TOP_KEYS)
    if "jobs" not in top and "product" not in top:
        raise ctx.at("jobs").fail("a list of jobs (or a product)", None)
    for key in ("name", "description"):
        if not isinstance(top.get(key, ""), str):
            raise ctx.at(key).fail("a string", top[key])
    name = top.get("name", "")
    base_dir = os.path.dirname(os.path.abspath(source))
    resolver = _Resolver(base_dir)

    defaults = dict(DEFAULTS)
    if "defaults" in top:
        dctx = ctx.at("defaults")
        given = as_object(dctx, top["defaults"])
        _check_keys(dctx, given, _DEFAULT_KEYS)
        for key, value in given.items():
            if key == "task":
                resolver.one(dctx.at("task"), "task", value, allow_glob=False)
                defaults[key] = value
            else:
                defaults[key] = _param(dctx.at(key), key, value, GOALS, METHODS)
    base_seed = defaults["seed"]
    render = defaults["render"]

    jobs: list[Job] = []
    seen: dict[str, str] = {}

    def add(spec: dict[str, tuple[str, str]], params: dict[str, Any], where: str,
            dedupe: bool) -> None:
        desc: dict[str, Any] = {k: spec[k][0] for k in ("object", "example", "task")}
        desc.update({k: params[k] for k in ("goal", "beta", "method", "samples", "at", "epsilon",
                                            "options")})
        if params.get("seed") is not None:
            desc["seed"] = params["seed"]
        else:
            desc["base_seed"] = base_seed
        jid, seed = job_identity(desc)
        if jid in seen:
            if dedupe:
                return
            raise InputError(f"{source}: {where}: describes the same job as {seen[jid]} (job {jid})")
        seen[jid] = where
        jobs.append(Job(
            id=jid, object=spec["object"][0], example=spec["example"][0], task=spec["task"][0],
            object_path=spec["object"][1], example_path=spec["example"][1],
            task_path=spec["task"][1], goal=params["goal"], beta=params["beta"],
            method=params["method"], samples=params["samples"], at=params["at"],
            epsilon=params["epsilon"], seed=seed, options=params["options"], render=render,
            where=where,
        ))

    if "jobs" in top:
        jctx = ctx.at("jobs")
        items = top["jobs"]
        if not isinstance(items, list):
            raise jctx.fail("a list of jobs", items)
        if len(items) > MAX_JOBS:
            raise jctx.fail(f"at most {MAX_JOBS} jobs", f"{len(items)} jobs")
        for i, item in enumerate(items):
            ictx = jctx.at(i)
            item = as_object(ictx, item)
            _check_keys(ictx, item, _JOB_KEYS)
            for key in ("example", "object"):
                if key not in item:
                    raise ictx.at(key).fail("a value (required field is missing)", None)
            spec = {}
            for key in ("object", "example", "task"):
                value = item.get(key, defaults["task"] if key == "task" else None)
                spec[key] = resolver.one(ictx.at(key), key, value, allow_glob=False)[0]
            params = {}
            for key in ("goal", "beta", "method", "samples", "at", "epsilon", "options"):
                params[key] = (_param(ictx.at(key), key, item[key], GOALS, METHODS) if key in item
                               else defaults[key])
            params["seed"] = (_param(ictx.at("seed"), "seed", item["seed"], GOALS, METHODS)
                              if "seed" in item else None)
            add(spec, params, f"jobs[{i}]", dedupe=False)

    if "product" in top:
        pctx = ctx.at("product")
        prod = as_object(pctx, top["product"])
        _check_keys(pctx, prod, set(_PRODUCT_KEYS))
        for key in ("objects", "examples"):
            if key not in prod:
                raise pctx.at(key).fail("a non-empty list (required field is missing)", None)
        axes: dict[str, list[Any]] = {}
        for key, single in _PRODUCT_KEYS.items():
            lctx = pctx.at(key)
            values = prod[key] if key in prod else [defaults[single]]
            if not isinstance(values, list) or not values:
                raise lctx.fail("a non-empty list", values)
            axis: list[Any] = []
            for i, value in enumerate(values):
                if single in ("object", "example", "task"):
                    for entry in resolver.one(lctx.at(i), single, value, allow_glob=True):
                        if entry not in axis:
                            axis.append(entry)
                else:
                    v = _param(lctx.at(i), single, value, GOALS, METHODS)
                    if v not in axis:
                        axis.append(v)
            axes[single] = axis
        size = math.prod(len(a) for a in axes.values())
        if size + len(jobs) > MAX_JOBS:
            raise pctx.fail(f"at most {MAX_JOBS} jobs in all", f"{size} combinations")
        fixed = {k: defaults[k] for k in ("samples", "at", "epsilon", "options")}
        for o, e, t, g, b, m in itertools.product(*(axes[k] for k in _PRODUCT_KEYS.values())):
            where = f"product (object {o[0]}, example {e[0]}, task {t[0]}, goal {g}, beta {b:g}, method {m})"
            params = dict(fixed, goal=g, beta=b, method=m, seed=None)
            add({"object": o, "example": e, "task": t}, params, where, dedupe=True)
    if not jobs:
        raise ctx.at("jobs").fail("at least one job", [])
    return Manifest(source, base_dir, tuple(jobs), name)


# --------------------------------------------------------------------------- the job, in a worker


def _fault(spec: str | None, job_id: str) -> None:
    """Test hook: SIGKILL this process when ``job_id`` matches (see the module docstring)."""
    if not spec:
        return
    import fnmatch

    for item in spec.split(","):
        pattern, _, marker = item.strip().partition("@")
        if not pattern or not fnmatch.fnmatchcase(job_id, pattern):
            continue
        if marker:
            try:
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                continue
            os.close(fd)
        break
    else:
        return
    import signal

    kill = getattr(signal, "SIGKILL", None)
    if kill is None:  # pragma: no cover - Windows
        os._exit(137)
    os.kill(os.getpid(), kill)


def _clean_tmp(job_dir: str) -> None:
    for stale in glob.glob(os.path.join(glob.escape(job_dir), ".*.tmp")):
        try:
            os.unlink(stale)
        except FileNotFoundError:
            pass


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if isinstance(exc, ExgraspError):
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _qualities(example_quality: Any, guaranteed_quality: Any) -> tuple[float, float | None]:
    """Qualities as ``regions.json`` stores them -> summary values (null example quality: inf)."""
    eq = math.inf if example_quality is None else float(example_quality)
    gq = None if guaranteed_quality is None else float(guaranteed_quality)
    return eq, gq


def run_job(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one job in this process and write its ``regions.json`` and ``job.json``.

    Never raises for a failing job: the error is recorded.

    Parameters
    ----------
    payload : dict
        ``id``, ``dir`` (absolute job directory), ``example``, ``object``,
        ``task`` (loadable specs), ``goal``, ``beta``, ``method``, ``samples``,
        ``seed``, ``at``, ``epsilon``, ``options``, ``render``, ``fault``.

    Returns
    -------
    dict
        The ``job.json`` record: ``job``, ``status`` (``ok``/``failed``),
        ``seconds`` (wall time of the run), ``error``, ``warnings``,
        ``example_quality``, ``guaranteed_quality``, ``force_closure``, ``host``,
        ``pid``.
    """
    _fault(payload.get("fault"), payload["id"])
    job_dir = payload["dir"]
    os.makedirs(job_dir, exist_ok=True)
    _clean_tmp(job_dir)
    # Files left by an earlier run of this job id are replaced atomically, never removed
    # first: the same id means the same description, and a rerun (a lost Dask result, a
    # retry) must not open a window in which a finished job has no result on disk.
    record: dict[str, Any] = {"format": JOB_FORMAT, "job": payload["id"], "status": "failed",
                              "seconds": 0.0, "error": "", "warnings": "", "example_quality": None,
                              "guaranteed_quality": None, "force_closure": None,
                              "host": socket.gethostname(), "pid": os.getpid()}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            from ..pipeline import run_regions

            kwargs: dict[str, Any] = {"at": payload["at"], "epsilon": payload["epsilon"]}
            if payload.get("options"):
                kwargs["extra_options"] = dict(payload["options"])
            if _accepts_render(run_regions):
                kwargs["render"] = bool(payload.get("render", False))
            summary = run_regions(
                payload["example"], payload["object"], payload["task"], payload["goal"],
                payload["beta"], payload["method"], payload["samples"], payload["seed"], job_dir,
                **kwargs,
            )
        except Exception as exc:  # noqa: BLE001 - every failure is recorded, none stops the batch
            record["error"] = _one_line(exc)
        else:
            eq, gq = _qualities(summary["example_quality"], summary["guaranteed_quality"])
            record.update(status="ok", example_quality=eq, guaranteed_quality=gq,
                          force_closure=bool(summary["force_closure"]))
    record["seconds"] = time.perf_counter() - start
    messages = []
    for w in caught:
        text = " ".join(str(w.message).split())
        if text and text not in messages:
            messages.append(text)
    record["warnings"] = "; ".join(messages)
    if record["status"] != "ok":
        try:
            os.unlink(os.path.join(job_dir, "regions.json"))
        except FileNotFoundError:
            pass
    write_atomic(os.path.join(job_dir, "job.json"), dumps(_jsonable(record)))
    return record


def _jsonable(record: dict[str, Any]) -> dict[str, Any]:
    out = dict(record)
    for key in ("example_quality", "guaranteed_quality"):
        if isinstance(out.get(key), float) and not math.isfinite(out[key]):
            out[key] = None if math.isnan(out[key]) else "inf"
    return out


def _accepts_render(fn: Callable[..., Any]) -> bool:
    import inspect

    try:
        return "render" in inspect.signature(fn).parameters
    except (TypeError, ValueError):  # pragma: no cover
        return False


def _worker_init(started: Any) -> None:
    """Local pool worker set-up: count this worker as started; exit when the driver is gone.

    A driver killed with SIGKILL cannot shut its pool down; without the watch its
    workers would wait for work forever.
    """
    import multiprocessing
    import threading
    from multiprocessing.connection import wait

    with started.get_lock():
        started.value += 1

    parent = multiprocessing.parent_process()
    if parent is None or parent.sentinel is None:  # pragma: no cover
        return

    def watch() -> None:
        wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="exgrasp-parent-watch", daemon=True).start()


# --------------------------------------------------------------------------- results on disk


def check_result(job: Job, job_dir: str, hashes: dict[str, str | None] | None = None
                 ) -> dict[str, Any] | None:
    """The summary row of a job whose result on disk is complete and valid, else None.

    Valid: ``regions.json`` parses with :func:`exgrasp.results.load_regions` and
    its goal, beta, method, seed, candidate placement, sample count (area
    samples), input sources, input file hashes and exgrasp version match ``job``
    and this installation.

    Parameters
    ----------
    job : Job
    job_dir : str
        The job's directory (``OUT/jobs/<job-id>``).
    hashes : dict, optional
        A cache path -> SHA-256 shared between calls (inputs are hashed once).
    """
    from ...regions.file import file_sha256, load_regions

    cache = hashes if hashes is not None else {}

    def sha(p: str) -> str | None:
        if p not in cache:
            cache[p] = file_sha256(p)
        return cache[p]

    path = os.path.join(job_dir, "regions.json")
    if not os.path.isfile(path):
        return None
    try:
        rf = load_regions(path)
    except (ExgraspError, OSError, ValueError, TypeError, KeyError):
        return None
    d = rf.data
    prov = d.get("provenance") if isinstance(d.get("provenance"), dict) else {}
    obj = d.get("object") if isinstance(d.get("object"), dict) else {}
    params = d.get("params") if isinstance(d.get("params"), dict) else {}
    try:
        ok = (
            rf.goal == job.goal and rf.beta == job.beta and d.get("method") == job.method
            and d.get("seed") == job.seed and params.get("at", "area") == job.at
            and (job.at != "area" or d.get("samples") == job.samples)
            and prov.get("example") == job.example_path and prov.get("task") == job.task_path
            and obj.get("source") == job.object_path
            and prov.get("exgrasp_version") == __version__
            and prov.get("example_sha256") == sha(job.example_path)
            and prov.get("task_sha256") == sha(job.task_path)
            and prov.get("object_sha256") == sha(job.object_path)
        )
    except OSError:
        return None
    if not ok:
        return None
    seconds = float((d.get("timings") or {}).get("total", 0.0))
    warn = ""
    rec_path = os.path.join(job_dir, "job.json")
    if os.path.isfile(rec_path):
        try:
            rec = read_json(rec_path)
        except InputError:
            rec = None
        if isinstance(rec, dict) and rec.get("job") == job.id and rec.get("status") == "ok":
            seconds = float(rec.get("seconds", seconds))
            warn = str(rec.get("warnings", ""))
    eq, gq = _qualities(d.get("example_quality"), d.get("guaranteed_quality"))
    record = {"status": "ok", "error": "", "warnings": warn, "seconds": seconds,
              "example_quality": eq, "guaranteed_quality": gq,
              "force_closure": bool(d.get("force_closure"))}
    return _row(job, record)


def _row(job: Job, record: dict[str, Any]) -> dict[str, Any]:
    return {
        "job": job.id, "object": job.object, "example": job.example, "task": job.task,
        "goal": job.goal, "beta": job.beta, "method": job.method, "samples": job.samples,
        "at": job.at, "seed": job.seed, "status": record["status"],
        "example_quality": record.get("example_quality"),
        "guaranteed_quality": record.get("guaranteed_quality"),
        "force_closure": record.get("force_closure"), "seconds": float(record.get("seconds", 0.0)),
        "error": record.get("error", ""), "warnings": record.get("warnings", ""),
    }


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_summary(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a ``summary.csv``, with numbers and booleans parsed back.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    list of dict
        One dict per row, keys :data:`SUMMARY_COLUMNS`; empty cells are None.
    """
    floats = {"beta", "example_quality", "guaranteed_quality", "seconds"}
    ints = {"samples", "seed"}
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for raw in csv.DictReader(fh):
            row: dict[str, Any] = {}
            for key, text in raw.items():
                if key in floats:
                    row[key] = float(text) if text != "" else None
                elif key in ints:
                    row[key] = int(text) if text != "" else None
                elif key == "force_closure":
                    row[key] = {"true": True, "false": False}.get(text)
                else:
                    row[key] = text
            rows.append(row)
    return rows


class _Summary:
    """Rows of finished jobs, rewritten to disk atomically.

    A finished job is on disk in the summary within ``interval`` seconds: the file
    is rewritten at once when the last rewrite is older than that, otherwise by a
    timer when it is (so a burst of short jobs costs one rewrite, and a row never
    waits for the next job to finish).
    """

    def __init__(self, out: str, order: dict[str, int], interval: float) -> None:
        import importlib.util
        import threading

        self.out = out
        self.order = order
        self.interval = interval
        self.rows: dict[str, dict[str, Any]] = {}
        self.last = -math.inf
        self.parquet = importlib.util.find_spec("pyarrow") is not None
        self._lock = threading.Lock()
        self._timer: Any = None
        self._dirty = False

    def add(self, row: dict[str, Any]) -> None:
        import threading

        with self._lock:
            self.rows[row["job"]] = row
            self._dirty = True
            wait = self.interval - (time.monotonic() - self.last)
            if wait <= 0:
                self._write()
            elif self._timer is None:
                self._timer = threading.Timer(wait, self._deferred)
                self._timer.daemon = True
                self._timer.start()

    def _deferred(self) -> None:
        with self._lock:
            self._timer = None
            if self._dirty:
                self._write()

    def flush(self) -> None:
        """Write now and stop the timer (the end of a run)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
            self._write()

    def _write(self) -> None:
        rows = sorted(self.rows.values(), key=lambda r: self.order[r["job"]])
        buf = _stdio.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(SUMMARY_COLUMNS)
        for r in rows:
            writer.writerow([_csv_value(r[c]) for c in SUMMARY_COLUMNS])
        write_atomic(os.path.join(self.out, "summary.csv"), buf.getvalue())
        if self.parquet:
            write_atomic(os.path.join(self.out, "summary.parquet"), _parquet_bytes(rows))
        self.last = time.monotonic()
        self._dirty = False


def _parquet_bytes(rows: list[dict[str, Any]]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"beta": pa.float64(), "example_quality": pa.float64(), "guaranteed_quality": pa.float64(),
             "seconds": pa.float64(), "samples": pa.int64(), "seed": pa.int64(),
             "force_closure": pa.bool_()}
    schema = pa.schema([(c, types.get(c, pa.string())) for c in SUMMARY_COLUMNS])
    table = pa.Table.from_pylist([{c: r[c] for c in SUMMARY_COLUMNS} for r in rows], schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


# --------------------------------------------------------------------------- engines


@dataclass(frozen=True)
class BatchReport:
    """What a batch run did.

    Attributes
    ----------
    out : str
    total, ok, failed, resumed : int
        Jobs in the manifest; finished ok (resumed included); failed; skipped by
        ``--resume`` because their result was complete.
    seconds : float
        Wall time of the run (s).
    engine : str
    workers : int or None
        Worker processes used (None: an existing Dask cluster's own).
    rows : tuple of dict
        The summary rows, in manifest order.
    """

    out: str
    total: int
    ok: int
    failed: int
    resumed: int
    seconds: float
    engine: str
    workers: int | None
    rows: tuple[dict[str, Any], ...]

    def to_dict(self) -> dict[str, Any]:
        """The one-line JSON the CLI prints."""
        return {"jobs": self.total, "ok": self.ok, "failed": self.failed, "resumed": self.resumed,
                "seconds": round(self.seconds, 3), "engine": self.engine, "workers": self.workers,
                "summary": os.path.join(self.out, "summary.csv")}


def _crash_record(job: Job, attempts: int, how: str) -> dict[str, Any]:
    return {"format": JOB_FORMAT, "job": job.id, "status": "failed", "seconds": 0.0,
            "error": f"a worker process died while running this job, {attempts} time(s) "
                     f"({how}: killed, out of memory, or a crash in native code)",
            "warnings": "", "example_quality": None, "guaranteed_quality": None,
            "force_closure": None}


def _run_local(jobs: list[Job], payloads: dict[str, dict], workers: int,
               finish: Callable[[Job, dict], None], max_attempts: int) -> None:
    import multiprocessing
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    if ctx.get_start_method() == "forkserver":
        ctx.set_forkserver_preload(["exgrasp.apps.batch.driver", "exgrasp.apps.pipeline", "exgrasp.regions",
                                    "exgrasp.regions.file"])
    pending = deque(jobs)
    crashes = dict.fromkeys(payloads, 0)  # times a job was running when its pool broke
    idle_breaks = 0
    while pending:
        n = max(1, min(workers, len(pending)))
        started = ctx.Value("i", 0)  # workers that got as far as _worker_init
        executor = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init,
                                       initargs=(started,))
        inflight: dict[Any, Job] = {}
        crashed: list[Job] = []
        broken = False
        try:
            while pending or inflight:
                while pending and len(inflight) < n and not (crashed or broken):
                    job = pending[0]
                    # A job that was running when a pool broke runs alone: if it breaks the
                    # pool again, no other job is charged.
                    if inflight and (crashes[job.id] or any(crashes[j.id] for j in inflight.values())):
                        break
                    try:
                        fut = executor.submit(run_job, payloads[job.id])
                    except BrokenProcessPool:
                        broken = True
                        break
                    pending.popleft()
                    inflight[fut] = job
                if not inflight:
                    break
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in done:
                    job = inflight.pop(fut)
                    try:
                        record = fut.result()
                    except BrokenProcessPool:
                        crashed.append(job)
                    else:
                        finish(job, record)
                if (crashed or broken) and not inflight:
                    break
        except BaseException:
            # Ctrl-C or an error in the driver: stop the workers now rather than after their jobs.
            procs = getattr(executor, "_processes", None) or {}
            for proc in list(procs.values()):
                proc.terminate()
            executor.shutdown(wait=True, cancel_futures=True)
            raise
        executor.shutdown(wait=True, cancel_futures=True)
        if (crashed or broken) and started.value == 0:
            raise ExgraspError(
                "the local engine's worker processes die while starting, before any job: when "
                "run_batch is called from a script, call it under `if __name__ == \"__main__\":` "
                "(worker processes import the main module)"
            )
        idle_breaks = idle_breaks + 1 if broken and not crashed else 0
        if idle_breaks >= max_attempts:
            raise ExgraspError("the local process pool keeps breaking before it runs a job; "
                               "try --engine dask or fewer --workers")
        retry = []
        for job in crashed:
            crashes[job.id] += 1
            if crashes[job.id] >= max_attempts:
                finish(job, _crash_record(job, crashes[job.id], "the local process pool broke"))
            else:
                retry.append(job)
        # Charged jobs go to the back, where they run one at a time.
        pending.extend(retry)


def _run_dask(jobs: list[Job], payloads: dict[str, dict], workers: int | None,
              scheduler: str | None, finish: Callable[[Job, dict], None], max_attempts: int) -> None:
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            "--engine dask: dask.distributed is not installed; pip install exgrasp[dask]"
        ) from None
    import contextlib
    import logging
    import uuid

    token = uuid.uuid4().hex[:8]
    with contextlib.ExitStack() as stack:
        # For the LocalCluster's scheduler (an existing one keeps its own settings): a worker
        # holds one job at a time, so a dying worker charges only the job it was running.
        stack.enter_context(dask.config.set({"distributed.scheduler.allowed-failures": max_attempts - 1,
                                             "distributed.scheduler.worker-saturation": 1.0}))
        if scheduler:
            try:
                client = stack.enter_context(Client(scheduler, timeout="20s"))
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"--scheduler {scheduler}: cannot connect ({_one_line(exc)})") from None
        else:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None, silence_logs=logging.CRITICAL,
                # no dashboard; its HTTP endpoints on a free loopback port, not *:8787
                scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            ))
            client = stack.enter_context(Client(cluster))
        futures = {}
        for job in jobs:
            fut = client.submit(run_job, payloads[job.id], key=f"exgrasp-{job.id}-{token}", pure=False)
            futures[fut] = job
        for fut in as_completed(list(futures)):
            job = futures.pop(fut)
            try:
                record = fut.result()
            except Exception as exc:  # noqa: BLE001 - recorded as the job's failure
                if type(exc).__name__ == "KilledWorker":
                    tries = getattr(exc, "allowed_failures", max_attempts - 1) + 1
                    record = _crash_record(job, tries, "Dask KilledWorker")
                else:
                    record = dict(_crash_record(job, 1, "Dask"), error=f"Dask: {_one_line(exc)}")
            finish(job, record)
            fut.release()


def _lock_out(out_dir: str, name: str) -> Any:
    """Hold an exclusive lock on ``out_dir`` (released when this process ends, even by SIGKILL)."""
    fh = open(os.path.join(out_dir, ".batch.lock"), "a+")  # noqa: SIM115 - held for the whole run
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return fh
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise InputError(f"--out {name}: another exgrasp batch is running in this directory") from None
    return fh


# --------------------------------------------------------------------------- the driver


def run_batch(
    manifest: str | os.PathLike[str] | Manifest,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    engine: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
    max_attempts: int = MAX_ATTEMPTS,
    flush_interval: float = 1.0,
) -> BatchReport:
    """Run every job of a manifest and write ``out/jobs/*/regions.json`` and ``out/summary.csv``.

    Parameters
    ----------
    manifest : path or Manifest
    out : path
        Output directory; created if missing.
    workers : int, optional
        Worker processes (default: ``os.cpu_count()``). Ignored with ``scheduler``.
    engine : {"local", "dask"}
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); dask engine only.
    resume : bool
        Keep the jobs whose result on disk is complete and valid
        (:func:`check_result`); redo the rest.
    force : bool
        Redo every job in an ``out`` that already holds a batch.
    progress : callable, optional
        ``progress(done, total, failed)``, called in this process once before the
        first job and after each job.
    max_attempts : int
        Starts of a job before a dying worker counts as its failure.
    flush_interval : float
        A finished job is in ``summary.csv`` within this many seconds (rewrites
        are at least this far apart; every job's own files are written when it
        finishes, and the summary once more at the end).

    Returns
    -------
    BatchReport

    Raises
    ------
    InputError
        Bad manifest, options or output directory. Failing jobs never raise.
    """
    start = time.perf_counter()
    if engine not in ENGINES:
        raise InputError(f"--engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    if scheduler and engine != "dask":
        raise InputError("--scheduler: only with --engine dask")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers: expected an integer >= 1, got {workers!r}")
    if resume and force:
        raise InputError("--resume and --force exclude each other")
    if scheduler and workers is not None:
        warnings.warn(f"--workers {workers} is ignored with --scheduler: the cluster has its own workers",
                      ExgraspWarning, stacklevel=2)
    if not isinstance(max_attempts, int) or max_attempts < 1:
        raise InputError(f"max_attempts: expected an integer >= 1, got {max_attempts!r}")
    man = manifest if isinstance(manifest, Manifest) else load_manifest(manifest)
    out_dir = os.path.abspath(os.fspath(out))
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputError(f"--out {out}: exists and is not a directory")
    held = [n for n in ("summary.csv", "plan.json", "jobs") if os.path.exists(os.path.join(out_dir, n))]
    if held and not (resume or force):
        raise InputError(f"--out {out}: holds a batch already ({held[0]}); pass --resume to continue "
                         "it or --force to redo every job")
    os.makedirs(os.path.join(out_dir, "jobs"), exist_ok=True)
    lock = _lock_out(out_dir, os.fspath(out))
    try:
        _clean_tmp(out_dir)
        plan = {"format": PLAN_FORMAT, "manifest": os.path.abspath(man.source), "name": man.name,
                "jobs": [j.to_dict() for j in man.jobs]}
        write_atomic(os.path.join(out_dir, "plan.json"), dumps(plan))

        order = {j.id: i for i, j in enumerate(man.jobs)}
        summary = _Summary(out_dir, order, flush_interval)
        if not resume:
            for name in ("summary.csv", "summary.parquet"):
                try:
                    os.unlink(os.path.join(out_dir, name))
                except FileNotFoundError:
                    pass
        todo: list[Job] = []
        resumed = 0
        hashes: dict[str, str | None] = {}
        for job in man.jobs:
            job_dir = os.path.join(out_dir, "jobs", job.id)
            row = check_result(job, job_dir, hashes) if resume else None
            if row is None:
                todo.append(job)
            else:
                _clean_tmp(job_dir)
                summary.rows[job.id] = row
                resumed += 1
        total = len(man.jobs)
        counts = {"done": resumed, "failed": 0}
        if progress is not None:
            progress(counts["done"], total, counts["failed"])

        fault = os.environ.get(_FAULT_ENV) or None
        payloads = {}
        for job in todo:
            payloads[job.id] = {
                "id": job.id, "dir": os.path.join(out_dir, "jobs", job.id), "example": job.example_path,
                "object": job.object_path, "task": job.task_path, "goal": job.goal, "beta": job.beta,
                "method": job.method, "samples": job.samples, "seed": job.seed, "at": job.at,
                "epsilon": job.epsilon, "options": job.options, "render": job.render, "fault": fault,
            }

        def finish(job: Job, record: dict[str, Any]) -> None:
            if record.get("status") != "ok" and "pid" not in record:
                # Written here: the worker died before it could write its own.
                write_atomic(os.path.join(out_dir, "jobs", job.id, "job.json"), dumps(_jsonable(record)))
            summary.add(_row(job, record))
            counts["done"] += 1
            if record.get("status") != "ok":
                counts["failed"] += 1
            if progress is not None:
                progress(counts["done"], total, counts["failed"])

        n_workers = workers if workers is not None else (os.cpu_count() or 1)
        try:
            if todo:
                if engine == "local":
                    _run_local(todo, payloads, n_workers, finish, max_attempts)
                else:
                    _run_dask(todo, payloads, None if scheduler else n_workers, scheduler, finish,
                              max_attempts)
        finally:
            summary.flush()
        rows = tuple(sorted(summary.rows.values(), key=lambda r: order[r["job"]]))
        ok = sum(r["status"] == "ok" for r in rows)
        return BatchReport(out_dir, total, ok, len(rows) - ok, resumed, time.perf_counter() - start,
                           engine, None if scheduler else n_workers, rows)

    finally:
        lock.close()


__all__ = [
    "BATCH_FORMAT", "DEFAULTS", "ENGINES", "MAX_ATTEMPTS", "SUMMARY_COLUMNS", "BatchReport", "Job",
    "Manifest", "check_result", "job_identity", "load_manifest", "read_summary", "run_batch", "run_job",
]

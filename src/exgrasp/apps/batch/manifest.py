"""The batch manifest ``exgrasp.batch/1``: jobs, products, defaults, and job identities.

Job ids and seeds are functions of the job's canonical description (its paths as
written relative to the manifest, every parameter, and the manifest's base seed),
so they do not depend on the order of the jobs, on the engine or on the machine.
"""

from __future__ import annotations

import glob
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import InputError
from ...formats.fields import Ctx, as_number, as_object
from ...formats.jsonfile import read_json
from ...tol import LIMITS
from . import handjob

BATCH_FORMAT = "exgrasp.batch/1"
JOB_FORMAT = "exgrasp.batch-job/1"
PLAN_FORMAT = "exgrasp.batch-plan/1"
ENGINES: tuple[str, ...] = ("local", "dask")

SUMMARY_COLUMNS: tuple[str, ...] = (
    "job", "object", "example", "task", "goal", "beta", "method", "samples", "at", "seed",
    "status", "example_quality", "guaranteed_quality", "force_closure", "empty_regions",
    "min_region_area", "max_region_area", "seconds", "error", "warnings",
    "hand", "found", "tried", "certified", "held",
)
"""Columns of ``summary.csv`` / ``summary.parquet``, in order.

``empty_regions`` is the number of contacts whose region is empty (an "ok" job can have
some: no grasp of its family fits the object); ``min_region_area`` / ``max_region_area``
are the smallest and largest region area, in the object's length unit squared. All three
are empty for a failed job.
"""

DEFAULTS: dict[str, Any] = {
    "task": "ball", "goal": "quality", "beta": 0.8, "method": "sample", "samples": 20000,
    "at": "area", "epsilon": None, "seed": 0, "options": {}, "render": False, "hand": None,
}
"""Values of the job fields a manifest's ``defaults`` and jobs leave out.

``seed`` in ``defaults`` is the base seed from which every job's seed is derived;
``seed`` in a job is that job's seed, used as is.
"""

_JOB_KEYS = {"example", "object", "task", "goal", "beta", "method", "samples", "at", "epsilon",
             "seed", "options", "hand"}
_DEFAULT_KEYS = set(DEFAULTS)
_PRODUCT_KEYS = {"objects": "object", "examples": "example", "tasks": "task", "goals": "goal",
                 "betas": "beta", "methods": "method", "hands": "hand"}
_TOP_KEYS = {"format", "jobs", "product", "defaults", "name", "description"}
_TASK_NAMES = ("ball", "gravity", "rotation")
_GLOB_CHARS = re.compile(r"[*?\[]")
FAULT_ENV = "EXGRASP_BATCH_FAULT"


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
    hand : dict or None
        A hand job (:mod:`exgrasp.apps.batch.handjob`): ``model``, ``path``, ``count``,
        ``tries``, ``simulate``; None for a regions job.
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
    hand: dict | None = None

    def to_dict(self) -> dict[str, Any]:
        """The job as it appears in ``plan.json``."""
        return {
            "job": self.id, "object": self.object, "example": self.example, "task": self.task,
            "goal": self.goal, "beta": self.beta, "method": self.method, "samples": self.samples,
            "at": self.at, "epsilon": self.epsilon, "seed": self.seed, "options": self.options,
            "where": self.where, **({"hand": self.hand} if self.hand else {}),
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

    def hand(self, ctx: Ctx, value: str) -> tuple[str, str]:
        """``(canonical, path)`` of a hand file named in the manifest (no globs)."""
        full = os.path.normpath(os.path.join(self.base_dir, value))
        if not os.path.isfile(full):
            raise ctx.fail("an existing hand file (MJCF .xml or URDF .urdf) or builtin:exhand", value)
        return self._canonical(full, os.path.isabs(value)), full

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
            elif key == "hand":
                defaults[key] = handjob.parse_hand(dctx.at(key), value, resolver.hand)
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
        if params.get("hand") is not None:  # regions jobs keep the ids they always had
            desc["hand"] = handjob.identity(params["hand"])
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
            where=where, hand=params.get("hand"),
        ))

    if "jobs" in top:
        jctx = ctx.at("jobs")
        items = top["jobs"]
        if not isinstance(items, list):
            raise jctx.fail("a list of jobs", items)
        if len(items) > LIMITS.jobs:
            raise jctx.fail(f"at most {LIMITS.jobs} jobs", f"{len(items)} jobs")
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
            params["hand"] = (handjob.parse_hand(ictx.at("hand"), item["hand"], resolver.hand)
                              if "hand" in item else defaults["hand"])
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
                if single == "hand":
                    v = (handjob.parse_hand(lctx.at(i), value, resolver.hand) if key in prod
                         else value)  # the default: parsed already
                    if v not in axis:
                        axis.append(v)
                elif single in ("object", "example", "task"):
                    for entry in resolver.one(lctx.at(i), single, value, allow_glob=True):
                        if entry not in axis:
                            axis.append(entry)
                else:
                    v = _param(lctx.at(i), single, value, GOALS, METHODS)
                    if v not in axis:
                        axis.append(v)
            axes[single] = axis
        size = math.prod(len(a) for a in axes.values())
        if size + len(jobs) > LIMITS.jobs:
            raise pctx.fail(f"at most {LIMITS.jobs} jobs in all", f"{size} combinations")
        fixed = {k: defaults[k] for k in ("samples", "at", "epsilon", "options")}
        for o, e, t, g, b, m, h in itertools.product(*(axes[k] for k in _PRODUCT_KEYS.values())):
            where = f"product (object {o[0]}, example {e[0]}, task {t[0]}, goal {g}, beta {b:g}, method {m})"
            if h is not None:
                where = where[:-1] + f", hand {h['model']})"
            params = dict(fixed, goal=g, beta=b, method=m, seed=None, hand=h)
            add({"object": o, "example": e, "task": t}, params, where, dedupe=True)
    if not jobs:
        raise ctx.at("jobs").fail("at least one job", [])
    return Manifest(source, base_dir, tuple(jobs), name)

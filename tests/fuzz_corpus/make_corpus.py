"""Write the fuzz corpus of malformed grasp, task and regions files.

Run ``python tests/fuzz_corpus/make_corpus.py`` from the repository root; it
rewrites ``tests/fuzz_corpus/{grasp,task,regions}/`` and ``cases.json``
deterministically (``tests/test_fuzz.py`` checks that the committed files are
what this script writes). Every case is a valid document with one thing
broken; ``cases.json`` records, for each file, its kind, a fragment the error
message must contain (the JSON path, or the reason for text-level breakage) and
whether the breakage is one JSON Schema cannot express (``loader_only``).
"""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

BASE_GRASP: dict[str, Any] = {
    "format": "exgrasp.grasp/1",
    "name": "four hard contacts",
    "center_of_mass": [0.0, 0.0, 0.0],
    "torque_scale": 1.0,
    "contact_model": {"type": "hard", "friction": 0.5, "edges": 6},
    "contacts": [
        {"position": [0.05, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]},
        {"position": [-0.05, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]},
        {"position": [0.0, 0.05, 0.0], "normal": [0.0, 1.0, 0.0]},
        {"position": [0.0, -0.05, 0.0], "normal": [0.0, -1.0, 0.0],
         "contact_model": {"type": "soft", "friction": 0.3, "edges": 4, "torsion": 0.01}},
    ],
}

BASE_TASKS: dict[str, dict[str, Any]] = {
    "ball": {"type": "ball", "radius": 1.0, "dim": 6},
    "gravity": {"type": "gravity", "up": [0.0, 0.0, 1.0], "cone_deg": 20.0, "magnitude": 1.0,
                "samples": 4},
    "rotation": {"type": "rotation", "up": [0.0, 0.0, 1.0], "toward": [1.0, 0.0, 0.0],
                 "sweep_deg": 90.0, "steps": 4, "cone_deg": 20.0, "magnitude": 1.0, "samples": 4},
    "polytope": {"type": "polytope", "wrenches": [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                                                  [0.1, 0.0, 1.0, 0.0, 0.0, 0.01]]},
}


def base_regions() -> dict[str, Any]:
    row = [0.05, 0.0, 0.0, 1.0, 0.0, 0.0]
    return {
        "format": "exgrasp.regions/1",
        "object": {"source": "builtin:octahedron", "center_of_mass": [0.0, 0.0, 0.0],
                   "area": 0.069, "faces": 8, "watertight": True},
        "example": copy.deepcopy(BASE_GRASP),
        "task": dict(BASE_TASKS["gravity"]),
        "goal": "quality",
        "beta": 0.8,
        "example_quality": 0.5,
        "guaranteed_quality": 0.4,
        "force_closure": True,
        "facets": 100,
        "method": "sample",
        "samples": 4,
        "seed": 0,
        "params": {"samples": 4, "seed": 0, "at": "area"},
        "empty_regions": [],
        "provenance": {"exgrasp_version": "0.1.0", "example": "example.json",
                       "example_sha256": None, "task": "gravity", "task_sha256": None},
        "contacts": [
            {"index": n, "area": 0.01, "fraction": 0.1,
             "samples": [row, [0.05, 0.001, 0.0, 1.0, 0.0, 0.0]]}
            for n in range(4)
        ],
    }


DROP = object()  # delete the field


def _set(doc: Any, path: tuple, value: Any) -> Any:
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is DROP:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


def _path_text(path: tuple) -> str:
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else key)
    return text


BAD_SCALARS = {"string": "a", "null": None, "bool": True, "list": [1], "object": {"a": 1}}
BAD_VECTORS = {
    "short": [0.0, 0.0], "long": [0.0, 0.0, 1.0, 0.0], "string": [0, 0, "a"],
    "null-item": [0, None, 1], "bool-item": [True, 0, 0], "nested": [[0], 0, 1], "empty": [],
    "scalar": 1.0, "string-whole": "0 0 1", "huge": [1e13, 0, 1], "object": {"x": 1},
    "huge-int": [10**400, 0, 1],
}


class Corpus:
    def __init__(self) -> None:
        self.files: dict[str, tuple[str, str | bytes]] = {}
        self.cases: dict[str, dict[str, Any]] = {}

    def add(self, kind: str, name: str, content: Any, expect: str, *, loader_only: bool = False,
            raw: bool = False) -> None:
        rel = f"{kind}/{name}.json"
        assert rel not in self.files, rel
        if raw:
            data = content
        else:
            data = json.dumps(content, indent=1) + "\n"
            if len(data) > 20_000:  # big cases compact, to keep the corpus small
                data = json.dumps(content, separators=(",", ":")) + "\n"
        self.files[rel] = (kind, data)
        self.cases[rel] = {"kind": kind, "expect": expect, "loader_only": loader_only,
                           "json": not raw}

    def mutate(self, kind: str, name: str, base: Any, path: tuple, value: Any, expect: str | None = None,
               **kw: Any) -> None:
        self.add(kind, name, _set(base, path, value),
                 expect if expect is not None else _path_text(path), **kw)


def text_cases(c: Corpus, kind: str) -> None:
    """Breakage below the JSON level, the same for every kind."""
    valid = json.dumps(BASE_GRASP if kind == "grasp" else
                       BASE_TASKS["gravity"] if kind == "task" else base_regions())
    raws: dict[str, tuple[str | bytes, str]] = {
        "empty-file": ("", "empty"),
        "whitespace-only": ("  \n\t\n", "empty"),
        "truncated": (valid[: len(valid) // 2], "invalid JSON"),
        "trailing-comma": (valid[:-1] + ",}", "invalid JSON"),
        "comment": ("// a comment\n" + valid, "invalid JSON"),
        "single-quotes": (valid.replace('"', "'"), "invalid JSON"),
        "nan-literal": (valid.replace("1.0", "NaN", 1), "NaN is not valid JSON"),
        "infinity-literal": (valid.replace("1.0", "Infinity", 1), "Infinity is not valid JSON"),
        "minus-infinity-literal": (valid.replace("1.0", "-Infinity", 1), "-Infinity is not valid JSON"),
        "overflowing-number": (valid.replace("1.0", "1e400", 1), "too large"),
        "duplicate-key": ('{"%s": "x", ' % ("type" if kind == "task" else "format") + valid[1:],
                          "duplicate key"),
        "deep-nesting": ("[" * 5000 + "]" * 5000, "nested too deeply"),
        "invalid-utf8": (b'{"format": "\xff\xfe"}', "not UTF-8"),
        "binary-garbage": (bytes(range(256)) * 4, "not UTF-8"),
        "pickle": (b"\x80\x04\x95\x10\x00\x00\x00\x00\x00\x00\x00}\x94\x8c\x01a\x94K\x01s.", "not UTF-8"),
        "yaml": ("format: exgrasp.grasp/1\ncontacts:\n  - position: [0, 0, 0]\n", "invalid JSON"),
        "python-code": ("__import__('os').system('touch exgrasp-fuzz-was-executed')\n",
                        "invalid JSON"),
        "huge-integer-literal": (valid.replace("1.0", "1" * 5000, 1), "invalid JSON"),
        "two-documents": (valid + "\n" + valid, "invalid JSON"),
        "bom-then-garbage": ("\ufeff}{", "invalid JSON"),
    }
    for name, (text, expect) in raws.items():
        c.add(kind, f"text-{name}", text, expect, raw=True)
    for name, value in {"array": [BASE_GRASP], "string": "exgrasp.grasp/1", "number": 3,
                        "null": None, "true": True}.items():
        c.add(kind, f"top-level-{name}", value, "expected a JSON object")


def grasp_cases(c: Corpus) -> None:
    g = BASE_GRASP
    k = "grasp"
    for name, v in {"missing": DROP, "wrong": "exgrasp.grasp/2", "null": None, "number": 1}.items():
        c.mutate(k, f"format-{name}", g, ("format",), v)
    c.mutate(k, "unknown-top-level-field", g, ("colour",), "red", "colour")
    c.mutate(k, "name-not-string", g, ("name",), 12)
    c.mutate(k, "name-too-long", g, ("name",), "x" * 10_001)
    for name, v in BAD_VECTORS.items():
        c.mutate(k, f"com-{name}", g, ("center_of_mass",), v)
    for name, v in {**BAD_SCALARS, "zero": 0, "negative": -1.0, "tiny": 1e-13, "huge": 1e13}.items():
        c.mutate(k, f"torque-scale-{name}", g, ("torque_scale",), v)
    for name, v in {"missing": DROP, "string": "many", "null": None, "empty": [],
                    "object": {"0": {}}}.items():
        c.mutate(k, f"contacts-{name}", g, ("contacts",), v)
    too_many = [{"position": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]}] * 1001
    c.mutate(k, "contacts-over-limit", g, ("contacts",), too_many, "at most 1000 contacts")
    for name, v in {"string": "c", "null": None, "list": [0, 0, 1]}.items():
        c.mutate(k, f"contact-not-object-{name}", g, ("contacts", 2), v)
    c.mutate(k, "contact-unknown-field", g, ("contacts", 1, "force"), 3.0, "contacts[1].force")
    c.mutate(k, "contact-name-not-string", g, ("contacts", 1, "name"), ["thumb"])
    for field in ("position", "normal"):
        c.mutate(k, f"contact-{field}-missing", g, ("contacts", 3, field), DROP)
        for name, v in BAD_VECTORS.items():
            c.mutate(k, f"contact-{field}-{name}", g, ("contacts", 3, field), v)
    c.mutate(k, "contact-normal-zero", g, ("contacts", 0, "normal"), [0, 0, 0])
    c.mutate(k, "contact-normal-minus-zero", g, ("contacts", 0, "normal"), [-0.0, 0.0, 0])
    # models
    no_default = _set(g, ("contact_model",), DROP)
    c.add(k, "contact-model-nowhere", no_default, "contacts[0].contact_model")
    for where, path in (("top", ("contact_model",)), ("contact", ("contacts", 3, "contact_model"))):
        for name, v in BAD_SCALARS.items():
            if name != "object":
                c.mutate(k, f"model-{where}-{name}", g, path, v)
        c.mutate(k, f"model-{where}-type-missing", g, (*path, "type"), DROP)
        c.mutate(k, f"model-{where}-type-unknown", g, (*path, "type"), "sticky")
        c.mutate(k, f"model-{where}-type-null", g, (*path, "type"), None)
        c.mutate(k, f"model-{where}-unknown-field", g, (*path, "stiffness"), 3,
                 _path_text((*path, "stiffness")))
        for name, v in {**BAD_SCALARS, "negative": -0.1, "huge": 101.0}.items():
            c.mutate(k, f"model-{where}-friction-{name}", g, (*path, "friction"), v)
        for name, v in {**BAD_SCALARS, "two": 2, "fractional": 4.5, "over-limit": 65,
                        "astronomical": 10**30, "negative": -6}.items():
            c.mutate(k, f"model-{where}-edges-{name}", g, (*path, "edges"), v)
    c.mutate(k, "model-frictionless-with-friction", g, ("contact_model",),
             {"type": "frictionless", "friction": 0.5}, "contact_model.friction")
    c.mutate(k, "model-hard-with-torsion", g, ("contact_model",),
             {"type": "hard", "friction": 0.5, "edges": 6, "torsion": 0.1}, "contact_model.torsion")
    for name, v in {**BAD_SCALARS, "negative": -0.01}.items():
        c.mutate(k, f"model-soft-torsion-{name}", g, ("contacts", 3, "contact_model", "torsion"), v)


def task_cases(c: Corpus) -> None:
    k = "task"
    ball, grav, rot, poly = (BASE_TASKS[n] for n in ("ball", "gravity", "rotation", "polytope"))
    for name, v in {"missing": DROP, "unknown": "hammer", "null": None, "number": 3,
                    "list": ["ball"]}.items():
        c.mutate(k, f"type-{name}", ball, ("type",), v)
    c.mutate(k, "format-wrong", ball, ("format",), "exgrasp.task/2")
    c.mutate(k, "name-not-string", ball, ("name",), 3)
    for base_name, base in (("ball", ball), ("gravity", grav), ("rotation", rot), ("polytope", poly)):
        c.mutate(k, f"{base_name}-unknown-field", base, ("strength",), 1, "strength")
    c.mutate(k, "ball-with-gravity-field", ball, ("up",), [0, 0, 1], "up")
    c.mutate(k, "gravity-with-rotation-field", grav, ("toward",), [1, 0, 0], "toward")
    for name, v in {**BAD_SCALARS, "zero": 0, "negative": -1, "tiny": 1e-13, "huge": 1e13}.items():
        c.mutate(k, f"ball-radius-{name}", ball, ("radius",), v)
    for name, v in {**BAD_SCALARS, "one": 1, "seven": 7, "fractional": 2.5}.items():
        c.mutate(k, f"ball-dim-{name}", ball, ("dim",), v)
    for name, v in {"missing": DROP, "empty": [], "string": "up", "null": None,
                    "object": {"0": [0, 0, 1, 0, 0, 0]}}.items():
        c.mutate(k, f"polytope-wrenches-{name}", poly, ("wrenches",), v)
    c.mutate(k, "polytope-row-not-list", poly, ("wrenches", 0), 1.0)
    c.mutate(k, "polytope-row-length-1", poly, ("wrenches", 0), [1.0])
    c.mutate(k, "polytope-row-length-7", poly, ("wrenches", 0), [0.0] * 7)
    c.mutate(k, "polytope-rows-differ", poly, ("wrenches", 1), [0.0, 0.0, 1.0])
    c.mutate(k, "polytope-row-string", poly, ("wrenches", 1, 2), "1", "wrenches[1]")
    c.mutate(k, "polytope-row-null", poly, ("wrenches", 1, 2), None, "wrenches[1]")
    c.mutate(k, "polytope-row-huge", poly, ("wrenches", 1, 2), 1e13, "wrenches[1]")
    c.mutate(k, "polytope-too-many", poly, ("wrenches",), [[0.0, 0.0, 1.0]] * 10_001,
             "at most 10000 wrenches")
    for base_name, base in (("gravity", grav), ("rotation", rot)):
        for name, v in BAD_VECTORS.items():
            c.mutate(k, f"{base_name}-up-{name}", base, ("up",), v)
        c.mutate(k, f"{base_name}-up-zero", base, ("up",), [0, 0, 0])
        for name, v in {**BAD_SCALARS, "ninety": 90, "negative": -1}.items():
            c.mutate(k, f"{base_name}-cone-{name}", base, ("cone_deg",), v)
        for name, v in {**BAD_SCALARS, "zero": 0, "negative": -2}.items():
            c.mutate(k, f"{base_name}-magnitude-{name}", base, ("magnitude",), v)
        for name, v in {**BAD_SCALARS, "zero": 0, "over-limit": 1025, "fractional": 1.5}.items():
            c.mutate(k, f"{base_name}-samples-{name}", base, ("samples",), v)
    for name, v in {"zero": [0, 0, 0], "short": [1, 0], "string": [1, 0, "x"]}.items():
        c.mutate(k, f"rotation-toward-{name}", rot, ("toward",), v)
    c.mutate(k, "rotation-toward-parallel", rot, ("toward",), [0, 0, 2], "toward", loader_only=True)
    c.mutate(k, "rotation-toward-antiparallel", rot, ("toward",), [0, 0, -1], "toward",
             loader_only=True)
    for name, v in {**BAD_SCALARS, "negative": -1, "over-180": 181}.items():
        c.mutate(k, f"rotation-sweep-{name}", rot, ("sweep_deg",), v)
    for name, v in {**BAD_SCALARS, "zero": 0, "over-limit": 361, "fractional": 2.5}.items():
        c.mutate(k, f"rotation-steps-{name}", rot, ("steps",), v)


def regions_cases(c: Corpus) -> None:
    k = "regions"
    r = base_regions()
    for name, v in {"missing": DROP, "wrong": "exgrasp.regions/2", "grasp": "exgrasp.grasp/1"}.items():
        c.mutate(k, f"format-{name}", r, ("format",), v)
    for key in ("example", "task", "goal", "beta", "contacts"):
        c.mutate(k, f"missing-{key}", r, (key,), DROP)
    c.mutate(k, "example-bad-normal", r, ("example", "contacts", 3, "normal"), [0, 0, "a"])
    c.mutate(k, "example-bad-format", r, ("example", "format"), "x")
    c.mutate(k, "example-not-object", r, ("example",), [1, 2])
    c.mutate(k, "task-bad-type", r, ("task", "type"), "hammer")
    c.mutate(k, "task-bad-cone", r, ("task", "cone_deg"), 95)
    c.mutate(k, "goal-unknown", r, ("goal",), "best")
    c.mutate(k, "goal-number", r, ("goal",), 1)
    for name, v in {**BAD_SCALARS, "zero": 0, "negative": -0.5}.items():
        c.mutate(k, f"beta-{name}", r, ("beta",), v)
    for key in ("example_quality", "guaranteed_quality"):
        c.mutate(k, f"{key}-negative", r, (key,), -1.0)
        c.mutate(k, f"{key}-string", r, (key,), "0.5")
    c.mutate(k, "force-closure-string", r, ("force_closure",), "yes")
    for key in ("facets", "samples", "seed"):
        c.mutate(k, f"{key}-negative", r, (key,), -1)
        c.mutate(k, f"{key}-fractional", r, (key,), 2.5)
    c.mutate(k, "method-number", r, ("method",), 3)
    for key in ("object", "params", "timings", "membership", "provenance"):
        c.mutate(k, f"{key}-not-object", r, (key,), [1])
    c.mutate(k, "object-area-negative", r, ("object", "area"), -1)
    c.mutate(k, "object-com-short", r, ("object", "center_of_mass"), [0, 0])
    c.mutate(k, "object-watertight-string", r, ("object", "watertight"), "no")
    c.mutate(k, "provenance-version-number", r, ("provenance", "exgrasp_version"), 1)
    c.mutate(k, "empty-regions-not-list", r, ("empty_regions",), 0)
    c.mutate(k, "empty-regions-string", r, ("empty_regions",), ["0"])
    c.mutate(k, "empty-regions-out-of-range", r, ("empty_regions",), [9], "empty_regions[0]",
             loader_only=True)
    c.mutate(k, "contacts-not-list", r, ("contacts",), {"0": {}})
    c.mutate(k, "contacts-too-few", r, ("contacts",), r["contacts"][:3], "contacts",
             loader_only=True)
    c.mutate(k, "contacts-too-many", r, ("contacts",), r["contacts"] * 2, "contacts",
             loader_only=True)
    c.mutate(k, "contact-not-object", r, ("contacts", 1), [0.0] * 6)
    c.mutate(k, "contact-index-wrong", r, ("contacts", 1, "index"), 3, "contacts[1].index",
             loader_only=True)
    c.mutate(k, "contact-index-negative", r, ("contacts", 1, "index"), -1)
    c.mutate(k, "contact-area-negative", r, ("contacts", 1, "area"), -0.1)
    c.mutate(k, "contact-fraction-string", r, ("contacts", 1, "fraction"), "half")
    c.mutate(k, "contact-samples-missing", r, ("contacts", 2, "samples"), DROP)
    c.mutate(k, "contact-samples-string", r, ("contacts", 2, "samples"), "many")
    c.mutate(k, "contact-sample-short", r, ("contacts", 2, "samples", 1), [0.0] * 5)
    c.mutate(k, "contact-sample-long", r, ("contacts", 2, "samples", 1), [0.0, 0, 0, 1, 0, 0, 0])
    c.mutate(k, "contact-sample-string", r, ("contacts", 2, "samples", 1, 4), "0", "contacts[2].samples[1]")
    c.mutate(k, "contact-sample-bool", r, ("contacts", 2, "samples", 1, 0), True, "contacts[2].samples[1]")
    c.mutate(k, "contact-sample-null", r, ("contacts", 2, "samples", 1, 0), None, "contacts[2].samples[1]")
    c.mutate(k, "contact-sample-huge", r, ("contacts", 2, "samples", 1, 0), 1e13, "contacts[2].samples[1]")
    c.mutate(k, "contact-sample-huge-int", r, ("contacts", 2, "samples", 1, 0), 10**400,
             "contacts[2].samples[1]")
    c.mutate(k, "contact-weights-huge-int", r, ("contacts", 0, "weights"), [1.0, 10**400],
             "contacts[0].weights[1]")
    c.mutate(k, "object-area-huge-int", r, ("object", "area"), 10**400)
    c.mutate(k, "example-quality-huge-int", r, ("example_quality",), 10**400)
    c.mutate(k, "contact-sample-zero-normal", r, ("contacts", 2, "samples", 0),
             [0.05, 0, 0, 0, 0, 0], "contacts[2].samples[0]")
    c.mutate(k, "contact-sample-not-list", r, ("contacts", 2, "samples", 0), 0.05)
    c.mutate(k, "contact-weights-string", r, ("contacts", 0, "weights"), "equal")
    c.mutate(k, "contact-weights-short", r, ("contacts", 0, "weights"), [1.0],
             "contacts[0].weights", loader_only=True)
    c.mutate(k, "contact-weights-negative", r, ("contacts", 0, "weights"), [1.0, -1.0],
             "contacts[0].weights[1]")
    c.mutate(k, "contact-weights-all-zero", r, ("contacts", 0, "weights"), [0.0, 0.0],
             "contacts[0].weights", loader_only=True)
    c.mutate(k, "contact-weights-string-item", r, ("contacts", 0, "weights"), [1.0, "2"],
             "contacts[0].weights")


def build() -> Corpus:
    c = Corpus()
    for kind in ("grasp", "task", "regions"):
        text_cases(c, kind)
    grasp_cases(c)
    task_cases(c)
    regions_cases(c)
    return c


def write(root: Path = HERE) -> Corpus:
    """Write every case under ``root`` (old case files there are removed first)."""
    c = build()
    for kind in ("grasp", "task", "regions"):
        d = root / kind
        d.mkdir(parents=True, exist_ok=True)
        for old in d.glob("*.json"):
            old.unlink()
    for rel, (_, data) in c.files.items():
        path = root / rel
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data, encoding="utf-8")
    (root / "cases.json").write_text(json.dumps(c.cases, indent=1, sort_keys=True) + "\n",
                                     encoding="utf-8")
    return c


if __name__ == "__main__":
    corpus = write(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
    kinds = ("grasp", "task", "regions")
    counts = {k: sum(1 for v in corpus.cases.values() if v["kind"] == k) for k in kinds}
    print(f"{len(corpus.cases)} cases: {counts}")

"""Malformed input never crashes: the fuzz corpus and a hypothesis fuzz target for the loaders.

Every corpus file (``tests/fuzz_corpus/``, written by ``make_corpus.py``) must
make the real CLI exit 2 with exactly one line ``exgrasp: error: ...`` naming
the file and the broken field, and no traceback, within a time bound. The
``jsonschema`` package must agree with the loaders about every file (reject,
except the few conditions JSON Schema cannot express, which it must accept).
"""

from __future__ import annotations

import contextlib
import copy
import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from exgrasp.cli import main
from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_from_dict
from exgrasp.formats.jsonfile import read_json
from exgrasp.formats.task import task_from_dict
from exgrasp.regions.file import regions_from_dict

from ..helpers import TESTS_DIR

CORPUS = TESTS_DIR / "fuzz_corpus"
CASES: dict[str, dict] = json.loads((CORPUS / "cases.json").read_text())
CASE_TIME_LIMIT_S = 30  # a hang guard, not a timing assertion: normal cases take milliseconds

sys.path.insert(0, str(CORPUS))
import make_corpus  # noqa: E402

sys.path.remove(str(CORPUS))


class Hang(BaseException):
    """Raised by the alarm when a case runs past CASE_TIME_LIMIT_S (BaseException: the CLI's
    catch-all must not swallow it)."""


@contextlib.contextmanager
def time_bound(seconds: float):
    def on_alarm(signum, frame):  # noqa: ANN001, ARG001
        raise Hang(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def argv_for(kind: str, path: str) -> list[str]:
    """The real command that reads a file of this kind."""
    if kind == "grasp":
        return ["quality", path]
    if kind == "task":
        return ["quality", "builtin:octahedron-8-frictionless", "--task", path]
    return ["verify", path, "--count", "1"]


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:  # noqa: ANN001
    with warnings.catch_warnings(), time_bound(CASE_TIME_LIMIT_S):
        with pytest.raises(SystemExit) as info:
            main(argv)
    cap = capsys.readouterr()
    return info.value.code, cap.out, cap.err


# --------------------------------------------------------------------------- the corpus


def test_corpus_is_what_the_script_writes(tmp_path):
    make_corpus.write(tmp_path)
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.json"))
    committed = sorted(p.relative_to(CORPUS).as_posix() for p in CORPUS.rglob("*.json"))
    assert written == committed
    for rel in written:
        assert (tmp_path / rel).read_bytes() == (CORPUS / rel).read_bytes(), rel


def test_corpus_covers_every_kind():
    kinds = [c["kind"] for c in CASES.values()]
    assert len(kinds) >= 200
    assert min(kinds.count(k) for k in ("grasp", "task", "regions")) >= 50
    # each file has its manifest entry and vice versa
    on_disk = {p.relative_to(CORPUS).as_posix() for p in CORPUS.glob("*/*.json")}
    assert on_disk == set(CASES)


@pytest.mark.parametrize("rel", sorted(CASES))
def test_corpus_case_exits_2_with_one_line(rel, capsys, tmp_path, monkeypatch):
    case = CASES[rel]
    monkeypatch.chdir(tmp_path)  # a case that could execute code would leave a file here
    path = str(CORPUS / rel)
    code, out, err = run_cli(argv_for(case["kind"], path), capsys)
    assert code == 2, err
    assert out == ""
    assert err.startswith(f"exgrasp: error: {path}: ")
    assert err.endswith("\n") and err.count("\n") == 1
    assert "Traceback" not in err
    assert case["expect"] in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("rel", sorted(r for r, c in CASES.items() if c["json"]))
def test_jsonschema_agrees_with_the_loader(rel):
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) gives the second opinion")
    from exgrasp.formats.schemas import schema_errors

    case = CASES[rel]
    data = read_json(CORPUS / rel)
    errors = schema_errors(data, case["kind"], rel)
    if case["loader_only"]:
        assert errors == []  # a condition JSON Schema cannot express: only the loader sees it
    else:
        assert errors and errors[0].startswith(f"{rel}")


def test_schema_check_command_rejects_corpus_files(capsys):
    picked = [r for r in sorted(CASES) if r.endswith(("normal-string.json", "format-wrong.json",
                                                      "text-truncated.json"))]
    assert len(picked) >= 4
    for rel in picked:
        code, _, err = run_cli(["schema", CASES[rel]["kind"], "--check", str(CORPUS / rel)], capsys)
        assert code == 2 and err.count("\n") == 1 and CASES[rel]["expect"] in err


SUBPROCESS_CASES = [
    "grasp/contact-normal-string.json",
    "grasp/text-deep-nesting.json",
    "task/rotation-toward-parallel.json",
    "regions/example-bad-normal.json",
    "regions/text-pickle.json",
    "task/polytope-too-many.json",
]


@pytest.mark.parametrize("rel", SUBPROCESS_CASES)
def test_corpus_through_the_real_entry_point(rel, tmp_path):
    case = CASES[rel]
    exe = Path(sys.executable).with_name("exgrasp")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "exgrasp.cli"]
    env = dict(os.environ, EXGRASP_DEBUG="")
    proc = subprocess.run([*cmd, *argv_for(case["kind"], str(CORPUS / rel))], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("exgrasp: error: ")
    assert "Traceback" not in proc.stderr and case["expect"] in proc.stderr


def test_the_example_message_of_the_issue(tmp_path, capsys, monkeypatch):
    doc = copy.deepcopy(make_corpus.BASE_GRASP)
    doc["contacts"].append({"position": [0, 0, 0.05], "normal": [0, 0, "a"]})
    doc["contacts"][3] = {"position": [0, 0, -0.05], "normal": [0, 0, "a"]}
    path = tmp_path / "example.json"
    path.write_text(json.dumps(doc))
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(["quality", "example.json"], capsys)
    assert code == 2
    assert err == 'exgrasp: error: example.json: contacts[3].normal: expected 3 finite numbers, ' \
                  'got [0, 0, "a"]\n'


# --------------------------------------------------------------------------- hypothesis fuzzing

json_scalars = (st.none() | st.booleans() | st.integers(-10**15, 10**15)
                | st.sampled_from([10**30, 10**400, -(10**400)])
                | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8)
                | st.sampled_from([0, 1, 3, 6, 64, 65, 1000, 1e-13, 1e12, 1e13, -1, 0.5, 90, 180,
                                   "hard", "soft", "frictionless", "ball", "gravity", "polytope",
                                   "rotation", "exgrasp.grasp/1", "exgrasp.regions/1"]))
json_values = st.recursive(
    json_scalars,
    lambda inner: st.lists(inner, max_size=7) | st.dictionaries(st.text(max_size=6), inner, max_size=5),
    max_leaves=20,
)


def _paths(doc, prefix=()):
    """Every path into a JSON document (the document itself excluded)."""
    if isinstance(doc, dict):
        items = doc.items()
    elif isinstance(doc, list):
        items = enumerate(doc)
    else:
        return
    for key, value in items:
        yield (*prefix, key)
        yield from _paths(value, (*prefix, key))


@st.composite
def mutated(draw, base):
    """A valid document with up to three values replaced, deleted or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        node = doc
        for key in path[:-1]:
            node = node[key]
        action = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if action == "delete":
            del node[path[-1]]
        elif action == "add" and isinstance(node, dict):
            node[draw(st.text(max_size=6))] = draw(json_values)
        else:
            node[path[-1]] = draw(json_values)
    return doc


LOADERS = {"grasp": grasp_from_dict, "task": task_from_dict, "regions": regions_from_dict}


def _load(kind: str, doc) -> InputError | None:  # noqa: ANN001
    """None when the loader accepts ``doc``; the InputError otherwise (anything else fails)."""
    try:
        with warnings.catch_warnings(), time_bound(CASE_TIME_LIMIT_S):
            warnings.simplefilter("ignore")
            LOADERS[kind](doc, "fuzz.json")
    except InputError as exc:
        message = str(exc)
        assert message.startswith("fuzz.json") and "\n" not in message
        return exc
    return None


def _schema_ok(kind: str, doc) -> bool | None:  # noqa: ANN001
    try:
        from exgrasp.formats.schemas import schema_errors
    except ImportError:  # pragma: no cover
        return None
    try:
        return not schema_errors(doc, kind, "fuzz.json")
    except ImportError:
        return None


def _toward_parallel(doc) -> bool:  # noqa: ANN001
    import numpy as np

    try:
        up = np.asarray(doc.get("up", [0, 0, 1]), dtype=float)
        toward = np.asarray(doc.get("toward", [1, 0, 0]), dtype=float)
        return doc.get("type") == "rotation" and bool(np.linalg.norm(np.cross(up, toward)) < 1e-9
                                                      * np.linalg.norm(up) * np.linalg.norm(toward))
    except (TypeError, ValueError, AttributeError):
        return False


@given(doc=json_values, kind=st.sampled_from(sorted(LOADERS)))
def test_loaders_on_arbitrary_json(doc, kind):
    assert _load(kind, doc) is not None or _schema_ok(kind, doc) in (True, None)


@given(doc=mutated(make_corpus.BASE_GRASP))
def test_grasp_loader_and_schema_agree_on_mutations(doc):
    accepted = _load("grasp", doc) is None
    schema = _schema_ok("grasp", doc)
    assert schema is None or schema == accepted


@given(doc=st.sampled_from(sorted(make_corpus.BASE_TASKS)).flatmap(
    lambda name: mutated(make_corpus.BASE_TASKS[name])))
def test_task_loader_and_schema_agree_on_mutations(doc):
    accepted = _load("task", doc) is None
    schema = _schema_ok("task", doc)
    if schema is not None and not (schema and _toward_parallel(doc)):
        assert schema == accepted


@given(doc=mutated(make_corpus.base_regions()))
def test_regions_loader_is_at_least_as_strict_as_the_schema(doc):
    accepted = _load("regions", doc) is None
    schema = _schema_ok("regions", doc)
    assert not accepted or schema in (True, None)

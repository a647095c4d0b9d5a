"""Batch manifests (:mod:`exgrasp.apps.batch.manifest`): expansion, identities, one-line errors."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.cli import main
from exgrasp.errors import InputError

from .support import DATA, MANIFEST, N_JOBS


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

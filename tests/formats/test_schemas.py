"""exgrasp.formats.schemas: the shipped JSON schemas and the schema command."""

from __future__ import annotations

import json

import pytest

import exgrasp.io as io
from exgrasp.errors import InputError
from exgrasp.formats.jsonfile import parse_json, read_json
from exgrasp.formats.schemas import SCHEMA_DIR, load_schema, schema_errors, schema_names, schema_text

from ..helpers import TESTS_DIR, grasp_doc, run_cli


def test_schema_command(capsys, small_run):
    code, out, _ = run_cli(["schema"], capsys)
    names = [line.split("\t")[0] for line in out.splitlines()]
    assert code == 0 and {"grasp", "task", "regions"} <= set(names)
    for name in ("grasp", "task", "regions"):
        code, out, _ = run_cli(["schema", name], capsys)
        assert code == 0
        assert json.loads(out) == io.load_schema(name)
        assert json.loads(out)["$id"].endswith(f"/{name}.json")
    code, _, err = run_cli(["schema", "pickle"], capsys)
    assert code == 2 and err.startswith("exgrasp: error: schema 'pickle': unknown; known: ")
    path = small_run / "out" / "regions.json"
    code, out, _ = run_cli(["schema", "regions", "--check", str(path)], capsys)
    assert code == 0 and out == f"{path}: valid\n"
    code, _, err = run_cli(["schema", "grasp", "--check", str(path)], capsys)
    assert code == 2 and 'format: expected "exgrasp.grasp/1"' in err


def test_schema_files_are_valid_json_schema():
    jsonschema = pytest.importorskip("jsonschema", reason="jsonschema checks the schemas")
    for name in io.schema_names():
        schema = io.load_schema(name)
        jsonschema.validators.validator_for(schema).check_schema(schema)


BATCH_DATA = TESTS_DIR / "data" / "batch"
SHIPPED = [(BATCH_DATA / "manifest.json", "batch")]
SHIPPED += [(p, "grasp") for p in sorted((BATCH_DATA / "examples").glob("*.json"))]
SHIPPED += [(p, "task") for p in sorted((BATCH_DATA / "tasks").glob("*.json"))]


def test_schema_names_are_the_shipped_files_and_each_parses_strictly():
    assert set(schema_names()) == {p.stem for p in SCHEMA_DIR.glob("*.json")}
    assert {"batch", "grasp", "regions", "task"} <= set(schema_names())
    for name in schema_names():
        text = schema_text(name)
        doc = parse_json(text, f"{name}.json")  # no duplicate keys, no NaN
        assert doc == load_schema(name) and doc["$id"].endswith(f"/{name}.json")
        assert load_schema(name) is load_schema(name)  # cached
    with pytest.raises(InputError, match=r"^schema 'pickle': unknown; known: batch, grasp, "):
        schema_text("pickle")


@pytest.mark.parametrize(("path", "name"), SHIPPED, ids=lambda x: getattr(x, "name", x))
def test_every_shipped_data_file_matches_its_schema(path, name):
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks the shipped files")
    assert len(SHIPPED) >= 4
    assert schema_errors(read_json(path), name, str(path)) == []


def test_schema_errors_name_the_source_and_the_path():
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) runs the schemas")
    doc = json.loads(json.dumps(grasp_doc()))
    doc["contacts"][1]["normal"] = [0, 0]
    errors = schema_errors(doc, "grasp", "g.json")
    assert len(errors) == 1 and errors[0].startswith("g.json: contacts[1].normal: ")
    doc["contacts"][2]["position"] = "x"
    errors = schema_errors(doc, "grasp", "g.json", limit=5)  # normal: too short, and all zero
    assert [e.split(": ")[1] for e in errors] == ["contacts[1].normal"] * 2 + ["contacts[2].position"]
    assert schema_errors({"format": "exgrasp.task/1", "type": "ball"}, "task") == []
    assert schema_errors({"type": "teleport"}, "task", "t.json")[0].startswith("t.json: ")

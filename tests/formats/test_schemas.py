"""exgrasp.formats.schemas: the shipped JSON schemas and the schema command."""

from __future__ import annotations

import json

import pytest

import exgrasp.io as io

from ..helpers import run_cli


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

"""exgrasp.apps.schema: listing the schemas and checking a file against one, called
directly (``exgrasp schema``'s output is pinned in tests/test_cli.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exgrasp.apps.schema import (
    CHECK_FORMATS,
    check_against,
    check_by_format,
    schema_list,
    schema_text,
    validate_file,
)
from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_to_dict, load_grasp
from exgrasp.formats.planar import planar_grasp_to_dict
from exgrasp.formats.schemas import load_schema
from tests.helpers import TESTS_DIR

MANIFEST = TESTS_DIR / "data" / "batch" / "manifest.json"


def _file(tmp_path: Path, name: str, doc: object) -> str:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def test_every_schema_is_listed_with_its_title() -> None:
    listed = dict(schema_list())
    assert {"grasp", "task", "regions", "batch"} <= set(listed)
    for name, title in listed.items():
        assert title == load_schema(name).get("title", "")
        assert json.loads(schema_text(name)) == load_schema(name)
    with pytest.raises(InputError, match="nosuch"):
        schema_text("nosuch")


def test_a_valid_grasp_passes_by_name_and_by_format(tmp_path: Path) -> None:
    path = _file(tmp_path, "g.json", grasp_to_dict(load_grasp("builtin:octahedron-8-hard")))
    assert check_by_format(path) == "grasp"
    validate_file(path)
    validate_file(path, "grasp")
    with pytest.raises(InputError, match="g.json"):  # not a task
        validate_file(path, "task")


def test_an_invalid_field_is_named(tmp_path: Path) -> None:
    doc = grasp_to_dict(load_grasp("builtin:octahedron-8-hard"))
    doc["contacts"][0]["position"] = [0.0, "x", 0.0]
    path = _file(tmp_path, "bad.json", doc)
    with pytest.raises(InputError, match=r"bad.json: contacts\[0\]\.position"):
        validate_file(path)
    with pytest.raises(InputError, match=r"bad.json: contacts\[0\]\.position"):
        check_against("grasp", path)


def test_an_unknown_format_lists_the_known_ones(tmp_path: Path) -> None:
    path = _file(tmp_path, "u.json", {"format": "exgrasp.nosuch/1"})
    with pytest.raises(InputError) as exc:
        validate_file(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: format: expected one of {', '.join(CHECK_FORMATS)}, got "
                          "'exgrasp.nosuch/1'")
    assert msg.endswith(f"or name the schema: exgrasp schema NAME --check {path}")


def test_planar_grasps_have_no_schema_and_are_read_by_their_loader(tmp_path: Path) -> None:
    doc = planar_grasp_to_dict(load_grasp("builtin:disk-3-frictionless"))
    good = _file(tmp_path, "p.json", doc)
    assert check_by_format(good) is None
    validate_file(good)
    doc["contacts"] = []
    bad = _file(tmp_path, "pbad.json", doc)
    with pytest.raises(InputError, match="pbad.json: contacts"):
        validate_file(bad)


def test_the_batch_manifest_is_checked_by_its_loader() -> None:
    assert check_by_format(str(MANIFEST)) == "batch"
    validate_file(str(MANIFEST))
    validate_file(str(MANIFEST), "batch")


def test_a_bad_manifest_is_refused(tmp_path: Path) -> None:
    path = _file(tmp_path, "m.json", {"format": "exgrasp.batch/1", "jobs": "none"})
    with pytest.raises(InputError, match="m.json"):
        validate_file(path, "batch")

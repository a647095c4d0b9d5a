"""exgrasp.formats.regions: parsing regions files, nested field paths, the schema."""

from __future__ import annotations

import json

import pytest

import exgrasp.io as io
from exgrasp.errors import InputError


def test_nested_paths_in_regions_files(small_run):
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    doc["example"]["contacts"][2]["position"] = [1, 2]
    with pytest.raises(InputError) as info:
        io.parse_regions(doc, "r.json")
    assert str(info.value) == "r.json: example.contacts[2].position: expected 3 finite numbers, got [1, 2]"


def test_written_regions_match_the_schema_and_load(small_run):
    path = small_run / "out" / "regions.json"
    doc = json.loads(path.read_text())
    parsed = io.parse_regions(doc, str(path))
    assert len(parsed["regions"]) == 8
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(doc, "regions") == []

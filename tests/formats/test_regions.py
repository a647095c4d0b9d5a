"""exgrasp.formats.regions: parsing regions files, nested field paths, the schema."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exgrasp.io as io
from exgrasp.errors import InputError
from exgrasp.formats.regions import parse_regions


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


@pytest.fixture
def regions_doc(small_run) -> dict:
    """A fresh copy of a regions.json written by the command line."""
    return json.loads((small_run / "out" / "regions.json").read_text())


def test_parse_regions_returns_what_drawing_needs(regions_doc):
    parsed = parse_regions(regions_doc, "r.json")
    assert parsed["goal"] == "closure" and parsed["beta"] == 0.8
    assert parsed["example"].n_contacts == 8 and parsed["task"].dim == 6
    for (pos, nor, w), c in zip(parsed["regions"], regions_doc["contacts"], strict=True):
        rows = np.array(c["samples"]).reshape(-1, 6)
        assert_allclose(pos, rows[:, :3], rtol=0, atol=0)
        assert_allclose(np.linalg.norm(nor, axis=1), 1.0, rtol=1e-12)
        assert w is None or len(w) == len(pos)
    regions_doc["example_quality"] = None
    regions_doc.pop("guaranteed_quality", None)
    parsed = parse_regions(regions_doc, "r.json")
    assert parsed["example_quality"] == float("inf") and parsed["guaranteed_quality"] == 0.0


@pytest.mark.parametrize("key", ["format", "example", "task", "goal", "beta", "contacts"])
def test_every_required_field_is_named(regions_doc, key):
    del regions_doc[key]
    with pytest.raises(InputError) as info:
        parse_regions(regions_doc, "r.json")
    assert str(info.value).startswith(f"r.json: {key}: expected ")
    assert "got nothing (the field is missing)" in str(info.value)


def _samples_row(doc: dict, n: int, value) -> dict:  # noqa: ANN001
    doc["contacts"][n]["samples"] = value
    doc["contacts"][n].pop("weights", None)
    return doc


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.update(goal="best"), 'r.json: goal: expected one of quality, any-task, closure, '
                                      'got "best"'),
    (lambda d: d.update(beta=0), "r.json: beta: expected a finite number > 0, got 0"),
    (lambda d: d.update(example_quality=-1), "r.json: example_quality: expected a number >= 0"),
    (lambda d: d.update(force_closure="yes"), 'r.json: force_closure: expected true or false'),
    (lambda d: d.update(seed=1.5), "r.json: seed: expected an integer >= 0, got 1.5"),
    (lambda d: d["object"].update(area=-2), "r.json: object.area: expected a number >= 0"),
    (lambda d: d["provenance"].update(example_sha256=3), "r.json: provenance.example_sha256: "
                                                         "expected a string or null, got 3"),
    (lambda d: d.update(empty_regions=[8]), "r.json: empty_regions[0]: expected an integer >= 0 "
                                            "and <= 7, got 8"),
    (lambda d: d.update(contacts=d["contacts"][:7]), 'r.json: contacts: expected 8 regions (one per '
                                                     'example contact), got "7 regions"'),
    (lambda d: d["contacts"][2].update(index=5), "r.json: contacts[2].index: expected 2 (regions are "
                                                 "listed in contact order), got 5"),
    (lambda d: _samples_row(d, 1, [[0, 0, 0, 0, 0, 1], [0, 0, 0, 1]]),
     "r.json: contacts[1].samples[1]: expected [x, y, z, nx, ny, nz]: 6 finite numbers"),
    (lambda d: _samples_row(d, 1, [[0, 0, 0, 0, 0, 0]]),
     "r.json: contacts[1].samples[0]: expected a nonzero normal (last three numbers)"),
    (lambda d: d["contacts"][0].update(samples=[[0, 0, 0, 0, 0, 1]], weights=[1, 2]),
     "r.json: contacts[0].weights: expected 1 numbers >= 0 (one weight per sample)"),
    (lambda d: d["contacts"][0].update(samples=[[0, 0, 0, 0, 0, 1]] * 2, weights=[1, -1]),
     "r.json: contacts[0].weights[1]: expected a finite weight >= 0, got -1"),
    (lambda d: d["contacts"][0].update(samples=[[0, 0, 0, 0, 0, 1]], weights=[0]),
     'r.json: contacts[0].weights: expected weights that are not all zero, got "all zero"'),
    (lambda d: d["example"].update(contacts=[]), "r.json: example.contacts: expected a non-empty "
                                                 "list of contacts"),
    (lambda d: d["task"].update(type="x"), 'r.json: task.type: expected one of ball, gravity'),
])
def test_bad_regions_fields_are_named(regions_doc, edit, message):
    edit(regions_doc)
    with pytest.raises(InputError) as info:
        parse_regions(regions_doc, "r.json")
    assert str(info.value).startswith(message), str(info.value)
    assert "\n" not in str(info.value)

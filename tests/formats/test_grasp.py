"""exgrasp.formats.grasp: grasp files, their field messages and round trips."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

import exgrasp.io as io
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example

from ..helpers import grasp_doc, run_cli


def test_message_names_file_path_and_value(tmp_path, capsys, monkeypatch):
    doc = grasp_doc()
    doc["contacts"][3]["normal"] = [0, 0, "a"]
    monkeypatch.chdir(tmp_path)
    Path("example.json").write_text(json.dumps(doc))
    code, _, err = run_cli(["quality", "example.json"], capsys)
    assert code == 2
    assert err == ('exgrasp: error: example.json: contacts[3].normal: expected 3 finite numbers, '
                   'got [0, 0, "a"]\n')


def test_missing_fields_and_odd_keys_are_named():
    doc = grasp_doc()
    del doc["contacts"][0]["position"]
    with pytest.raises(InputError, match=r"^g: contacts\[0\]\.position: expected 3 finite numbers, "
                                         r"got nothing \(the field is missing\)$"):
        io.grasp_from_dict(doc, "g")
    doc = grasp_doc()
    doc["contacts"][1]["a b\nc"] = 1
    with pytest.raises(InputError) as info:
        io.grasp_from_dict(doc, "g")
    assert str(info.value).startswith('g: contacts[1]["a b\\nc"]: unknown field')
    assert "\n" not in str(info.value)


def test_non_unit_normals_are_normalised_with_a_warning():
    doc = grasp_doc()
    doc["contacts"][0]["normal"] = [2.0, 0.0, 0.0]
    with pytest.warns(ExgraspWarning, match=r"g: contacts\[0\]\.normal: normal has length 2"):
        g = io.grasp_from_dict(doc, "g")
    assert_allclose(g.normals[0], [1.0, 0.0, 0.0], rtol=0, atol=0)
    doc["contacts"][0]["normal"] = [1e-170, 1e-170, 0.0]  # no underflow to a zero norm
    with pytest.warns(ExgraspWarning):
        g = io.grasp_from_dict(doc, "g")
    assert_allclose(g.normals[0], [2**-0.5, 2**-0.5, 0.0], rtol=1e-15)


@pytest.mark.parametrize("name", sorted(BUILTIN_EXAMPLES))
def test_grasps_round_trip_and_match_the_schema(name):
    g = builtin_example(name)
    doc = io.grasp_to_dict(g)
    back = io.grasp_from_dict(json.loads(io.dumps(doc)), name)
    assert_allclose(back.positions, g.positions, rtol=0, atol=0)
    assert_allclose(back.normals, g.normals, rtol=1e-15)
    assert back.models == g.models
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(doc, "grasp") == []

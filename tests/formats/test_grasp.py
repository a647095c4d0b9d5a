"""exgrasp.formats.grasp: grasp files, their field messages and round trips."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exgrasp.io as io
from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality
from exgrasp.core.task import ball_task
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.fields import Ctx
from exgrasp.formats.grasp import (
    auto_torque_scale,
    contact_model_from_dict,
    grasp_from_dict,
    grasp_to_dict,
    load_grasp,
    posture_from_dict,
)
from exgrasp.formats.jsonfile import dumps
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example
from exgrasp.tol import LIMITS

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


def _doc(**changes) -> dict:
    doc = grasp_doc()
    doc.update(changes)
    return doc


def test_contact_models_defaults_and_limits():
    ctx = Ctx("g.json").at("contact_model")
    assert contact_model_from_dict({"type": "hard"}, ctx) == ContactModel("hard", 0.5, 6)
    assert contact_model_from_dict({"type": "frictionless"}, ctx) == ContactModel("frictionless",
                                                                                  0.0, 1)
    soft = contact_model_from_dict({"type": "soft", "friction": 1, "edges": 8, "torsion": 0.01}, ctx)
    assert soft == ContactModel("soft", 1.0, 8, torsion=0.01)
    for bad, message in [
        ({"type": "sticky"}, 'g.json: contact_model.type: expected one of frictionless, hard, soft, '
                             'got "sticky"'),
        ({"type": "frictionless", "friction": 0.5}, 'g.json: contact_model.friction: unknown field'),
        ({"type": "hard", "torsion": 0.1}, 'g.json: contact_model.torsion: unknown field'),
        ({"type": "hard", "friction": LIMITS.friction * 50}, "g.json: contact_model.friction: expected "
                                                          "a finite number >= 0 and <= 100"),
        ({"type": "hard", "edges": 2}, "g.json: contact_model.edges: expected an integer >= 3 and "
                                       f"<= {LIMITS.edges}, got 2"),
        ({"type": "soft", "torsion": -1}, "g.json: contact_model.torsion: expected a finite number "
                                          ">= 0, got -1"),
    ]:
        with pytest.raises(InputError) as info:
            contact_model_from_dict(bad, ctx)
        assert str(info.value).startswith(message), str(info.value)


def test_mixed_models_links_and_hand_round_trip():
    doc = _doc(hand={"model": "allegro", "wrist": {"position": [0, 0, 0.2],
                                                    "quaternion": [1, 0, 0, 0]},
                     "joints": {"j0": 0.1, "j1": -0.2}})
    del doc["contact_model"]
    for i, c in enumerate(doc["contacts"]):
        c["contact_model"] = ({"type": "hard", "friction": 0.3} if i % 2 else
                              {"type": "soft", "friction": 0.8, "torsion": 0.005})
        c["link"] = f"link{i}"
    g = grasp_from_dict(doc, "g.json")
    assert g.models[0] == ContactModel("soft", 0.8, 6, torsion=0.005)
    assert g.models[1] == ContactModel("hard", 0.3, 6)
    assert g.links == tuple(f"link{i}" for i in range(8))
    back = grasp_from_dict(json.loads(dumps(grasp_to_dict(g))), "again")
    assert back.models == g.models and back.links == g.links and back.hand == g.hand
    assert_allclose(back.positions, g.positions, rtol=0, atol=0)


def test_links_on_some_contacts_only_are_refused():
    doc = _doc()
    doc["contacts"][0]["link"] = "palm"
    with pytest.raises(InputError, match=r"^g.json: contacts\[1\].link: expected a link name "
                                         r"\(every contact has one when any has\)"):
        grasp_from_dict(doc, "g.json")


def test_torque_scale_auto_is_the_largest_contact_distance_and_unit_free():
    doc = _doc(torque_scale="auto")
    g = grasp_from_dict(doc, "g.json")
    expected = np.linalg.norm(np.array([c["position"] for c in doc["contacts"]]), axis=1).max()
    assert_allclose(g.torque_scale, expected, rtol=1e-15)
    assert_allclose(auto_torque_scale(g.positions, g.center_of_mass), expected, rtol=1e-15)
    mm = _doc(torque_scale="auto", center_of_mass=[0, 0, 0])
    for c in mm["contacts"]:
        c["position"] = [1000 * x for x in c["position"]]
    g_mm = grasp_from_dict(mm, "mm.json")
    task = ball_task()
    assert_allclose(quality(g_mm.extremes()[0], task), quality(g.extremes()[0], task), rtol=1e-9)
    with pytest.raises(InputError, match=r'torque_scale: expected a length > 0 or "auto", got "big"'):
        grasp_from_dict(_doc(torque_scale="big"), "g.json")
    at_com = _doc(torque_scale="auto")
    for c in at_com["contacts"]:
        c["position"] = [0, 0, 0]
    with pytest.raises(InputError, match=r'^g.json: torque_scale: "auto" needs a contact away from '
                                         r"the center_of_mass"):
        grasp_from_dict(at_com, "g.json")


@pytest.mark.parametrize(("change", "message"), [
    ({"format": "exgrasp.grasp/2"}, 'g.json: format: expected "exgrasp.grasp/1", got '
                                    '"exgrasp.grasp/2"'),
    ({"contacts": []}, "g.json: contacts: expected a non-empty list of contacts, got []"),
    ({"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}] * (LIMITS.contacts + 1)},
     f'g.json: contacts: expected at most {LIMITS.contacts} contacts, got "{LIMITS.contacts + 1} contacts"'),
    ({"center_of_mass": [0, 0]}, "g.json: center_of_mass: expected 3 finite numbers, got [0, 0]"),
    ({"torque_scale": 0}, "g.json: torque_scale: expected a finite number >= 1e-12, got 0"),
    ({"name": ["x"]}, 'g.json: name: expected a string of at most 10000 characters, got ["x"]'),
    ({"colour": "red"}, 'g.json: colour: unknown field "colour"'),
])
def test_bad_grasp_fields_are_named(change, message):
    with pytest.raises(InputError) as info:
        grasp_from_dict(_doc(**change), "g.json")
    assert str(info.value).startswith(message), str(info.value)


def test_a_contact_without_a_model_is_named():
    doc = _doc()
    del doc["contact_model"]
    with pytest.raises(InputError, match=r"^g.json: contacts\[0\].contact_model: expected a contact "
                                         r"model \(here or in the top-level contact_model\), got "
                                         r"nothing"):
        grasp_from_dict(doc, "g.json")


def test_posture_normalises_and_checks():
    with pytest.warns(ExgraspWarning, match=r"p.json: hand.wrist.quaternion: quaternion has length "
                                            r"2; normalised"):
        p = posture_from_dict({"wrist": {"position": [0, 0, 1], "quaternion": [0, 2, 0, 0]},
                               "joints": {"a": 1}}, "p.json", "hand")
    assert p == {"wrist": {"position": [0.0, 0.0, 1.0], "quaternion": [0.0, 1.0, 0.0, 0.0]},
                 "joints": {"a": 1.0}}
    with pytest.raises(InputError, match=r"p.json: hand.wrist.quaternion: expected a nonzero "
                                         r"quaternion"):
        posture_from_dict({"wrist": {"position": [0, 0, 1], "quaternion": [0, 0, 0, 0]},
                           "joints": {}}, "p.json", "hand")
    with pytest.raises(InputError, match=r"p.json: hand.joints.a: expected a finite number"):
        posture_from_dict({"wrist": {"position": [0, 0, 1], "quaternion": [1, 0, 0, 0]},
                           "joints": {"a": "x"}}, "p.json", "hand")


def test_load_grasp_builtins_and_files(tmp_path):
    from exgrasp.planar.model import PlanarGrasp

    assert isinstance(load_grasp("builtin:disk-3-frictionless"), PlanarGrasp)
    g = load_grasp("builtin:mug-5-hard")
    assert isinstance(g, Grasp) and g.n_contacts == 5
    with pytest.raises(InputError, match="builtin:nope: unknown example"):
        load_grasp("builtin:nope")
    p = tmp_path / "g.json"
    p.write_text(dumps(grasp_to_dict(g)))
    assert_allclose(load_grasp(str(p)).positions, g.positions, rtol=0, atol=0)

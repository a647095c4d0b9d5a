"""Example grasps from a hand: contacts at a known pose, closing, the built-in examples, files."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from exgrasp.core.hull import Hull
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.io import grasp_from_dict, grasp_to_dict, schema_errors
from exgrasp.mesh.builtin import builtin_object
from exgrasp.tol import PHYSICS

from .conftest import ALLEGRO


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


def test_palm_flat_on_the_box_top_gives_palm_contacts_on_the_top_face(exhand):
    """Palm (half thickness 10 mm) turned to face -z, its centre 9.8 mm above the box's top
    face z = 0.03: only the palm touches, 0.2 mm deep, every contact on the top face with the
    outward normal +z and inside the palm's footprint."""
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.scene import Pose

    box = builtin_object("box")
    wrist = Pose((0.0, 0.0, 0.03 + 0.01 - 0.0002), (0.0, 1.0, 0.0, 0.0))  # 180 deg about x
    ex = _quiet(hand_example, exhand, box, wrist=wrist)
    assert set(ex.contacts.links) == {"palm"}
    assert len(ex.contacts) >= 3  # a face contact: several points, merged only within 5 mm
    np.testing.assert_allclose(ex.contacts.points[:, 2], 0.03, atol=1e-6)
    np.testing.assert_allclose(ex.contacts.normals, np.tile([0.0, 0.0, 1.0], (len(ex.contacts), 1)),
                               atol=1e-9)
    assert np.all(np.abs(ex.contacts.points[:, 0]) <= 0.04 + 1e-9)
    assert np.all(np.abs(ex.contacts.points[:, 1]) <= 0.04 + 1e-9)
    np.testing.assert_allclose(ex.penetration, 0.0002, atol=2e-5)
    assert ex.grasp.links == ex.contacts.links
    assert ex.grasp.hand["wrist"]["position"] == pytest.approx(list(wrist.position), abs=1e-12)


def test_no_contact_at_the_pose_is_refused(exhand):
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.scene import Pose

    with pytest.raises(InputError, match="does not touch"):
        _quiet(hand_example, exhand, builtin_object("box"), wrist=Pose((0, 0, 0.5), (1, 0, 0, 0)))


@pytest.mark.parametrize("name,palm", [("exhand-cylinder-power", True), ("exhand-mug-power", True),
                                       ("exhand-box-fingertip", False)])
def test_builtin_examples_are_force_closure_with_the_expected_links(name, palm):
    from exgrasp.hands.app import builtin_hand_example

    ex, _ = _quiet(builtin_hand_example, name)
    links = set(ex.contacts.links)
    assert ("palm" in links) == palm
    for finger in ("index", "middle", "ring", "thumb"):  # every finger touches with a phalanx
        assert any(link.startswith(finger + "_") and not link.endswith("_base") for link in links)
    assert ex.penetration <= PHYSICS.penetration
    assert ex.self_penetration == 0.0
    w, _, _ = ex.grasp.extremes()
    hull = Hull.of(w)  # spans R^6, else DegenerateExampleError
    assert hull.force_closure


def test_grasp_file_keeps_links_and_posture(cylinder_example):
    doc = grasp_to_dict(cylinder_example.grasp)
    text = json.dumps(doc)
    back = grasp_from_dict(json.loads(text), "ex.json")
    assert back.links == cylinder_example.grasp.links
    assert dict(back.hand["joints"]) == pytest.approx(dict(cylinder_example.grasp.hand["joints"]))
    np.testing.assert_allclose(back.positions, cylinder_example.grasp.positions, rtol=0, atol=0)
    assert schema_errors(json.loads(text), "grasp") == []
    again = grasp_to_dict(back)
    assert again["hand"] == doc["hand"]
    assert [c["link"] for c in again["contacts"]] == [c["link"] for c in doc["contacts"]]


def test_grasp_file_with_links_on_some_contacts_only_is_refused(cylinder_example):
    doc = grasp_to_dict(cylinder_example.grasp)
    del doc["contacts"][1]["link"]
    with pytest.raises(InputError, match=r"ex.json: contacts\[1\].link: expected a link name"):
        grasp_from_dict(doc, "ex.json")


def test_allegro_closes_on_the_mug_without_self_collision():
    """Regression: closing once swung two Allegro fingers 10 mm into each other."""
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.model import load_hand

    hand = _quiet(load_hand, str(ALLEGRO))
    ex = _quiet(hand_example, hand, builtin_object("mug"), close=True)
    assert len(set(ex.contacts.links)) >= 3
    assert set(ex.contacts.links) <= set(hand.links)
    assert ex.penetration <= PHYSICS.penetration
    assert ex.self_penetration <= 1e-4
    moved = [k for k, v in ex.joints.items() if abs(v) > 0.05]
    assert moved  # the fingers closed
    assert Hull.of(ex.grasp.extremes()[0]).force_closure


def test_scale_mismatch_warns(exhand):
    from exgrasp.hands.example import hand_example
    from exgrasp.mesh.objects import ObjectMesh

    cyl = builtin_object("cylinder")
    huge = ObjectMesh(cyl.vertices * 100.0, cyl.faces, "cylinder-in-cm", cyl.center_of_mass * 100.0,
                      cyl.watertight)
    with pytest.warns(ExgraspWarning, match="is the object in metres"):
        try:
            hand_example(exhand, huge, close=True)
        except InputError:
            pass  # whether the hand reaches it does not matter here


@pytest.mark.parametrize("change,match", [
    (lambda h: h["wrist"].update(quaternion=[0, 0, 0, 0]), r"hand.wrist.quaternion: expected a nonzero"),
    (lambda h: h["joints"].update(index_mcp="a"), r"hand.joints.index_mcp: expected a finite number"),
    (lambda h: h.update(extra=1), r"hand.extra: unknown field"),
])
def test_bad_hand_posture_in_a_grasp_file_is_refused(cylinder_example, change, match):
    doc = json.loads(json.dumps(grasp_to_dict(cylinder_example.grasp)))
    change(doc["hand"])
    with pytest.raises(InputError, match=match):
        grasp_from_dict(doc, "ex.json")
    assert schema_errors(doc, "grasp")  # the schema refuses it too

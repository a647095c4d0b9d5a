"""exgrasp.apps.snap: a rough example moved onto the object's surface, called directly.

The built-in sphere (radius 0.05 m, a faceted icosphere) gives known answers: a point
pushed out along a direction snaps back to about 0.05 m along it, normal along it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.apps.snap import Snapped, snap_example
from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_from_dict
from exgrasp.mesh.builtin import builtin_object

R = 0.05
FACETED = 2e-2
"""Relative distance of the icosphere's faces from the true sphere (3 subdivisions)."""


def _rough(tmp_path: Path, doc: dict) -> str:
    path = tmp_path / "rough.json"
    path.write_text(json.dumps(doc))
    return str(path)


def _directions(seed: int, n: int) -> np.ndarray:
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", range(3))
def test_points_off_the_sphere_snap_onto_it_with_outward_normals(tmp_path: Path, seed: int) -> None:
    d = _directions(seed, 4)
    com = builtin_object("sphere").center_of_mass
    rough = {"format": "exgrasp.grasp/1", "name": "mine",
             "contact_model": {"type": "hard", "friction": 0.5, "edges": 6},
             "contacts": [{"position": (com + 1.5 * R * x).tolist(), "name": f"c{i}"}
                          for i, x in enumerate(d)]}
    s = snap_example(_rough(tmp_path, rough), "builtin:sphere")
    assert isinstance(s, Snapped)
    pos = np.array([c["position"] for c in s.doc["contacts"]]) - com
    nor = np.array([c["normal"] for c in s.doc["contacts"]])
    assert_allclose(np.linalg.norm(pos, axis=1), R, rtol=FACETED)
    assert_allclose(np.einsum("ij,ij->i", pos / np.linalg.norm(pos, axis=1)[:, None], d), 1.0,
                    atol=FACETED)
    assert np.all(np.einsum("ij,ij->i", nor, d) > 1 - FACETED)  # outward
    assert_allclose(s.moved, np.linalg.norm(1.5 * R * d - pos, axis=1), rtol=1e-9, atol=1e-15)
    assert_allclose(s.moved, 0.5 * R, rtol=3 * FACETED)
    assert s.doc["object"] == "builtin:sphere" and s.doc["name"] == "mine"
    assert [c["name"] for c in s.doc["contacts"]] == [f"c{i}" for i in range(4)]
    assert_allclose(s.doc["center_of_mass"], com, rtol=0, atol=0)
    g = grasp_from_dict(s.doc)  # a valid grasp file, models kept
    assert {(m.type, m.friction, m.edges) for m in g.models} == {("hard", 0.5, 6)}


def test_with_a_centre_of_mass_positions_are_in_the_examples_frame(tmp_path: Path) -> None:
    com = np.array([1.0, 2.0, 3.0])
    rough = {"format": "exgrasp.grasp/1", "center_of_mass": com.tolist(),
             "contact_model": {"type": "frictionless"},
             "contacts": [{"position": (com + [0, 0, 2 * R]).tolist()}]}
    s = snap_example(_rough(tmp_path, rough), "builtin:sphere")
    assert_allclose(s.doc["contacts"][0]["position"], com + [0, 0, R], rtol=0, atol=FACETED * R)
    assert_allclose(s.doc["center_of_mass"], com, rtol=0, atol=0)
    assert_allclose(s.moved[0], R, rtol=FACETED)


def test_text_and_write_give_the_same_file_with_the_umask(tmp_path: Path) -> None:
    rough = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
             "contacts": [{"position": [0.0, 0.0, 0.2]}]}
    s = snap_example(_rough(tmp_path, rough), "builtin:sphere")
    assert s.text.endswith("\n") and json.loads(s.text) == s.doc
    out = tmp_path / "g.json"
    old = os.umask(0o077)
    try:
        s.write(str(out))
    finally:
        os.umask(old)
    assert out.read_text() == s.text and out.stat().st_mode & 0o777 == 0o600


@pytest.mark.parametrize(("doc", "field"), [
    ({"format": "exgrasp.task/1", "contacts": [{"position": [0, 0, 1]}]}, "format"),
    ({"format": "exgrasp.grasp/1", "contacts": []}, "contacts"),
    ({"format": "exgrasp.grasp/1", "contacts": [{"position": [0, 0, "a"]}]},
     r"contacts\[0\]\.position"),
    ({"format": "exgrasp.grasp/1", "contacts": [{"normal": [0, 0, 1]}]},
     r"contacts\[0\]\.position"),
])
def test_bad_rough_files_name_the_field(tmp_path: Path, doc: dict, field: str) -> None:
    with pytest.raises(InputError, match=rf"rough.json: {field}"):
        snap_example(_rough(tmp_path, doc), "builtin:sphere")

"""Reading space.json back (:mod:`exgrasp.regions.space_file`): only certified tetrahedra are drawn.

Documents are written here by hand (two tetrahedra of known volume), so every drawn point can be
checked against its tetrahedron's barycentric coordinates.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_to_dict
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions.space import SPACE_FORMAT
from exgrasp.regions.space_file import SPACE_FORMATS, is_space_file, load_space, space_from_dict

UNIT = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]  # volume 1/6
BIG = [[2, 0, 0], [4, 0, 0], [2, 2, 0], [2, 0, 2]]  # volume 8/6: 8 times as likely


def _doc(n_contacts: int = 5, **over) -> dict:
    example = builtin_example("mug-5-hard")
    contacts = [{"pieces": [UNIT, BIG], "normals": [[0, 0, 2]], "outer_bound": [UNIT]}
                for _ in range(n_contacts)]
    contacts[1] = {"pieces": [], "normals": [[1, 0, 0]], "halfspaces": [[1, 0, 0, 0]]}  # empty
    doc = {"format": SPACE_FORMAT, "example": grasp_to_dict(example), "task": {"type": "gravity"},
           "contacts": contacts, "guaranteed_quality": 0.1, "beta": 0.5, "example_quality": 0.2,
           "goal": "quality", "normals": "example"}
    doc.update(over)
    return doc


def _in_tet(p: np.ndarray, tet: np.ndarray) -> np.ndarray:
    a = np.asarray(tet, dtype=float)
    lam = np.linalg.solve((a[1:] - a[0]).T, (p - a[0]).T).T
    return (lam >= -1e-12).all(axis=1) & (lam.sum(axis=1) <= 1 + 1e-12)


def test_points_are_drawn_in_the_certified_pieces_by_volume() -> None:
    rf = space_from_dict(_doc(), "s.json", points=9000, seed=3)
    assert rf.example.n_contacts == 5 and len(rf.regions) == 5
    assert (rf.beta, rf.example_quality, rf.guaranteed_quality, rf.goal) == (0.5, 0.2, 0.1, "quality")
    region = rf.regions[0]
    assert region.positions.shape == (9000, 3)
    small, big = _in_tet(region.positions, UNIT), _in_tet(region.positions, BIG)
    assert (small | big).all()
    # volume-weighted choice of piece: 1/9 in the small one; 5 sigma of a binomial
    assert abs(small.mean() - 1 / 9) < 5 * np.sqrt((1 / 9) * (8 / 9) / 9000)
    assert_allclose(region.normals, np.tile([0, 0, 1.0], (9000, 1)), rtol=0)  # normalised
    assert rf.regions[1].positions.shape == (0, 3)  # no pieces: nothing drawn, never the halfspaces


def test_the_same_seed_draws_the_same_points() -> None:
    a = space_from_dict(_doc(), points=100, seed=1).regions[0].positions
    b = space_from_dict(_doc(), points=100, seed=1).regions[0].positions
    c = space_from_dict(_doc(), points=100, seed=2).regions[0].positions
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_shared_normals_and_version_1_polyhedra(tmp_path) -> None:
    doc = _doc(normals=[[0, 1, 0]])
    for c in doc["contacts"]:
        c.pop("normals")
    rf = space_from_dict(doc, points=10)
    assert_allclose(rf.regions[0].normals, np.tile([0, 1, 0.0], (10, 1)), rtol=0)
    # exgrasp.space/1: a certified polyhedron wrote only its vertices; they are the region
    old = _doc(format="exgrasp.space/1")
    old["contacts"][0] = {"certified": True, "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                          "normals": [[0, 0, 1]]}
    rf = space_from_dict(old, points=200)
    assert _in_tet(rf.regions[0].positions, UNIT).all()
    path = tmp_path / "space.json"
    path.write_text(json.dumps(_doc()))
    assert is_space_file(str(path)) and is_space_file(str(tmp_path))
    assert load_space(str(tmp_path), points=5).regions[0].positions.shape == (5, 3)
    (tmp_path / "other.json").write_text(json.dumps({"format": "exgrasp.regions/1"}))
    assert not is_space_file(str(tmp_path / "other.json"))
    assert SPACE_FORMATS == ("exgrasp.space/1", SPACE_FORMAT)


def _broken(path: str, value) -> dict:
    doc = _doc()
    node = doc
    *parents, last = path.split("/")
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    node[int(last) if isinstance(node, list) else last] = value
    return doc


@pytest.mark.parametrize(("path", "value", "message"), [
    ("format", "exgrasp.space/9", "s.json: format: expected one of exgrasp.space/1, exgrasp.space/2, "
                                  "got 'exgrasp.space/9'"),
    ("contacts", [], "s.json: contacts: expected a list of 5 entries"),
    ("contacts/2/pieces", [[[0, 0, 0]]], "s.json: contacts[2].pieces: expected a list of tetrahedra"),
    ("contacts/2/pieces", [[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, "x"]]],
     "s.json: contacts[2].pieces: expected a list of tetrahedra"),
    ("contacts/3", "region", "s.json: contacts[3]: expected an object, got str"),
    ("contacts/0/normals", [[0, 0, 0]], "s.json: contacts[0].normals: expected a list of [nx, ny, nz]"),
    ("beta", "half", "s.json: guaranteed_quality, beta: expected numbers"),
])
def test_bad_documents_give_one_line_errors(path: str, value, message: str) -> None:
    with pytest.raises(InputError) as info:
        space_from_dict(_broken(path, value), "s.json")
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


def test_missing_normals_are_named() -> None:
    doc = _doc(normals="example")
    doc["contacts"][4].pop("normals")
    with pytest.raises(InputError, match=r"^s.json: contacts\[4\].normals: expected a list of "
                                         r"\[nx, ny, nz\] \(the file's normals is 'example'\), got None$"):
        space_from_dict(doc, "s.json")


@pytest.mark.parametrize("pieces", [
    [[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, "x"]]],  # a non-number
    [UNIT, [[0, 0, 0], [1, 0, 0]]],  # ragged: one tetrahedron of two corners
])
def test_malformed_pieces_are_an_error_not_an_empty_region(pieces) -> None:
    """Bug found here: pieces numpy could not convert (non-numbers, ragged lists) were read as
    no pieces, so a malformed region was drawn from as empty instead of being refused."""
    doc = _doc()
    doc["contacts"][2]["pieces"] = pieces
    with pytest.raises(InputError, match=r"^s.json: contacts\[2\].pieces: expected a list of tetrahedra"):
        space_from_dict(doc, "s.json")

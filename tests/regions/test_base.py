"""The Regions result and the method dispatch (:mod:`exgrasp.regions.base`)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.core.task import gravity_task
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.base import METHODS, MemberSets, Regions, place_object


@pytest.fixture(scope="module")
def mug_family() -> Family:
    return Family.build(builtin_example("mug-5-hard"), gravity_task(), "quality", 0.8)


def test_place_object_puts_the_centre_of_mass_on_the_example_s(mug_family) -> None:
    mug = builtin_object("mug").translated([0.3, -0.1, 2.0])
    placed = place_object(mug, mug_family)
    assert_allclose(placed.center_of_mass, mug_family.example.center_of_mass, atol=1e-12)
    shift = np.broadcast_to(placed.center_of_mass - mug.center_of_mass, mug.vertices.shape)
    assert_allclose(placed.vertices - mug.vertices, shift, atol=1e-12)  # a translation


def test_sample_regions_fields_and_measures(mug_family) -> None:
    mug = builtin_object("mug").translated([0.3, -0.1, 2.0])
    r = compute_regions(mug_family, mug, "sample", samples=500, seed=4)
    assert isinstance(r, Regions) and r.method == "sample" and r.n_contacts == 5
    assert r.positions.shape == r.normals.shape == (500, 3) and r.members.shape == (5, 500)
    assert_allclose(r.weights, mug.area / 500, rtol=1e-12)
    assert_allclose(r.areas, r.members.sum(axis=1) * mug.area / 500, rtol=1e-12)
    assert_allclose(r.fractions, r.members.mean(axis=1), rtol=1e-12)
    assert_allclose(r.translation_from_mesh, mug_family.example.center_of_mass - mug.center_of_mass,
                    atol=1e-12)
    assert r.empty == [n for n in range(5) if not r.members[n].any()]
    for n in range(5):
        pos, nor = r.points(n)
        assert_allclose(pos, r.positions[r.members[n]], rtol=0)
        assert_allclose(nor, r.normals[r.members[n]], rtol=0)
        # every member is in W_n by the family's own test, every other candidate is not
        np.testing.assert_array_equal(mug_family.contains(n, r.positions, r.normals), r.members[n])
    t = r.timings
    assert set(t) >= {"hull", "epsilon", "regions", "total"}
    assert_allclose(t["total"], t["hull"] + t["epsilon"] + t["regions"], rtol=1e-12)
    assert r.params["samples"] == 500 and r.params["seed"] == 4


def test_the_same_seed_gives_the_same_regions(mug_family) -> None:
    a = compute_regions(mug_family, builtin_object("mug"), samples=300, seed=2)
    b = compute_regions(mug_family, builtin_object("mug"), samples=300, seed=2)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.members, b.members)


def test_member_sets_on_a_hand_made_result() -> None:
    class Three(MemberSets):
        positions = np.arange(9.0).reshape(3, 3)
        normals = np.eye(3)
        members = np.array([[True, False, True], [False, False, False]])

    s = Three()
    assert s.empty == [1]
    pos, nor = s.points(0)
    assert_allclose(pos, [[0, 1, 2], [6, 7, 8]], rtol=0)
    assert_allclose(nor, [[1, 0, 0], [0, 0, 1]], rtol=0)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"method": "guess"}, "method: expected one of sample, project, got 'guess'"),
    ({"at": "edges"}, "at: expected one of area, vertices, got 'edges'"),
    ({"samples": 0}, "samples: expected an integer >= 1, got 0"),
    ({"samples": True}, "samples: expected an integer >= 1, got True"),
    ({"samples": 2.5}, "samples: expected an integer >= 1, got 2.5"),
])
def test_bad_arguments_give_one_line_errors_naming_the_parameter(mug_family, kwargs, message) -> None:
    with pytest.raises(InputError) as info:
        compute_regions(mug_family, builtin_object("mug"), **kwargs)
    assert str(info.value) == message
    assert METHODS == ("sample", "project")

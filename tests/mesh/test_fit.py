"""exgrasp.mesh.fit: does an example sit on its object? Distances, normals, frames, units."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.grasp import Grasp
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_points
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.fit import (
    MILLIMETRE_SIZE,
    check_example_on_object,
    check_units,
    example_made_on,
    example_problems,
    mesh_size,
    nearest_on_surface,
    same_object,
    snap_points,
)
from exgrasp.tol import TOL


def test_nearest_on_surface_equals_the_brute_force_closest_points():
    mug = builtin_object("mug")
    pts = np.random.default_rng(0).normal(scale=0.07, size=(25, 3))
    fit = nearest_on_surface(mug, pts)
    closest, distance, face = closest_points(mug.vertices, mug.faces, pts)
    assert_allclose(fit.distance, distance, rtol=1e-9, atol=1e-12)
    assert_allclose(fit.closest, closest, rtol=0, atol=1e-9)
    assert_allclose(np.linalg.norm(fit.surface_normals, axis=1), 1.0, rtol=1e-12)
    # the normal reported is that of a face at the nearest distance (equal to ours, or a tie)
    on_face = np.array([closest_points(mug.vertices, mug.faces[[k]], p)[1][0]
                        for k, p in zip(face, pts, strict=True)])
    assert_allclose(on_face, distance, rtol=1e-9, atol=1e-12)


def test_snap_points_moves_points_onto_the_box():
    box = builtin_object("box")  # 0.1 x 0.08 x 0.06 m, centred
    fit = snap_points(box, [[0.2, 0.0, 0.0], [0.0, 0.0, -0.031]])
    assert_allclose(fit.closest, [[0.05, 0, 0], [0, 0, -0.03]], rtol=0, atol=1e-15)
    assert_allclose(fit.distance, [0.15, 0.001], rtol=1e-12)
    assert_allclose(fit.surface_normals, [[1, 0, 0], [0, 0, -1]], rtol=0, atol=1e-12)


def test_mesh_size_is_the_bounding_box_diagonal():
    assert_allclose(mesh_size(builtin_object("box")), np.sqrt(0.1**2 + 0.08**2 + 0.06**2),
                    rtol=1e-12)


def _box_grasp(positions, normals, com=(0.0, 0.0, 0.0)) -> Grasp:
    from exgrasp.core.contact import ContactModel

    return Grasp(np.array(positions, float), np.array(normals, float),
                 (ContactModel("hard", 0.5, 6),), np.array(com))


def test_builtin_examples_have_no_problems_on_their_objects():
    for name, obj in (("octahedron-8-hard", "octahedron"), ("mug-5-hard", "mug"),
                      ("basket-8-hard", "basket")):
        o = builtin_object(obj)
        assert example_problems(builtin_example(name), o, o, obj) == ([], False)


def test_off_surface_tilted_and_inward_contacts_are_named():
    box = builtin_object("box")
    size = mesh_size(box)
    g = _box_grasp([[0.05, 0, 0], [0.05 + 2 * TOL.surface_distance * size, 0, 0], [0, 0.04, 0],
                    [0, 0, 0.03]],
                   [[1, 0, 0], [1, 0, 0], [0, np.cos(0.7), np.sin(0.7)], [0, 0, -1]])
    problems, definite = example_problems(g, box, box, "box.stl")
    assert len(problems) == 3 and definite  # an inward normal is a certain mistake
    assert problems[0].startswith("contact 1 is 0.000283 from the surface of box.stl (0.2 % of its size")
    assert problems[1].startswith("contact 2's normal is 40 deg from the surface normal of box.stl")
    assert problems[2].startswith("contact 3's normal points into box.stl (angle 180 deg")


def test_positions_in_the_mesh_frame_are_diagnosed():
    """A mesh whose centre of mass is not at the origin, and an example made in the mesh's own
    coordinates with center_of_mass left at 0: the message says what center_of_mass to give."""
    own = builtin_object("box").translated([0.3, 0.0, 0.0])
    g = _box_grasp([[0.35, 0, 0], [0.25, 0, 0]], [[1, 0, 0], [-1, 0, 0]])
    with pytest.raises(InputError, match=r"^ex.json: contacts: the positions fit the mesh's own "
                                         r"frame, not the example's: set the example's "
                                         r"center_of_mass to \[0.3, 0, 0\]"):
        check_example_on_object(g, own, "box.stl", "ex.json", None)
    # given that centre of mass, the same positions fit
    fixed = _box_grasp(g.positions, g.normals, com=(0.3, 0.0, 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_example_on_object(fixed, own, "box.stl", "ex.json", None) == []


def test_small_problems_warn_and_cross_object_examples_are_silent():
    box = builtin_object("box")
    g = _box_grasp([[0.06, 0, 0]], [[1, 0, 0]])  # 1 cm off the surface
    with pytest.warns(ExgraspWarning, match=r"^ex.json: contact 0 is 0.01 from the surface"):
        problems = check_example_on_object(g, box, "builtin:box", "ex.json", None)
    assert len(problems) == 1
    with warnings.catch_warnings():  # made on another object: its contacts may float
        warnings.simplefilter("error")
        assert len(check_example_on_object(g, box, "builtin:box", "ex.json", "builtin:mug")) == 1
    with pytest.warns(ExgraspWarning):  # made on the same file name: the same object
        check_example_on_object(g, box, "parts/box.stl", "ex.json", "box.stl")


def test_same_object_and_example_made_on(tmp_path):
    assert same_object("a/mug.obj", "b/mug.obj") and same_object("x", "x")
    assert not same_object("mug.obj", "bowl.obj")
    assert example_made_on("builtin:mug-5-hard") == "builtin:mug"
    assert example_made_on("builtin:nope") is None
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"object": "parts/cup.stl", "contacts": []}))
    assert example_made_on(str(path)) == "parts/cup.stl"
    path.write_text(json.dumps({"object": 3}))
    assert example_made_on(str(path)) is None
    path.write_text("not json")
    assert example_made_on(str(path)) is None
    assert example_made_on(str(tmp_path / "missing.json")) is None


def test_check_units_warns_on_millimetres_with_torque_scale_1():
    box = builtin_object("box")
    g = builtin_example("octahedron-8-hard")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_units(g, box, "box") is False  # metres
    big = box.translated([0, 0, 0])
    from exgrasp.mesh.objects import ObjectMesh

    mm = ObjectMesh(big.vertices * 1000, big.faces, "mm.stl", [0, 0, 0], True)
    assert mesh_size(mm) > MILLIMETRE_SIZE
    with pytest.warns(ExgraspWarning, match=r'mm.stl is 141.4 length units across.*"torque_scale": '
                                            r'"auto"'):
        assert check_units(g, mm, "mm.stl") is True
    scaled = Grasp(g.positions, g.normals, g.models, g.center_of_mass, 50.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_units(scaled, mm, "mm.stl") is False  # a torque scale was given

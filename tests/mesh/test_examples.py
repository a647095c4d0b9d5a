"""exgrasp.mesh.examples: the built-in example grasps lie on their objects, as the paper's figures."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial import ConvexHull, QhullError

from exgrasp.errors import InputError
from exgrasp.mesh.builtin import BUILTIN_OBJECTS, builtin_object
from exgrasp.mesh.closest import closest_on_triangles, closest_points
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example, example_object

NAMES = sorted(BUILTIN_EXAMPLES)


def _origin_strictly_inside(w: np.ndarray) -> bool:
    """Force closure by scipy's Qhull directly (not exgrasp's hull code): every facet offset > 0."""
    try:
        hull = ConvexHull(w)
    except QhullError:  # not full-dimensional: the origin is not interior
        return False
    return bool(np.all(-hull.equations[:, -1] > 1e-9 * np.abs(w).max()))


@pytest.mark.parametrize("name", NAMES)
def test_contacts_lie_on_their_object_with_outward_normals(name):
    obj = builtin_object(example_object(name))
    g = builtin_example(name)
    assert example_object(name) in BUILTIN_OBJECTS
    assert_allclose(np.linalg.norm(g.normals, axis=1), 1.0, rtol=1e-12)
    _, distance, face = closest_points(obj.vertices, obj.faces, g.positions)
    size = float(np.linalg.norm(obj.bounds[1] - obj.bounds[0]))
    assert distance.max() <= 1e-9 * size, distance
    # the normal is the outward normal of a face the contact lies on (on an edge: one of them)
    tri = obj.vertices[obj.faces]
    for n in range(g.n_contacts):
        p = np.tile(g.positions[n], (len(tri), 1))
        d = np.linalg.norm(closest_on_triangles(p, tri[:, 0], tri[:, 1], tri[:, 2]) - p, axis=1)
        cos = obj.face_normals[d <= 1e-9 * size] @ g.normals[n]
        assert cos.max() > np.cos(np.radians(1.0)), (n, cos)
    assert_allclose(g.center_of_mass, obj.center_of_mass, rtol=0, atol=0)


def test_example_catalogue_and_errors():
    assert {"octahedron-8-hard", "octahedron-8-frictionless", "octahedron-12-frictionless",
            "mug-5-hard", "basket-8-hard"} <= set(NAMES)
    for name, (obj, description, _) in BUILTIN_EXAMPLES.items():
        assert obj == example_object(name) and description and "\n" not in description
    with pytest.raises(InputError, match=r"^builtin:nope: unknown example; known: .*mug-5-hard"):
        builtin_example("nope")
    g = builtin_example("mug-5-hard")
    assert g is not builtin_example("mug-5-hard")  # a fresh grasp each time, equal contents
    assert_allclose(builtin_example("mug-5-hard").positions, g.positions, rtol=0, atol=0)


def test_octahedron_8_is_one_contact_per_face_and_mirror_symmetric():
    g = builtin_example("octahedron-8-hard")
    octa = builtin_object("octahedron")
    assert g.n_contacts == 8
    _, _, face = closest_points(octa.vertices, octa.faces, g.positions)
    assert len(set(face.tolist())) == 8
    # mirror-symmetric through the centre: -p is a contact for every contact p
    d = np.linalg.norm(g.positions[:, None, :] + g.positions[None, :, :], axis=2)
    assert d.min(axis=1).max() < 1e-15
    # barycentric (0.5, 0.3, 0.2) of the face's (x, y, z) corners: |x| = 0.05 on every contact
    assert_allclose(np.abs(g.positions), np.tile([0.05, 0.03, 0.02], (8, 1)), rtol=1e-14)


@pytest.mark.parametrize(("name", "closure"), [
    ("octahedron-8-hard", True), ("octahedron-8-frictionless", True),
    ("octahedron-12-frictionless", False), ("mug-5-hard", True), ("basket-8-hard", True),
])
def test_force_closure_as_the_paper_says(name, closure):
    """Fig. 14's twelve frictionless contacts are not force-closure; the others are."""
    w = builtin_example(name).extremes()[0]
    if closure:
        assert _origin_strictly_inside(w)
    else:  # fig. 14: all contacts push up from below: the origin is not strictly inside
        assert not _origin_strictly_inside(w)

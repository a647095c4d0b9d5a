"""Landing with pruned triangles gives the closest points of the full search, on both
pruning paths (the compiled loops of ``land_kernel`` and numpy)."""

import numpy as np
import pytest

from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_points
from exgrasp.regions.connected import land


@pytest.fixture(autouse=True, params=["compiled", "numpy"])
def pruning(request):
    """Every test here runs on both paths (the compiled one only with numba)."""
    if request.param == "compiled" and not HAVE_NUMBA:
        pytest.skip("numba not installed (the 'fast' extra): only the numpy pruning runs")
    with use_kernel(request.param == "compiled"):
        yield request.param


@pytest.mark.parametrize("name", ["mug", "bowl", "octahedron", "cylinder"])
def test_landing_equals_the_search_over_every_triangle(name):
    obj = builtin_object(name)
    rng = np.random.default_rng(len(name))
    lo, hi = obj.bounds
    # points inside, on and just off the surface (landing refuses only far ones)
    pts = np.vstack([lo + rng.uniform(-0.01, 1.01, size=(40, 3)) * (hi - lo),
                     obj.vertices[rng.choice(len(obj.vertices), 5)]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)


@pytest.mark.parametrize("offset", [1e3, -2.5e4])
def test_landing_far_from_the_origin_keeps_every_triangle_that_can_win(offset):
    """The bounds come from ``|a|^2 - 2 a.c + |c|^2``, which cancels badly far from the
    origin; widened by its rounding bound, it must still keep the winning triangle."""
    from exgrasp.mesh.objects import ObjectMesh

    base = builtin_object("mug")
    shift = offset * np.array([1.0, -0.5, 0.3])
    obj = ObjectMesh(base.vertices + shift, base.faces, "mug shifted", base.center_of_mass + shift,
                     base.watertight)
    rng = np.random.default_rng(7)
    lo, hi = obj.bounds
    pts = np.vstack([lo + rng.uniform(-0.01, 1.01, size=(40, 3)) * (hi - lo),
                     obj.vertices[rng.choice(len(obj.vertices), 5)]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)


def _icosphere_mesh(subdivisions: int, radius: float = 0.05):
    import trimesh

    from exgrasp.mesh.objects import ObjectMesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64),
                      f"icosphere({subdivisions})", np.zeros(3), True)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_landing_equals_trimesh_closest_point_on_random_points(seed):
    """Independent side: trimesh's own closest-point search (distance to 1e-12 m)."""
    import trimesh

    obj = _icosphere_mesh(3)
    rng = np.random.default_rng(seed)
    # 21 points: more than one block of 8 contacts, inside, on and off the sphere
    pts = rng.normal(size=(21, 3))
    pts *= (rng.uniform(0.02, 0.08, size=21) / np.linalg.norm(pts, axis=1))[:, None]
    got = land(pts, obj)
    _, dist, _ = trimesh.proximity.closest_point(obj.to_trimesh(), pts)
    np.testing.assert_allclose(got.distance, dist, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(got.points - pts, axis=1), got.distance,
                               rtol=0, atol=1e-15)


def test_landing_on_a_mesh_of_very_uneven_triangles():
    """A long thin triangle next to small ones: the bound with the mesh's longest edge
    keeps them all, the triangle's own edge prunes, and the answer stays exact."""
    import trimesh

    from exgrasp.mesh.objects import ObjectMesh

    base = trimesh.creation.box(extents=(0.01, 0.01, 0.01))
    # a sliver far longer than the box's edges, away from it
    sliver_v = np.array([[0.1, 0.0, 0.0], [0.1, 0.001, 0.0], [1.1, 0.0005, 0.0]])
    v = np.vstack([base.vertices, sliver_v])
    f = np.vstack([base.faces, np.array([[8, 9, 10]])])
    obj = ObjectMesh(v, f, "box and sliver", np.zeros(3), False)
    rng = np.random.default_rng(3)
    pts = np.vstack([rng.uniform(-0.02, 0.02, size=(10, 3)),
                     [[0.6, 0.0005, 0.01], [1.2, 0.0, 0.0], [0.05, 0.0, 0.0]]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)


def test_a_vertex_of_no_face_is_not_a_landing_point():
    """A vertex referenced by no face is not on the surface: a contact next to it lands
    on the faces (as the full search says), not on it."""
    from exgrasp.mesh.objects import ObjectMesh

    base = builtin_object("octahedron")
    lone = np.array([[0.0, 0.0, 0.2]])
    obj = ObjectMesh(np.vstack([base.vertices, lone]), base.faces, "octahedron + lone vertex",
                     base.center_of_mass, False)
    pts = lone + np.array([[0.0, 0.0, 1e-4], [1e-4, 0.0, 0.0]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)
    assert np.all(got.distance > 0.05)  # the lone vertex is 1e-4 m away; the faces are not


@pytest.mark.parametrize("name", ["mug", "bowl"])
def test_landing_with_the_exact_test_in_numpy_is_the_same(monkeypatch, pruning, name):
    """Where numpy's einsum sums otherwise than the compiled exact test, landing runs that
    test in numpy on the pruned pairs: the same answer, on a mesh whose pruning data (kept
    on it) the compiled path computed first."""
    from exgrasp.mesh.objects import ObjectMesh
    from exgrasp.regions import connected

    base = builtin_object(name)
    obj = ObjectMesh(base.vertices, base.faces, base.source, base.center_of_mass, False)
    rng = np.random.default_rng(2)
    lo, hi = obj.bounds
    pts = lo + rng.uniform(-0.01, 1.01, size=(30, 3)) * (hi - lo)
    first = land(pts, obj)
    monkeypatch.setattr(connected, "exact_test_compiled", lambda: False)
    again = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    for got in (first, again):
        np.testing.assert_array_equal(got.points, want)
        np.testing.assert_array_equal(got.distance, dist)


def test_landing_on_a_placed_mesh_twice_reuses_its_pruning_data(pruning):
    """The face reach is kept on the placed mesh, the placement on the original: a second
    landing on the same placement gives the same answer from the kept data."""
    from exgrasp.mesh.objects import ObjectMesh

    base = builtin_object("mug")
    obj = ObjectMesh(base.vertices, base.faces, base.source, base.center_of_mass, False)
    placed = obj.translated([0.2, -0.1, 0.05])
    pts = placed.vertices[::97] + 1e-4
    a = land(pts, placed)
    again = obj.translated([0.2, -0.1, 0.05])
    assert again is placed
    if pruning == "compiled":  # kept on the mesh: not computed again
        again.derived("connected.face_reach", lambda: pytest.fail("face reach computed again"))
    b = land(pts, again)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.distance, b.distance)
    want, dist, _ = closest_points(placed.vertices, placed.faces, pts)
    np.testing.assert_array_equal(a.points, want)
    np.testing.assert_array_equal(a.distance, dist)

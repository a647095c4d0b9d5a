"""exgrasp.mesh.objects: the ObjectMesh dataclass, vertex candidates and surface sampling."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
import trimesh
from scipy import stats

from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.objects import ObjectMesh, sample_surface, vertex_candidates

# --------------------------------------------------------------------------------------
# The dataclass
# --------------------------------------------------------------------------------------


def test_objectmesh_is_immutable():
    mesh = builtin_object("box")
    with pytest.raises(dataclasses.FrozenInstanceError):
        mesh.source = "x"  # type: ignore[misc]
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        mesh.faces[0, 0] = 1
    assert "builtin:box" in repr(mesh) and "faces=12" in repr(mesh)


def test_translated_moves_vertices_and_com_keeps_area():
    mesh = builtin_object("mug")
    offset = np.array([0.3, -0.2, 0.1])
    moved = mesh.translated(offset)
    np.testing.assert_allclose(moved.vertices, mesh.vertices + offset, atol=1e-15)
    np.testing.assert_allclose(moved.center_of_mass, offset, atol=1e-15)
    np.testing.assert_allclose(moved.area, mesh.area, rtol=1e-12)
    np.testing.assert_allclose(moved.face_normals, mesh.face_normals, atol=1e-12)
    assert np.array_equal(moved.faces, mesh.faces)
    assert moved.source == mesh.source and moved.watertight
    assert not moved.vertices.flags.writeable
    # recomputed volume centroid follows (atol 1e-12 m)
    np.testing.assert_allclose(moved.to_trimesh().center_mass, offset, atol=1e-12)
    with pytest.raises(InputError):
        mesh.translated([1.0, 2.0])
    with pytest.raises(InputError):
        mesh.translated([np.nan, 0.0, 0.0])


def test_objectmesh_pickle_and_trimesh_copy():
    mesh = builtin_object("bowl")
    back = pickle.loads(pickle.dumps(mesh))
    assert np.array_equal(back.vertices, mesh.vertices)
    assert np.array_equal(back.faces, mesh.faces)
    assert back.source == mesh.source and back.watertight == mesh.watertight
    assert not back.vertices.flags.writeable and not back.face_normals.flags.writeable
    tm = mesh.to_trimesh()
    tm.vertices[0] = [9.0, 9.0, 9.0]
    assert not np.allclose(mesh.vertices[0], 9.0)


def test_objectmesh_validates():
    v = np.eye(3)
    ObjectMesh(v, [[0, 1, 2]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="vertices"):
        ObjectMesh(np.zeros((3, 2)), [[0, 1, 2]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="faces"):
        ObjectMesh(v, [[0, 1, 3]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="faces"):
        ObjectMesh(v, [[0.0, 1.0, 2.0]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="center_of_mass"):
        ObjectMesh(v, [[0, 1, 2]], "t", [0, 0], False)
    with pytest.raises(InputError, match="vertices"):
        ObjectMesh(np.full((3, 3), np.inf), [[0, 1, 2]], "t", [0, 0, 0], False)


def test_vertex_candidates():
    sphere = builtin_object("sphere")
    pos, nrm = vertex_candidates(sphere)
    assert pos.shape == nrm.shape == (len(sphere.vertices), 3)
    assert np.array_equal(pos, sphere.vertices)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    # on an icosphere the area-weighted vertex normal is radial to within 1 degree
    radial = pos / np.linalg.norm(pos, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", nrm, radial) > math.cos(math.radians(1.0)))
    octa = builtin_object("octahedron")
    _, n_oct = vertex_candidates(octa)
    # at the octahedron's vertices the normal is the axis direction (atol 1e-12)
    np.testing.assert_allclose(n_oct, octa.vertices / 0.1, atol=1e-12)


# --------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------


def test_sample_surface_is_deterministic():
    mesh = builtin_object("mug")
    a = sample_surface(mesh, 1000, seed=3)
    b = sample_surface(mesh, 1000, seed=3)
    c = sample_surface(mesh, 1000, seed=4)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    assert np.array_equal(sample_surface(mesh, 10)[0], sample_surface(mesh, 10, seed=0)[0])
    pos, nrm, face = sample_surface(mesh, 5, seed=None)
    assert pos.shape == nrm.shape == (5, 3) and face.shape == (5,)


@pytest.mark.parametrize("name", ["mug", "bowl", "basket"])
def test_samples_lie_on_their_faces(name):
    mesh = builtin_object(name)
    pos, nrm, face = sample_surface(mesh, 20_000, seed=1)
    assert pos.dtype == np.float64 and nrm.dtype == np.float64 and face.dtype == np.int64
    assert face.min() >= 0 and face.max() < len(mesh.faces)
    # barycentric check: p = a + u (b - a) + v (c - a), u, v >= 0, u + v <= 1;
    # residual of the fit within atol 1e-12 m, coordinates within 1e-9
    tri = mesh.vertices[mesh.faces[face]]
    a = tri[:, 0]
    basis = np.stack([tri[:, 1] - a, tri[:, 2] - a], axis=2)  # (S, 3, 2)
    gram = np.einsum("sik,sil->skl", basis, basis)
    rhs = np.einsum("sik,si->sk", basis, pos - a)
    coords = np.linalg.solve(gram, rhs[..., None])[..., 0]
    recon = a + np.einsum("sik,sk->si", basis, coords)
    np.testing.assert_allclose(recon, pos, rtol=0, atol=1e-12)
    assert np.all(coords >= -1e-9) and np.all(coords.sum(axis=1) <= 1 + 1e-9)
    # normals: unit (atol 1e-12) and exactly the sampled face's normal
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    assert np.array_equal(nrm, mesh.face_normals[face])


def test_samples_on_surface_by_trimesh_proximity():
    mesh = builtin_object("bowl")
    pos, _, _ = sample_surface(mesh, 500, seed=2)
    _, dist, _ = trimesh.proximity.closest_point(mesh.to_trimesh(), pos)
    assert np.all(dist < 1e-12)  # metres


@pytest.mark.parametrize("name", ["box", "basket"])
def test_sampling_is_area_uniform_across_faces(name):
    # faces of very different areas; chi-square goodness of fit of per-face counts.
    # Statistical tolerance: rejecting at p < 1e-4 (a false alarm 1 time in 10^4; the
    # seed is fixed, so the test is deterministic)
    mesh = builtin_object(name)
    count = 200_000
    _, _, face = sample_surface(mesh, count, seed=11)
    observed = np.bincount(face, minlength=len(mesh.faces))
    expected = count * mesh.face_areas / mesh.area
    assert stats.chisquare(observed, expected).pvalue > 1e-4


def test_sampling_is_uniform_within_a_face():
    # one triangle split into its 4 midpoint sub-triangles of equal area: counts must be
    # equal (chi-square, p > 1e-4), and the mean point is the centroid (5 sigma)
    mesh = ObjectMesh(
        np.array([[0, 0, 0], [1, 0, 0], [0.3, 2, 0]], float), [[0, 1, 2]], "tri", [0, 0, 0], False
    )
    count = 100_000
    pos, nrm, _ = sample_surface(mesh, count, seed=5)
    np.testing.assert_allclose(nrm, [[0, 0, 1]] * count, atol=1e-12)
    a, b, c = mesh.vertices
    m = np.linalg.solve(np.stack([b - a, c - a], axis=1)[:2], (pos - a)[:, :2].T).T
    u, v = m[:, 0], m[:, 1]
    region = np.where(u > 0.5, 1, np.where(v > 0.5, 2, np.where(u + v < 0.5, 0, 3)))
    assert stats.chisquare(np.bincount(region, minlength=4)).pvalue > 1e-4
    sigma = pos[:, :2].std(axis=0) / math.sqrt(count)
    assert np.all(np.abs(pos[:, :2].mean(axis=0) - mesh.vertices[:, :2].mean(axis=0)) < 5 * sigma)


def test_sample_surface_arguments():
    mesh = builtin_object("box")
    pos, nrm, face = sample_surface(mesh, 0)
    assert pos.shape == (0, 3) and nrm.shape == (0, 3) and face.shape == (0,)
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(InputError):
            sample_surface(mesh, bad)  # type: ignore[arg-type]


def test_sample_surface_million_shape():
    # speed is measured in benchmarks/, never asserted here
    pos, nrm, face = sample_surface(builtin_object("mug"), 1_000_000, seed=0)
    assert pos.shape == (1_000_000, 3) and nrm.shape == (1_000_000, 3)
    assert face.shape == (1_000_000,)


# --------------------------------------------------------------------------------------
# Loading files
# --------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------




def test_translated_keeps_the_normals_and_areas_and_they_match_recomputed_ones():
    """A translation changes no normal and no area: the moved mesh holds its original's
    (exactly), which agree with the ones recomputed from the moved vertices to rounding."""
    mesh = builtin_object("mug")
    offset = np.array([12.5, -3.25, 0.125])
    moved = mesh.translated(offset)
    assert np.array_equal(moved.face_normals, mesh.face_normals)
    assert np.array_equal(moved.face_areas, mesh.face_areas)
    assert np.array_equal(moved.vertex_normals, mesh.vertex_normals)
    # recomputed from vertices 12 m from the origin, the small faces' normals lose digits
    # (1e-12 here): the kept ones are the more accurate
    fresh = ObjectMesh(moved.vertices, moved.faces, "fresh", moved.center_of_mass, True)
    np.testing.assert_allclose(moved.face_normals, fresh.face_normals, rtol=0, atol=1e-9)
    np.testing.assert_allclose(moved.face_areas, fresh.face_areas, rtol=1e-6, atol=0)
    np.testing.assert_allclose(moved.vertex_normals, fresh.vertex_normals, rtol=0, atol=1e-9)
    for a in (moved.vertices, moved.faces, moved.center_of_mass, moved.face_normals,
              moved.face_areas, moved.vertex_normals):
        assert not a.flags.writeable
    # the original is untouched and moving back gives its vertices to rounding
    back = moved.translated(-offset)
    np.testing.assert_allclose(back.vertices, mesh.vertices, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(mesh.bounds, np.stack([mesh.vertices.min(axis=0),
                                                         mesh.vertices.max(axis=0)]))


def test_translated_out_of_the_float_range_is_an_input_error():
    mesh = builtin_object("box")
    with pytest.raises(InputError, match=r"builtin:box: translated: offset .* out of the "
                                         r"floating-point range"):
        mesh.translated([1.7e308, 1.7e308, 0.0]).translated([1.7e308, 0.0, 0.0])


def test_pickle_of_a_translated_mesh_keeps_its_normals_and_areas():
    moved = builtin_object("bowl").translated([0.3, 0.2, -0.1])
    back = pickle.loads(pickle.dumps(moved))
    for name in ("vertices", "faces", "center_of_mass", "face_normals", "face_areas",
                 "vertex_normals"):
        assert np.array_equal(getattr(back, name), getattr(moved, name)), name
        assert not getattr(back, name).flags.writeable, name
    assert back.source == moved.source and back.watertight == moved.watertight


def test_unpickling_normals_of_the_wrong_shape_is_an_input_error():
    mesh = builtin_object("box")
    fn, args = mesh.__reduce__()
    bad = list(args)
    bad[5] = np.zeros((3, 3))  # face normals of 3 faces for a 12-face box
    with pytest.raises(InputError, match="builtin:box: pickled normals and areas do not fit"):
        fn(*bad)


# --------------------------------------------------------------------------------------
# Derived data kept on the mesh (issue 14)
# --------------------------------------------------------------------------------------


def _fresh(name: str = "mug") -> ObjectMesh:
    base = builtin_object(name)
    return ObjectMesh(base.vertices, base.faces, base.source, base.center_of_mass,
                      base.watertight)


def test_derived_is_computed_once_per_mesh_and_shared_only_when_translation_invariant():
    mesh = _fresh()
    calls = []

    def compute(tag):
        def run():
            calls.append(tag)
            return np.array([len(calls)])
        return run

    own = mesh.derived("test.own", compute("own"))
    assert mesh.derived("test.own", compute("own")) is own and calls == ["own"]
    kept = mesh.derived("test.kept", compute("kept"), translation_invariant=True)
    moved = mesh.translated([0.1, 0.0, -0.2])
    # the invariant value is the original's; the other is computed again for the copy
    assert moved.derived("test.kept", compute("kept"), translation_invariant=True) is kept
    assert moved.derived("test.own", compute("own")) is not own
    assert calls == ["own", "kept", "own"]
    # what a copy computes first, invariant, its original sees too
    late = moved.derived("test.late", compute("late"), translation_invariant=True)
    assert mesh.derived("test.late", compute("late"), translation_invariant=True) is late
    # a new mesh of the same arrays starts empty
    assert _fresh().derived("test.kept", compute("kept"), translation_invariant=True) is not kept


def test_translated_remembers_its_last_placement_bit_for_bit():
    mesh = _fresh()
    a = mesh.translated([0.3, -0.2, 0.1])
    assert mesh.translated(np.array([0.3, -0.2, 0.1])) is a
    b = mesh.translated([0.3, -0.2, np.nextafter(0.1, 1.0)])  # the next float up: a new mesh
    assert b is not a and not np.array_equal(b.vertices, a.vertices)
    c = mesh.translated([-0.0, 0.0, 0.0])
    assert mesh.translated([0.0, 0.0, 0.0]) is not c  # -0.0 and 0.0 differ in their bits
    np.testing.assert_array_equal(mesh.translated([0.3, -0.2, 0.1]).vertices,
                                  mesh.vertices + np.array([0.3, -0.2, 0.1]))


def test_bounds_are_computed_once_read_only_and_those_of_the_vertices():
    mesh = _fresh("bowl")
    b = mesh.bounds
    assert mesh.bounds is b and not b.flags.writeable
    np.testing.assert_array_equal(b, [mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)])
    moved = mesh.translated([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(moved.bounds, [moved.vertices.min(axis=0),
                                                 moved.vertices.max(axis=0)])


def test_a_pickled_mesh_comes_back_without_the_derived_data():
    mesh = _fresh()
    mesh.derived("test.kept", lambda: np.zeros(2), translation_invariant=True)
    moved = mesh.translated([0.0, 1.0, 0.0])
    back = pickle.loads(pickle.dumps(moved))
    calls = []
    back.derived("test.kept", lambda: calls.append(1) or np.ones(2), translation_invariant=True)
    assert calls == [1]
    np.testing.assert_array_equal(back.bounds, moved.bounds)

"""exgrasp.mesh.geometry: normals, areas and centroids on plain arrays, against known values and trimesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.mesh.builtin import BUILTIN_OBJECTS, builtin_object
from exgrasp.mesh.geometry import (
    face_geometry,
    readonly,
    signed_volumes6,
    surface_centroid,
    vertex_normals,
    volume_centroid,
)

UNIT_TET = (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
            np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
"""The unit corner tetrahedron, wound outward: volume 1/6, centroid (1/4, 1/4, 1/4)."""


def test_face_geometry_known_values():
    v = np.array([[0.0, 0, 0], [2, 0, 0], [0, 3, 0], [1, 1, 0]])
    normals, areas = face_geometry(v, np.array([[0, 1, 2], [0, 2, 1], [0, 1, 1]]))
    assert_allclose(normals, [[0, 0, 1], [0, 0, -1], [0, 0, 0]], rtol=0, atol=0)  # right-hand rule
    assert_allclose(areas, [3.0, 3.0, 0.0], rtol=1e-15)  # a zero-area face: zero normal


def test_unit_tetrahedron_volume_and_centroids():
    v, f = UNIT_TET
    volume, centroid = volume_centroid(v, f)
    assert_allclose(volume, 1 / 6, rtol=1e-15)
    assert_allclose(centroid, [0.25, 0.25, 0.25], rtol=1e-14)
    inverted_volume, same = volume_centroid(v, f[:, ::-1])
    assert_allclose(inverted_volume, -1 / 6, rtol=1e-15)  # normals inward: negative
    assert_allclose(same, centroid, rtol=1e-14)
    # surface centroid: area-weighted face centres (three right triangles of area 1/2, one of
    # area sqrt(3)/2)
    centres = v[f].mean(axis=1)
    areas = np.array([0.5, 0.5, 0.5, np.sqrt(3) / 2])
    assert_allclose(surface_centroid(v, f), (areas[:, None] * centres).sum(0) / areas.sum(),
                    rtol=1e-14)


def test_signed_volumes_sum_to_six_times_the_volume_from_any_origin():
    v, f = UNIT_TET
    for origin in ([0.0, 0, 0], [5.0, -3, 2]):
        v6, a, b, c = signed_volumes6(v, f, np.array(origin))
        assert_allclose(v6.sum(), 1.0, rtol=1e-13)
        assert_allclose(a, v[f[:, 0]] - origin, rtol=0, atol=0)
        assert b.shape == c.shape == (4, 3)


@pytest.mark.parametrize("name", sorted(BUILTIN_OBJECTS))
def test_geometry_of_the_builtins_equals_trimesh(name):
    mesh = builtin_object(name)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    normals, areas = face_geometry(mesh.vertices, mesh.faces)
    assert_allclose(normals, tm.face_normals, rtol=0, atol=1e-12)
    assert_allclose(areas, tm.area_faces, rtol=1e-12)
    volume, centroid = volume_centroid(mesh.vertices, mesh.faces)
    assert_allclose(volume, tm.volume, rtol=1e-10)
    assert_allclose(centroid, tm.center_mass, rtol=0, atol=1e-12)
    surface = (tm.area_faces[:, None] * tm.triangles_center).sum(axis=0) / tm.area
    assert_allclose(surface_centroid(mesh.vertices, mesh.faces), surface, rtol=0, atol=1e-12)


@given(st.integers(0, 2**32 - 1))
def test_centroids_follow_rigid_motions(seed):
    """Volume and centroids are invariant under rotation plus translation (1e-12 relative)."""
    rng = np.random.default_rng(seed)
    mesh = builtin_object(("mug", "bowl", "box")[seed % 3])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))  # a rotation, not a reflection
    t = rng.normal(size=3)
    moved = mesh.vertices @ q.T + t
    vol, cen = volume_centroid(mesh.vertices, mesh.faces)
    vol2, cen2 = volume_centroid(moved, mesh.faces)
    assert_allclose(vol2, vol, rtol=1e-10)
    assert_allclose(cen2, cen @ q.T + t, rtol=0, atol=1e-12)
    assert_allclose(surface_centroid(moved, mesh.faces),
                    surface_centroid(mesh.vertices, mesh.faces) @ q.T + t, rtol=0, atol=1e-12)


def test_degenerate_surfaces_have_nan_centroids():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])  # collinear: no area, no volume
    f = np.array([[0, 1, 2]])
    volume, centroid = volume_centroid(v, f)
    assert volume == 0.0 and np.isnan(centroid).all()
    assert np.isnan(surface_centroid(v, f)).all()


def test_vertex_normals_area_weighted_and_zero_without_faces():
    # two faces sharing vertex 0: one in the xy plane (area 2), one in the xz plane (area 0.5)
    v = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0], [1, 0, 0], [0, 0, -1], [9, 9, 9]])
    f = np.array([[0, 1, 2], [0, 3, 4]])
    fn, fa = face_geometry(v, f)
    assert_allclose(fa, [2.0, 0.5], rtol=1e-15)
    vn = vertex_normals(len(v), f, fn, fa)
    expected0 = 2.0 * fn[0] + 0.5 * fn[1]
    assert_allclose(vn[0], expected0 / np.linalg.norm(expected0), rtol=1e-14)
    assert_allclose(vn[1], fn[0], rtol=0, atol=0)
    assert_allclose(vn[5], 0.0, rtol=0, atol=0)  # vertex 5 has no face


def test_readonly_is_in_place():
    a = np.zeros(3)
    assert readonly(a) is a
    with pytest.raises(ValueError):
        a[0] = 1.0

"""exgrasp.mesh.closest: closest points on triangles, against a brute-force minimiser and trimesh."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_on_triangles, closest_points


def _brute_force(p, a, b, c):
    """Closest point of each triangle ``(a_k, b_k, c_k)`` (F, 3) to the point ``p`` (3,): the
    best of the three vertices, the clamped projections onto the three edges and, when it
    falls inside, the projection onto the plane (an independent computation)."""
    cands = [a, b, c]
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        t = np.einsum("ij,ij->i", p - u, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300)
        cands.append(u + np.clip(t, 0.0, 1.0)[:, None] * e)
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    ok = nn > 0
    q = p - (np.einsum("ij,ij->i", p - a, n) / np.where(ok, nn, 1.0))[:, None] * n
    # barycentric coordinates of q by Cramer's rule on the 2x2 Gram system
    e0, e1, r = b - a, c - a, q - a
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((e0, e0), (e0, e1), (e1, e1)))
    d20, d21 = np.einsum("ij,ij->i", r, e0), np.einsum("ij,ij->i", r, e1)
    det = d00 * d11 - d01 * d01
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (d11 * d20 - d01 * d21) / det
        t = (d00 * d21 - d01 * d20) / det
    inside = ok & (det > 0) & (s >= 0) & (t >= 0) & (s + t <= 1)
    cands.append(np.where(inside[:, None], q, a))  # a stands in where q is outside
    cands = np.stack(cands)  # (7, F, 3)
    best = np.argmin(np.linalg.norm(cands - p, axis=2), axis=0)
    return cands[best, np.arange(len(a))]


def test_known_regions_of_one_triangle():
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0])
    points = np.array([
        [0.2, 0.2, 5.0],     # above the interior -> its projection
        [-1.0, -1.0, 0.0],   # beyond vertex a
        [3.0, -0.5, 0.0],    # beyond vertex b
        [-0.2, 4.0, 1.0],    # beyond vertex c
        [0.5, -2.0, 0.0],    # beside edge ab
        [2.0, 2.0, 0.0],     # beside edge bc
        [-3.0, 0.5, -1.0],   # beside edge ca
    ])
    expected = np.array([[0.2, 0.2, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0.5, 0, 0], [0.5, 0.5, 0],
                         [0, 0.5, 0]])
    k = len(points)
    got = closest_on_triangles(points, np.tile(a, (k, 1)), np.tile(b, (k, 1)), np.tile(c, (k, 1)))
    assert_allclose(got, expected, rtol=0, atol=1e-15)


@given(st.integers(0, 2**32 - 1))
def test_closest_on_triangles_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    k = 50
    a, b, c = (rng.normal(size=(k, 3)) for _ in range(3))
    points = 2.0 * rng.normal(size=(k, 3))
    got = closest_on_triangles(points, a, b, c)
    ref = np.array([_brute_force(points[i], a[i : i + 1], b[i : i + 1], c[i : i + 1])[0]
                    for i in range(k)])
    d_got = np.linalg.norm(got - points, axis=1)
    d_ref = np.linalg.norm(ref - points, axis=1)
    assert_allclose(d_got, d_ref, rtol=1e-9, atol=1e-12)
    # and the point found lies on its triangle (barycentric coordinates in [0, 1])
    for i in range(k):
        m = np.column_stack([b[i] - a[i], c[i] - a[i]])
        (s, t), *_ = np.linalg.lstsq(m, got[i] - a[i], rcond=None)
        assert s >= -1e-9 and t >= -1e-9 and s + t <= 1 + 1e-9
        assert_allclose(a[i] + m @ [s, t], got[i], rtol=0, atol=1e-9)


def test_degenerate_triangles_give_a_point_on_them():
    """A triangle collapsed to a segment or a point: still a nearest point, no NaN."""
    p = np.array([[0.3, 1.0, 0.0], [5.0, 5.0, 5.0]])
    a = np.array([[0.0, 0, 0], [1.0, 1, 1]])
    b = np.array([[1.0, 0, 0], [1.0, 1, 1]])
    c = np.array([[2.0, 0, 0], [1.0, 1, 1]])  # collinear; a single point
    got = closest_on_triangles(p, a, b, c)
    assert np.isfinite(got).all()
    assert_allclose(got, [[0.3, 0, 0], [1, 1, 1]], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["octahedron", "mug", "bowl"])
def test_closest_points_equal_brute_force_over_every_triangle(name):
    mesh = builtin_object(name)
    rng = np.random.default_rng(len(name))
    points = rng.normal(scale=0.08, size=(40, 3))
    closest, distance, face = closest_points(mesh.vertices, mesh.faces, points)
    tri = mesh.vertices[mesh.faces]
    for i, p in enumerate(points):
        per_face = _brute_force(p, tri[:, 0], tri[:, 1], tri[:, 2])
        d = np.linalg.norm(per_face - p, axis=1)
        assert_allclose(distance[i], d.min(), rtol=1e-9, atol=1e-12)
        assert_allclose(d[face[i]], d.min(), rtol=1e-9, atol=1e-12)  # the face reported holds it
    assert_allclose(np.linalg.norm(closest - points, axis=1), distance, rtol=1e-12, atol=1e-15)


def test_closest_points_agree_with_trimesh_and_are_chunk_independent(monkeypatch):
    import trimesh

    import exgrasp.mesh.closest as closest_module

    mesh = builtin_object("sphere")
    rng = np.random.default_rng(9)
    points = rng.normal(scale=0.1, size=(30, 3))
    ours, dist, _ = closest_points(mesh.vertices, mesh.faces, points)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    _, tdist, _ = trimesh.proximity.closest_point(tm, points)
    assert_allclose(dist, tdist, rtol=1e-9, atol=1e-12)
    monkeypatch.setattr(closest_module, "_CHUNK", 2000)  # a few points per chunk
    again, dist2, _ = closest_points(mesh.vertices, mesh.faces, points)
    assert_allclose(again, ours, rtol=0, atol=0)
    assert_allclose(dist2, dist, rtol=0, atol=0)


def test_one_point_as_a_vector_and_points_on_the_surface():
    mesh = builtin_object("box")
    on = mesh.vertices[mesh.faces].mean(axis=1)  # face centres lie on the surface
    _, distance, face = closest_points(mesh.vertices, mesh.faces, on)
    assert_allclose(distance, 0.0, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(face, np.arange(len(mesh.faces)))
    closest, distance, _ = closest_points(mesh.vertices, mesh.faces, [0.0, 0.0, 1.0])
    assert closest.shape == (1, 3)
    assert_allclose(distance, [1.0 - 0.03], rtol=1e-12)  # the box is 0.06 m tall

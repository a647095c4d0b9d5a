"""The compiled landing pruning (:mod:`exgrasp.regions.land_kernel`): every triangle of least
distance is kept, against the full search over every triangle."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from exgrasp.core.membership.kernel import HAVE_NUMBA
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_on_triangles
from exgrasp.regions.land_kernel import face_reach, near_faces

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the compiled landing is not available to test")


def _all_distances(v: np.ndarray, f: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance of each point to every triangle, shape (K, F) (the full search)."""
    tri = v[f]
    k, n = len(p), len(f)
    q = closest_on_triangles(np.repeat(p, n, axis=0), np.tile(tri[:, 0], (k, 1)),
                             np.tile(tri[:, 1], (k, 1)), np.tile(tri[:, 2], (k, 1)))
    return np.linalg.norm(q.reshape(k, n, 3) - p[:, None, :], axis=2)


def test_face_reach_is_the_longest_edge_the_used_vertices_and_the_size() -> None:
    obj = builtin_object("mug")
    v = np.vstack([obj.vertices, [[1.0, 2.0, 2.0]]])  # a vertex of no face, |v| = 3
    longest, used, size = face_reach(v, obj.faces)
    tri = v[obj.faces]
    edges = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).max(axis=1)
    np.testing.assert_allclose(longest, edges, rtol=1e-15, atol=0)
    assert used[:-1].all() and not used[-1]
    np.testing.assert_allclose(size, 3.0, rtol=1e-15)


@pytest.mark.parametrize("name,offset", [("mug", 0.0), ("bowl", 0.0), ("cylinder", 0.0),
                                         ("mug", 2.5e4)])
def test_near_faces_keep_every_triangle_of_least_distance(name: str, offset: float) -> None:
    base = builtin_object(name)
    v = base.vertices + offset * np.array([1.0, -0.5, 0.3])
    f = base.faces
    rng = np.random.default_rng(11)
    lo, hi = v.min(axis=0), v.max(axis=0)
    pts = np.vstack([lo + rng.uniform(-0.05, 1.05, size=(30, 3)) * (hi - lo),
                     v[rng.choice(len(v), 4)]])
    who, face = near_faces(v, f, face_reach(v, f), pts)
    assert np.all(np.diff(who) >= 0)
    d = _all_distances(v, f, pts)
    for k in range(len(pts)):
        mine = face[who == k]
        assert len(mine) and np.all(np.diff(mine) > 0)  # ascending, unique
        winners = np.flatnonzero(d[k] == d[k].min())
        assert set(winners.tolist()) <= set(mine.tolist()), k


def test_near_faces_of_an_icosphere_are_few_and_hold_the_nearest_face() -> None:
    m = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(8, 3))
    pts *= (0.05 * rng.uniform(0.9, 1.1, size=8) / np.linalg.norm(pts, axis=1))[:, None]
    who, face = near_faces(v, f, face_reach(v, f), pts)
    _, _, nearest = trimesh.proximity.closest_point(m, pts)
    d = _all_distances(v, f, pts)
    for k in range(len(pts)):
        mine = face[who == k]
        assert int(np.argmin(d[k])) in mine
        assert np.isclose(d[k, nearest[k]], d[k].min(), rtol=0, atol=1e-12)
        assert len(mine) <= 40  # a neighbourhood, not the sphere (5,120 faces)

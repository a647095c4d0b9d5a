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


# ------------------------------------------------ the exact test and the seeds compiled (issue 14)


def _soup(rng: np.random.Generator, f: int) -> tuple[np.ndarray, np.ndarray]:
    """A triangle soup of ``f`` faces on shared vertices, with degenerate faces (a repeated
    corner, collinear corners), duplicated faces and a vertex of no face."""
    v = rng.normal(size=(f + 3, 3))
    faces = rng.integers(0, f + 2, size=(f, 3))  # vertex f + 2: in no face
    faces[: f // 8, 2] = faces[: f // 8, 0]
    v[f + 1] = 0.5 * (v[0] + v[1])  # collinear with 0 and 1
    faces[-1] = [0, 1, f + 1]
    faces[-2] = faces[0]
    return v, faces


@pytest.mark.parametrize("seed", range(6))
def test_land_points_are_closest_points_bit_for_bit(seed: int) -> None:
    """Points anywhere (at vertices, on edges, far off, zero coordinates) against a soup: the
    compiled prune and exact test give the points and distances of the full search."""
    from exgrasp.mesh.closest import closest_points
    from exgrasp.regions.land_kernel import first_corners, land_points

    rng = np.random.default_rng(seed)
    v, f = _soup(rng, 40 + 30 * seed)
    pts = np.vstack([rng.normal(size=(30, 3)) * 1.5, v[f[:5, 0]],
                     0.5 * (v[f[5:10, 0]] + v[f[5:10, 1]]), np.zeros((1, 3)), -np.zeros((1, 3)),
                     rng.normal(size=(3, 3)) * 50])
    want, dist, _ = closest_points(v, f, pts)
    for corners in (None, first_corners(f, len(v))):
        got, got_d = land_points(v, f, face_reach(v, f), pts, corners)
        assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
        assert np.array_equal(got_d, dist)


def test_land_points_on_an_icosphere_far_from_the_origin() -> None:
    from exgrasp.mesh.closest import closest_points
    from exgrasp.regions.land_kernel import land_points

    m = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    v = np.asarray(m.vertices) + np.array([2e3, -1e3, 5e2])
    f = np.asarray(m.faces, dtype=np.int64)
    rng = np.random.default_rng(11)
    pts = v[rng.choice(len(v), 20)] * (1 + 1e-7 * rng.normal(size=(20, 1)))
    want, dist, _ = closest_points(v, f, pts)
    got, got_d = land_points(v, f, face_reach(v, f), pts)
    assert np.array_equal(got, want) and np.array_equal(got_d, dist)


def test_the_einsum_check_holds_here_and_would_see_another_order() -> None:
    """On this numpy the compiled exact test is numpy's; the check's cases tell apart a
    closest-point test whose dot products are summed in coordinate order (the order a
    different numpy build could use)."""
    from exgrasp.regions.land_kernel import einsum_agrees, exact_test_compiled, probe_cases

    assert einsum_agrees() and exact_test_compiled()
    seen = 0
    for t, pts in probe_cases():
        a, b, c = (np.repeat(t[i : i + 1], len(pts), axis=0) for i in range(3))
        ab, ap = b - a, pts - a
        numpy_sum = np.einsum("ij,ij->i", ab, ap)
        in_order = (ab[:, 0] * ap[:, 0] + ab[:, 1] * ap[:, 1]) + ab[:, 2] * ap[:, 2]
        seen += int(np.count_nonzero(numpy_sum.view(np.uint64) != in_order.view(np.uint64)))
        assert closest_on_triangles(pts, a, b, c).shape == pts.shape
    assert seen > 0


@pytest.mark.parametrize("seed", range(5))
def test_nearest_rows_are_argmin_of_the_distances(seed: int) -> None:
    """Ties (repeated positions), near-ties whose roots round together, 2-D positions, a NaN."""
    from exgrasp.regions.connected import distances
    from exgrasp.regions.land_kernel import nearest_rows

    rng = np.random.default_rng(seed)
    dim = 2 if seed == 4 else 3
    pos = rng.normal(size=(500, dim))
    pos[250:300] = pos[0:50]  # exact ties: the first wins
    pts = np.vstack([rng.normal(size=(20, dim)), pos[260:270],
                     pos[:5] * (1 + 1e-16 * rng.normal(size=(5, 1)))])
    # near-ties: positions a few ulps apart around each point's nearest
    near = pos.copy()
    near[::7] = pts[rng.integers(len(pts), size=len(near[::7]))] + 1e-9 * (1 + 1e-15)
    for p in (pos, near):
        want = np.argmin(distances(p, pts), axis=1)
        assert np.array_equal(nearest_rows(p, pts), want)
    bad = pos.copy()
    bad[[3, 9]] = np.nan
    assert np.array_equal(nearest_rows(bad, pts), np.argmin(distances(bad, pts), axis=1))


def test_nearest_rows_keep_the_first_of_equal_roots_not_of_least_squares() -> None:
    """Positions all at about one distance from the point: their sums of squares differ in
    the last bits while several roots round to the same least distance, where argmin of the
    distances takes the first of them, not the one of least sum (which must happen here)."""
    from exgrasp.regions.connected import distances
    from exgrasp.regions.land_kernel import nearest_rows

    rng = np.random.default_rng(5)
    differ = 0
    for _ in range(40):
        u = rng.normal(size=(64, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        point = rng.normal(size=(1, 3))
        pos = point + 0.3 * u
        d = distances(pos, point)[0]
        total = ((pos - point) ** 2).sum(axis=1)
        want = int(np.argmin(d))
        differ += int(np.argmin(total) != want)
        assert int(nearest_rows(pos, point)[0]) == want
    assert differ > 0


def test_first_corners_group_the_faces_as_a_stable_argsort() -> None:
    from exgrasp.core.membership.kernel import use_kernel
    from exgrasp.regions.land_kernel import first_corners

    rng = np.random.default_rng(4)
    f = rng.integers(0, 30, size=(200, 3))  # vertex 30 and 31: no face starts there
    for compiled in (True, False):
        with use_kernel(compiled):
            start, by_first = first_corners(f, 32)
        assert np.array_equal(by_first, np.argsort(f[:, 0], kind="stable"))
        assert np.array_equal(np.diff(start), np.bincount(f[:, 0], minlength=32))
        assert start[0] == 0 and start[-1] == len(f)

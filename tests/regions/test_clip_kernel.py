"""Compiled polygon clipping and 2-D hulls against independent references."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from exgrasp.core.membership.kernel import HAVE_NUMBA
from exgrasp.regions.clip_kernel import clip_polygons, convex_hulls

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "projection then clips in numpy, tested in test_project.py")

AREA_RTOL = 1e-9  # areas of the same polygon computed two ways
POINT_TOL = 1e-12  # corners of a clipped polygon satisfy every half-plane to this (m)


def _area(poly):
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _inside_all(pts, coef):
    return (pts @ coef[:, :2].T + coef[:, 2] >= -POINT_TOL).all(axis=1)


def _random_case(rng, k, r):
    """A random convex polygon (hull of k points) and r half-planes through its neighbourhood."""
    pts = rng.normal(size=(k, 2))
    poly = pts[ConvexHull(pts).vertices]  # counter-clockwise
    ang = rng.uniform(0, 2 * np.pi, size=r)
    normal = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    offset = rng.uniform(-0.8, 1.5, size=r)  # n . x + c >= 0
    return poly, np.column_stack([normal, offset])


def test_clip_polygons_is_the_intersection():
    rng = np.random.default_rng(0)
    outlines, coefs = [], []
    for _ in range(300):
        poly, coef = _random_case(rng, int(rng.integers(3, 12)), int(rng.integers(0, 9)))
        outlines.append(poly)
        coefs.append(coef)
    got = clip_polygons(outlines, coefs)
    empty = 0
    for poly, coef, out in zip(outlines, coefs, got, strict=True):
        # Monte Carlo over the polygon's box: a point is in the result iff in the polygon
        # and in every half-plane (away from the boundaries)
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        q = rng.uniform(lo, hi, size=(400, 2))
        edges = np.column_stack([-(np.roll(poly[:, 1], -1) - poly[:, 1]),
                                 np.roll(poly[:, 0], -1) - poly[:, 0]])
        c0 = -(edges * poly).sum(axis=1)
        ref_coef = np.vstack([np.column_stack([edges, c0]), coef])
        val = q @ ref_coef[:, :2].T + ref_coef[:, 2]
        clear = (np.abs(val) > 1e-9).all(axis=1)
        want = (val >= 0).all(axis=1)
        if len(out) == 0:
            empty += 1
            assert not want[clear].any()
            continue
        assert len(out) >= 3 and _area(out) > 0  # counter-clockwise
        assert _inside_all(out, coef).all()
        oe = np.column_stack([-(np.roll(out[:, 1], -1) - out[:, 1]), np.roll(out[:, 0], -1) - out[:, 0]])
        oc = -(oe * out).sum(axis=1)
        in_out = (q @ oe.T + oc >= 0).all(axis=1)
        assert np.array_equal(in_out[clear], want[clear])
    assert 0 < empty < len(outlines)
    # no half-planes: the polygon itself
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    np.testing.assert_allclose(clip_polygons([sq], [np.zeros((0, 3))])[0], sq, rtol=0, atol=0)
    # a half-plane u >= 0.5 cuts the square in half
    half = clip_polygons([sq], [np.array([[1.0, 0.0, -0.5]])])[0]
    np.testing.assert_allclose(_area(half), 0.5, rtol=AREA_RTOL)
    assert clip_polygons([], []) == []


def test_convex_hulls_match_qhull():
    rng = np.random.default_rng(1)
    sets = [rng.normal(size=(int(rng.integers(3, 60)), 2)) for _ in range(200)]
    sets.append(np.repeat(sets[0], 3, axis=0))  # duplicated points
    sets.append(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))  # collinear corner
    for pts, hull in zip(sets, convex_hulls(sets), strict=True):
        ref = pts[ConvexHull(pts).vertices]
        assert _area(hull) > 0
        np.testing.assert_allclose(_area(hull), _area(ref), rtol=AREA_RTOL)
        assert {tuple(p) for p in hull.tolist()} == {tuple(p) for p in ref.tolist()}
    two = convex_hulls([np.array([[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]])])[0]
    np.testing.assert_allclose(two, [[0.0, 0.0], [1.0, 1.0]], rtol=0, atol=0)

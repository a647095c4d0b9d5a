"""The hull of the example's wrenches (section 4): half-spaces, rank, incidence, Hull."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import linprog

from exgrasp.core.hull import (
    Hull,
    describe_missing,
    hull_halfspaces,
    incidence,
    missing_directions,
    support,
    wrench_scale,
)
from exgrasp.errors import DegenerateExampleError

CUBE = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def _lp_support(normals: np.ndarray, offsets: np.ndarray, u: np.ndarray) -> float:
    """max u.x over {x : normals x <= offsets} by HiGHS: independent of Qhull."""
    res = linprog(-u, A_ub=normals, b_ub=offsets, bounds=[(None, None)] * len(u), method="highs")
    assert res.status == 0, res.message
    return -res.fun


def test_cube_has_six_unit_facets_at_distance_one() -> None:
    normals, offsets = hull_halfspaces(CUBE)
    assert normals.shape == (6, 3)
    assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    assert_allclose(offsets, 1.0, rtol=1e-12)
    axes = {tuple(np.round(n).astype(int)) for n in normals}
    assert axes == {(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)}


@pytest.mark.parametrize("dim", [2, 3, 4, 6])
def test_halfspaces_describe_exactly_the_hull(dim: int) -> None:
    """Every point inside every half-space; the LP support over the half-spaces equals the
    support of the points (with the origin) in random directions: no facet missing."""
    rng = np.random.default_rng(100 + dim)
    p = rng.normal(size=(4 * dim + 6, dim))
    normals, offsets = hull_halfspaces(p)
    assert (p @ normals.T <= offsets[None, :] + 1e-12 * wrench_scale(p)).all()
    with_origin = np.vstack([p, np.zeros(dim)])
    for u in rng.normal(size=(8, dim)):
        assert_allclose(_lp_support(normals, offsets, u), (with_origin @ u).max(), rtol=1e-9)


def test_offsets_are_exact_supports_of_the_points() -> None:
    rng = np.random.default_rng(7)
    p = rng.normal(size=(30, 4))
    normals, offsets = hull_halfspaces(p, include_origin=False)
    assert_allclose(support(p, normals), offsets, rtol=1e-12, atol=1e-15)


def test_flat_points_are_refused_naming_the_missing_direction() -> None:
    flat = np.array([[1.0, 0, 0], [0, 1, 0], [-1, -1, 0]])
    assert_allclose(np.abs(missing_directions(flat)), [[0.0, 0.0, 1.0]], atol=1e-12)
    assert missing_directions(CUBE).shape == (0, 3)
    with pytest.raises(DegenerateExampleError, match="span"):
        hull_halfspaces(flat)
    assert describe_missing(missing_directions(flat))


def test_non_finite_points_are_refused() -> None:
    bad = CUBE.copy()
    bad[0, 0] = np.nan
    with pytest.raises(DegenerateExampleError, match="not finite"):
        hull_halfspaces(bad)


def test_incidence_of_a_cube_vertex_is_its_three_faces() -> None:
    normals, offsets = hull_halfspaces(CUBE)
    rho = incidence(CUBE, normals, offsets, wrench_scale(CUBE))
    assert [len(r) for r in rho] == [3] * 8
    for vertex, facets in zip(CUBE, rho, strict=True):
        assert_allclose(normals[facets] @ vertex, 1.0, rtol=1e-12)


def test_hull_force_closure_is_the_origin_inside() -> None:
    h = Hull.of(CUBE)
    assert h.force_closure and h.n_facets == 6 and h.dim == 3
    assert len(h.zero_facets) == 0
    assert not h.points.flags.writeable and not h.normals.flags.writeable
    corner = (CUBE + 1.0) / 2.0  # the unit cube: the origin is one of its vertices
    h0 = Hull.of(corner)
    assert not h0.force_closure
    assert len(h0.zero_facets) == 3  # the coordinate planes through the origin
    assert_allclose(np.sort(h0.offsets), [0, 0, 0, 1, 1, 1], atol=1e-12)
    assert [len(r) for r in h0.incidence()] == [len(r) for r in incidence(
        h0.points, h0.normals, h0.offsets, h0.scale)]


def test_wrench_scale_is_the_largest_norm_or_one() -> None:
    assert wrench_scale([[3.0, 4.0], [1.0, 0.0]]) == pytest.approx(5.0, rel=1e-15)
    assert wrench_scale(np.zeros((2, 3))) == 1.0

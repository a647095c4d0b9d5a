"""Drawing grasps is one path for surfaces and outlines (regions/draw.py, issue 10)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.stats import chisquare

from exgrasp.core.family import Family
from exgrasp.core.task import gravity_task
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.planar.model import PlanarGrasp, planar_example, planar_gravity_task
from exgrasp.planar.outline import builtin_outline
from exgrasp.regions import compute_regions
from exgrasp.regions.draw import RegionPoints, draw_contacts, draw_grasps, region_points, verify_grasps
from exgrasp.regions.planar import PlanarRegionPoints, compute_planar_regions, draw_planar_grasps
from exgrasp.regions.planar import region_points as planar_region_points


@pytest.fixture(scope="module")
def planar():
    fam = Family.build(planar_example("square-3-hard"), planar_gravity_task(), "quality", 0.8)
    return compute_planar_regions(fam, builtin_outline("square"), 600)


@pytest.fixture(scope="module")
def spatial():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    return compute_regions(fam, builtin_object("octahedron"), samples=400, seed=1)


def test_region_points_of_a_planar_result_are_its_members_unweighted(planar):
    points = region_points(planar)
    assert len(points) == len(planar_region_points(planar)) == 3
    for n, r in enumerate(points):
        assert isinstance(r, RegionPoints) and r.weights is None
        pos, nor = planar.points(n)
        assert r.positions.shape[1] == 2
        assert np.array_equal(r.positions, pos) and np.array_equal(r.normals, nor)
    assert PlanarRegionPoints is RegionPoints


def test_region_points_of_a_surface_result_carry_the_areas(spatial):
    assert spatial.members.any()
    for n, r in enumerate(region_points(spatial)):
        m = spatial.members[n]
        assert r.weights is not None and np.array_equal(r.weights, spatial.weights[m])
        assert np.array_equal(r.positions, spatial.positions[m])


def test_planar_draw_is_the_generic_draw(planar):
    a = draw_planar_grasps(planar.family.example, planar_region_points(planar), 25, seed=9)
    b = draw_grasps(planar.family.example, planar, 25, seed=9)
    assert all(type(g) is PlanarGrasp for g in a + b)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.positions, y.positions) and np.array_equal(x.normals, y.normals)


def test_planar_draw_keeps_the_draws_of_before(planar):
    """Pin: the planar drawer drew ``rng.integers`` per region in contact order; it still does."""
    points = planar_region_points(planar)
    rng = np.random.default_rng(4)
    idx = [rng.integers(0, len(r.positions), size=12) for r in points]
    grasps = draw_planar_grasps(planar.family.example, points, 12, seed=4)
    for k, g in enumerate(grasps):
        assert_allclose(g.positions, [r.positions[i[k]] for r, i in zip(points, idx, strict=True)],
                        atol=0)


def test_planar_draw_is_uniform_in_length(planar):
    """Members are evenly spaced, so drawing uniformly among them is uniform in length; a chi^2
    test on a fixed seed (deterministic) against equal counts per member."""
    pos, _ = draw_contacts(planar, 40_000, seed=3)
    members = planar.points(0)[0]
    counts = np.array([(np.abs(pos[:, 0] - p).sum(axis=1) == 0).sum() for p in members])
    assert counts.sum() == 40_000
    assert chisquare(counts).pvalue > 1e-3


def test_weighted_points_are_drawn_in_proportion_to_their_weights():
    rng = np.random.default_rng(8)
    pos = rng.normal(size=(12, 3))
    r = RegionPoints(pos, pos / np.linalg.norm(pos, axis=1, keepdims=True), rng.uniform(0.1, 3.0, 12))
    pos, _ = draw_contacts([r], 40_000, seed=5)
    counts = np.array([(np.abs(pos[:, 0] - p).sum(axis=1) == 0).sum() for p in r.positions])
    expected = 40_000 * r.weights / r.weights.sum()
    assert chisquare(counts, expected).pvalue > 1e-3


def test_drawn_planar_grasps_pass_the_generic_verify(planar):
    fam = planar.family
    report = verify_grasps(draw_grasps(fam.example, planar, 60, seed=2), fam.task,
                           fam.guaranteed_quality)
    assert report.all_pass and report.minimum >= fam.guaranteed_quality * (1 - 1e-9)


def test_planar_draw_errors_name_the_parameter(planar):
    with pytest.raises(InputError, match=r"^count: expected an integer >= 1, got 0$"):
        draw_planar_grasps(planar.family.example, planar_region_points(planar), 0)
    empty = [RegionPoints(np.zeros((0, 2)), np.zeros((0, 2)))] * 3
    with pytest.raises(InputError, match=r"region of contact\(s\) \[0, 1, 2\] is empty"):
        draw_planar_grasps(planar.family.example, empty, 2)

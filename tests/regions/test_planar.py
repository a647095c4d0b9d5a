"""Regions on planar outlines (:mod:`exgrasp.regions.planar`): arcs by hand, refinement, the guarantee."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.formats.planar import planar_task
from exgrasp.planar.model import (
    disk_example,
    planar_ball_task,
    planar_example,
    planar_gravity_task,
)
from exgrasp.planar.outline import builtin_outline
from exgrasp.regions.planar import (
    compute_planar_regions,
    draw_planar_grasps,
    region_points,
    runs,
)

DISK = builtin_outline("disk")  # 3600 sides: edges of 0.1 degree


EDGE_DEG = 360.0 / 3600


def _polar_deg(p: np.ndarray) -> float:
    return math.degrees(math.atan2(p[1], p[0]))


def _arc_geometry(regions, n: int) -> tuple[float, float]:
    """(width, centre) in degrees of region n's single arc on a disk about the origin."""
    arcs = regions.arcs[n]
    assert arcs.shape == (1, 2)
    start, length = arcs[0]
    a, _ = regions.outline.point_at([start])
    mid, _ = regions.outline.point_at([start + length / 2])
    b, _ = regions.outline.point_at([start + length])
    width = (_polar_deg(b[0]) - _polar_deg(a[0])) % 360.0
    return width, _polar_deg(mid[0]) % 360.0


@pytest.mark.parametrize(
    ("goal", "beta", "margin"),
    [("closure", 1.0, None), ("closure", 1.0, 0.2), ("quality", 0.8, None), ("any-task", 0.5, None)],
)
def test_three_contacts_on_a_disk_give_equal_arcs(goal, beta, margin):
    """Three frictionless contacts 120 deg apart, forces only (fig. 5).

    The wrenches are unit vectors 120 deg apart; the hull facets through w_n
    have normals at +-60 deg from it and distance d = cos 60 = 1/2. A candidate
    at angle phi from contact n pushes with a unit force at phi from w_n, so the
    region is cos(phi -+ 60 deg) >= eps: |phi| <= arccos(eps) - 60 deg. Width
    2 (arccos(eps) - 60 deg), centred on the contact.
    """
    g = disk_example(3)
    fam = Family.build(g, planar_ball_task(1.0, 2), goal, beta, closure_margin=margin)
    assert_allclose(fam.hull.offsets, 0.5, rtol=1e-12)
    eps = float(fam.epsilon.max())
    assert_allclose(fam.epsilon, eps, rtol=1e-12)
    # closure: 1e-3 of d by default; quality: beta Q(G) r = beta d; any-task: beta d
    expected_eps = {("closure", None): 5e-4, ("closure", 0.2): 0.2}.get((goal, margin), beta * 0.5)
    assert_allclose(eps, expected_eps, rtol=1e-12)
    width = 2.0 * (math.degrees(math.acos(eps)) - 60.0)
    reg = compute_planar_regions(fam, DISK, 7200)
    geo = [_arc_geometry(reg, n) for n in range(3)]
    for n, (w, centre) in enumerate(geo):
        # the polygon's normals are constant per 0.1 degree edge: one edge of slack
        assert abs(w - width) <= EDGE_DEG + 1e-9, (n, w, width)
        assert abs((centre - (90.0 + 120.0 * n) + 180.0) % 360.0 - 180.0) <= EDGE_DEG / 2 + 1e-9
    # equal length, and each arc is the previous one rotated by 120 degrees
    assert_allclose(reg.lengths, reg.lengths[0], rtol=1e-9)
    per = DISK.perimeter
    assert_allclose((reg.arcs[1][0, 0] - reg.arcs[0][0, 0]) % per, per / 3, rtol=1e-9)
    assert_allclose((reg.arcs[2][0, 0] - reg.arcs[1][0, 0]) % per, per / 3, rtol=1e-9)
    assert reg.empty == []


def test_arc_ends_are_refined_to_the_polygon_vertices():
    """On the 3600-gon the exact region is a union of whole edges; bisection finds its ends."""
    fam = Family.build(disk_example(3), planar_ball_task(1.0, 2), "closure", 1.0, closure_margin=0.2)
    coarse = compute_planar_regions(fam, DISK, 1000)  # far fewer samples than edges
    fine = compute_planar_regions(fam, DISK, 14400)
    edge = DISK.edge_lengths[0]
    assert_allclose(coarse.lengths, fine.lengths, rtol=1e-9)
    assert_allclose(fine.lengths / edge, np.round(fine.lengths / edge), atol=1e-6)
    assert not np.allclose(coarse.sampled_lengths, fine.lengths, rtol=1e-3)  # refinement did something


@pytest.mark.parametrize("count", [4, 5])
def test_more_contacts_give_wider_regions(count):
    fam = Family.build(disk_example(count), planar_ball_task(1.0, 2), "closure", 1.0)
    reg = compute_planar_regions(fam, DISK, 7200)
    eps = float(fam.epsilon.max())
    width = 2.0 * (math.degrees(math.acos(eps)) - 180.0 / count)
    for n in range(count):
        w, _ = _arc_geometry(reg, n)
        assert abs(w - width) <= EDGE_DEG + 1e-9


@pytest.mark.parametrize(("name", "task", "outline"), [
    ("square-3-hard", "gravity", "square"),
    ("square-3-hard", "rotation", "square"),
    ("square-4-frictionless", "ball", "square"),
    ("square-4-frictionless", "gravity", "rectangle"),
])
def test_drawn_planar_grasps_meet_the_guarantee(name, task, outline):
    """Proposition 2 in the plane: every grasp with one contact per region is beta Q(G) as good."""
    from exgrasp.regions.draw import verify_grasps

    g = planar_example(name)
    fam = Family.build(g, planar_task(task, 3), "quality", 0.8)
    reg = compute_planar_regions(fam, builtin_outline(outline), 2000)
    assert reg.empty == []
    grasps = draw_planar_grasps(g, region_points(reg), 150, seed=7)
    report = verify_grasps(grasps, fam.task, fam.guaranteed_quality)
    assert report.all_pass, report.to_dict()
    assert_allclose(fam.guaranteed_quality, 0.8 * fam.example_quality, rtol=1e-12)


def test_regions_do_not_depend_on_where_the_object_is():
    """Moving object and example together leaves the regions' arcs unchanged."""
    g = planar_example("square-3-hard")
    out = builtin_outline("square")
    base = compute_planar_regions(Family.build(g, planar_gravity_task(), "quality", 0.8), out, 2000)
    shift = np.array([1.3, -0.4])
    moved = compute_planar_regions(Family.build(g.translated(shift), planar_gravity_task(), "quality", 0.8),
                                   out.translated(shift), 2000)
    assert_allclose(moved.lengths, base.lengths, rtol=1e-9)
    assert np.array_equal(moved.members, base.members)


def test_runs_wrap_around():
    assert runs(np.array([1, 1, 0, 0, 1, 0, 1], bool)) == [(4, 1), (6, 3)]
    assert runs(np.ones(4, bool)) == [(0, 4)]
    assert runs(np.zeros(4, bool)) == []

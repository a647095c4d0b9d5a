"""Planar grasps: wrenches in (fx, fy, tau) and (fx, fy), outlines, regions on outlines, formats, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.cli import main
from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.formats.planar import (
    is_planar_example,
    load_planar_grasp,
    planar_grasp_from_dict,
    planar_grasp_to_dict,
    planar_task,
)
from exgrasp.formats.polygon import load_outline, outline_from_svg, parse_svg_path
from exgrasp.planar.model import (
    PlanarContactModel,
    PlanarGrasp,
    disk_example,
    planar_ball_task,
    planar_contact_wrenches,
    planar_example,
    planar_gravity_task,
    planar_rotation_task,
)
from exgrasp.planar.outline import Outline, builtin_outline, sample_outline
from exgrasp.regions.planar import (
    compute_planar_regions,
    draw_planar_grasps,
    load_planar_regions,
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


# --------------------------------------------------------------------------- the hand-computed case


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


# --------------------------------------------------------------------------- wrenches and grasps


def test_planar_wrench_conventions():
    hard = PlanarContactModel("hard", 0.5)
    # contact on the right side of the origin, outward normal +x: pushes along -x
    w = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 1.0, 3)[0]
    # t = (-d_y, d_x) = (0, -1); edges d + mu t = (-1, -0.5), d - mu t = (-1, 0.5)
    assert_allclose(w[:, :2], [[-1.0, -0.5], [-1.0, 0.5]], atol=1e-15)
    # tau = rx fy - ry fx
    assert_allclose(w[:, 2], [0.1 * -0.5 - 0.02 * -1.0, 0.1 * 0.5 - 0.02 * -1.0], atol=1e-15)
    scaled = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 0.1, 3)[0]
    assert_allclose(scaled[:, 2], w[:, 2] / 0.1, rtol=1e-12)
    forces = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 1.0, 2)[0]
    assert_allclose(forces, w[:, :2], atol=1e-15)
    fl = planar_contact_wrenches([[0.0, 1.0]], [[0.0, 1.0]], PlanarContactModel("frictionless"),
                                 (0.5, 0.0), 1.0, 3)[0]
    assert_allclose(fl, [[0.0, -1.0, 0.5]], atol=1e-15)


def test_planar_grasp_offers_what_a_family_needs():
    g = planar_example("square-3-hard")
    w, owner, extreme = g.extremes()
    assert w.shape == (6, 3)
    assert owner.tolist() == [0, 0, 1, 1, 2, 2]
    assert extreme.tolist() == [0, 1, 0, 1, 0, 1]
    y = g.candidate_wrenches(1, g.positions[1:2], g.normals[1:2])
    assert_allclose(y[0], w[2:4], atol=1e-15)
    moved = g.translated([0.3, -0.2])
    assert_allclose(moved.extremes()[0], w, atol=1e-15)  # torques about the moved centre of mass
    with pytest.raises(InputError, match="soft"):
        PlanarContactModel("soft", 0.5)
    with pytest.raises(InputError, match="dim"):
        PlanarGrasp(g.positions, g.normals, g.models, dim=6)


def test_planar_quality_matches_the_lp():
    """Eq. 15 on the planar hull agrees with Definition 5 by linear programming."""
    g = planar_example("square-3-hard")
    for task in (planar_gravity_task(), planar_rotation_task(), planar_gravity_task(cone_deg=35.0)):
        fam = Family.build(g, task, "quality", 0.8)
        assert fam.hull.dim == 3 and fam.hull.force_closure
        assert_allclose(fam.example_quality, quality_lp(g.extremes()[0], task.points), rtol=1e-7)


def test_flat_examples_are_refused():
    """Four frictionless contacts pushing through the centre cannot twist: tau is missing."""
    a = np.radians([0.0, 90.0, 180.0, 270.0])
    nor = np.stack([np.cos(a), np.sin(a)], axis=1)
    g = PlanarGrasp(0.05 * nor, nor, (PlanarContactModel("frictionless"),), dim=3)
    with pytest.raises(DegenerateExampleError, match="tau"):
        Family.build(g, planar_ball_task(1.0, 3))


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


# --------------------------------------------------------------------------- tasks


def test_planar_tasks():
    grav = planar_gravity_task(dim=3)
    half = math.radians(20.0)
    # from up turned -20 degrees to up turned +20 degrees
    assert_allclose(grav.points, [[math.sin(half), math.cos(half), 0], [-math.sin(half), math.cos(half), 0]],
                    atol=1e-15)
    rot = planar_rotation_task(steps=2, dim=2)
    assert rot.points.shape == (6, 2)
    # the last axis position is +x (up turned 90 degrees toward +x)
    assert_allclose(rot.points[-2:].mean(axis=0) / np.linalg.norm(rot.points[-2:].mean(axis=0)), [1, 0],
                    atol=1e-12)
    assert planar_task("ball", 2).dim == 2
    assert planar_task({"type": "polytope", "wrenches": [[0, 1, 0]]}, 3).points.shape == (1, 3)
    with pytest.raises(InputError, match="dim"):
        planar_task({"type": "ball", "dim": 3}, 2)
    with pytest.raises(InputError, match="up"):
        planar_task({"type": "gravity", "up": [0, 0, 1]}, 3)


# --------------------------------------------------------------------------- outlines


def test_outline_geometry():
    # clockwise input is turned counter-clockwise
    sq = Outline(np.array([[0, 0], [0, 2], [2, 2], [2, 0]], dtype=float))
    assert_allclose(sq.area, 4.0, rtol=1e-15)
    assert_allclose(sq.perimeter, 8.0, rtol=1e-15)
    assert_allclose(sq.center_of_mass, [1, 1], atol=1e-15)
    pos, nor = sq.point_at([0.5, 2.5, 8.5])
    assert_allclose(pos, [[0.5, 0], [2, 0.5], [0.5, 0]], atol=1e-15)
    assert_allclose(nor, [[0, -1], [1, 0], [0, -1]], atol=1e-15)
    assert_allclose(sq.arclength_of(pos), [0.5, 2.5, 0.5], atol=1e-12)
    # an L shape: centroid by hand
    ell = Outline(np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float))
    assert_allclose(ell.center_of_mass, [5 / 6, 5 / 6], rtol=1e-12)
    p, n, s = sample_outline(ell, 8)
    assert_allclose(s, (np.arange(8) + 0.5), rtol=1e-12)
    assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)


def test_bad_outlines_are_refused():
    with pytest.raises(InputError, match="crosses itself"):
        Outline(np.array([[0, 0], [2, 0], [0, 1], [2, 2], [0, 2.5]], dtype=float))
    with pytest.raises(InputError, match="at least 3"):
        Outline(np.array([[0, 0], [1, 1], [1, 1]], dtype=float))
    with pytest.raises(InputError, match="zero area"):
        Outline(np.array([[0, 0], [1, 1], [2, 2]], dtype=float))
    with pytest.raises(InputError, match="unknown planar object"):
        builtin_outline("blob")


def test_polygon_json(tmp_path):
    path = tmp_path / "tri.json"
    path.write_text(json.dumps({"format": "exgrasp.polygon/1", "vertices": [[0, 0], [0.1, 0], [0, 0.1]]}))
    tri = load_outline(str(path))
    assert_allclose(tri.center_of_mass, [0.1 / 3, 0.1 / 3], rtol=1e-12)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "exgrasp.polygon/1", "vertices": [[0, 0], [0.1, "x"], [0, 0.1]]}))
    with pytest.raises(InputError, match=r"bad.json: vertices\[1\]"):
        load_outline(str(bad))


def test_svg_paths(tmp_path):
    # absolute and relative lines, H/V, implicit repetition, Z
    sub = parse_svg_path("M 0 0 h 10 v 10 H 0 Z m 20,0 l 5 0 0 5 z")
    assert len(sub) == 2
    assert_allclose(sub[0], [[0, 0], [10, 0], [10, 10], [0, 10]], atol=1e-12)
    assert_allclose(sub[1], [[20, 0], [25, 0], [25, 5]], atol=1e-12)
    # a quadratic and a cubic curve are flattened onto the true curve
    q = parse_svg_path("M0,0 Q5,10 10,0 Z")[0]
    assert_allclose(q[-1], [10, 0], atol=1e-12)
    assert_allclose(q[8], [2 * 0.5 * 0.5 * 5 + 0.25 * 10, 2 * 0.5 * 0.5 * 10], atol=1e-12)
    c = parse_svg_path("M0 0C0 10 10 10 10 0z")[0]
    assert len(c) == 17 and np.all(c[:, 1] >= -1e-12)
    with pytest.raises(InputError, match="arc"):
        parse_svg_path("M0 0 A 5 5 0 0 1 10 0 Z")
    svg = tmp_path / "shape.svg"
    svg.write_text("<svg xmlns='http://www.w3.org/2000/svg'><path d='M 0 0 L 40 0 L 40 20 L 0 20 Z'/></svg>")
    out = load_outline(str(svg))
    # y is flipped: SVG's y points down; the shape keeps its size
    assert_allclose(out.area, 800.0, rtol=1e-12)
    assert_allclose(out.center_of_mass, [20, -10], rtol=1e-12)
    poly = outline_from_svg("<svg><polygon points='0,0 1,0 1,1'/></svg>")
    assert_allclose(poly.area, 0.5, rtol=1e-12)
    with pytest.raises(InputError, match="no <path"):
        outline_from_svg("<svg><circle r='1'/></svg>")


# --------------------------------------------------------------------------- formats


def test_grasp2d_round_trip_and_errors(tmp_path):
    g = planar_example("square-3-hard")
    doc = planar_grasp_to_dict(g)
    back = planar_grasp_from_dict(json.loads(json.dumps(doc)))
    assert_allclose(back.extremes()[0], g.extremes()[0], atol=1e-15)
    assert back.dim == 3 and back.models == g.models
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc))
    assert is_planar_example(str(path)) and is_planar_example("builtin:disk-3-frictionless")
    assert not is_planar_example("builtin:mug-5-hard")
    assert load_planar_grasp(str(path)).n_contacts == 3
    from exgrasp.formats.grasp import load_grasp

    assert isinstance(load_grasp(str(path)), PlanarGrasp)
    assert isinstance(load_grasp("builtin:square-3-hard"), PlanarGrasp)
    bad = dict(doc, contacts=[{"position": [0, 0, 0], "normal": [1, 0]}])
    with pytest.raises(InputError, match=r"contacts\[0\].position: expected 2 finite numbers"):
        planar_grasp_from_dict(bad, "g.json")
    with pytest.raises(InputError, match="dim"):
        planar_grasp_from_dict(dict(doc, dim=6))


def test_cli_planar_regions(tmp_path, capsys):
    out = tmp_path / "disk"
    with pytest.raises(SystemExit) as exc:
        main(["regions", "builtin:disk-3-frictionless", "--object", "builtin:disk", "--goal", "closure",
              "--samples", "3600", "--out", str(out)])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["dim"] == 2 and summary["empty_regions"] == []
    assert_allclose(summary["fractions"], summary["fractions"][0], rtol=1e-9)
    for name in ("regions.json", "force_space.png", "outline.png"):
        assert (out / name).is_file()
    assert (out / "outline.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rf = load_planar_regions(str(out))
    assert rf.example.dim == 2 and len(rf.regions) == 3
    assert_allclose([a[:, 1].sum() for a in rf.arcs], summary["lengths"], rtol=1e-12)
    # a grasp2d file on an SVG object, gravity in the plane
    grasp = tmp_path / "g.json"
    grasp.write_text(json.dumps(planar_grasp_to_dict(planar_example("square-3-hard"))))
    svg = tmp_path / "sq.svg"
    svg.write_text("<svg><path d='M -0.05 -0.05 h 0.1 v 0.1 h -0.1 z'/></svg>")
    with pytest.raises(SystemExit) as exc:
        main(["regions", str(grasp), "--object", str(svg), "--task", "gravity", "--samples", "2000",
              "--out", str(tmp_path / "sq")])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["dim"] == 3 and summary["guaranteed_quality"] > 0
    # a 3-D example on a polygon, and a planar example on a mesh: one-line errors
    for argv in (["regions", "builtin:mug-5-hard", "--object", "builtin:square", "--out",
                  str(tmp_path / "x")],
                 ["regions", "builtin:square-3-hard", "--object", "builtin:mug", "--out",
                  str(tmp_path / "y")]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("exgrasp: error: ") and err.count("\n") == 1
    with pytest.raises(SystemExit) as exc:
        main(["quality", "builtin:square-3-hard", "--task", "gravity"])
    assert exc.value.code == 0
    q = json.loads(capsys.readouterr().out)
    fam = Family.build(planar_example("square-3-hard"), planar_gravity_task(), "quality", 0.8)
    assert_allclose(q["quality"], fam.example_quality, rtol=1e-12)

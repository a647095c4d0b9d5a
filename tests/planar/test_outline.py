"""Planar outlines: polygons, their measures, arc-length addressing and boundary sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.errors import InputError
from exgrasp.planar.outline import (
    Outline,
    area_centroid,
    builtin_outline,
    clean_vertices,
    disk_outline,
    regular_polygon,
    sample_outline,
    self_intersection,
    signed_area,
)

SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])


def test_measures_of_a_rectangle() -> None:
    o = Outline(SQUARE)
    assert signed_area(SQUARE) == pytest.approx(2.0, rel=1e-15)
    assert signed_area(SQUARE[::-1]) == pytest.approx(-2.0, rel=1e-15)
    assert o.area == pytest.approx(2.0, rel=1e-15) and o.perimeter == pytest.approx(6.0, rel=1e-15)
    assert_allclose(area_centroid(SQUARE), [1.0, 0.5], rtol=1e-15)
    assert_allclose(o.center_of_mass, [1.0, 0.5], rtol=1e-15)
    assert_allclose(o.edge_lengths, [2.0, 1.0, 2.0, 1.0], rtol=1e-15)
    assert_allclose(o.edge_normals, [[0, -1], [1, 0], [0, 1], [-1, 0]], atol=1e-15)
    assert_allclose(o.bounds, [[0, 0], [2, 1]], atol=0)
    assert o.size == pytest.approx(math.sqrt(5.0), rel=1e-15)


def test_clockwise_input_is_reversed_and_duplicates_dropped() -> None:
    v = clean_vertices(np.vstack([SQUARE[::-1], SQUARE[-1:]]))  # clockwise, closing vertex repeated
    assert len(v) == 4 and signed_area(v) > 0


@pytest.mark.parametrize("vertices, message", [
    ([[0, 0], [1, 0]], "at least 3"),
    ([[0, 0], [1, 0], [2, 0]], "zero area"),
    ([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], "crosses itself"),
    ([[0, 0], [1, float("nan")], [0, 1]], "finite"),
])
def test_bad_polygons_are_refused(vertices, message: str) -> None:  # noqa: ANN001
    with pytest.raises(InputError, match=message):
        clean_vertices(vertices, "shape.json")


def test_self_intersection_finds_the_crossing_edges() -> None:
    bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    assert self_intersection(bow) in ((0, 2), (2, 0))
    assert self_intersection(SQUARE) is None


def test_arc_length_addresses_the_boundary_both_ways() -> None:
    o = Outline(SQUARE)
    s = np.array([0.5, 2.5, 3.5, 5.5, 6.5])
    p, n = o.point_at(s)
    assert_allclose(p, [[0.5, 0], [2, 0.5], [1.5, 1], [0, 0.5], [0.5, 0]], atol=1e-15)
    assert_allclose(n, [[0, -1], [1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    assert o.edge_at(s).tolist() == [0, 1, 2, 3, 0]
    assert_allclose(o.arclength_of(p[:4]), s[:4], atol=1e-12)


def test_samples_are_evenly_spaced_midpoints() -> None:
    o = Outline(SQUARE)
    pos, nor, s = sample_outline(o, 12)
    assert_allclose(s, (np.arange(12) + 0.5) * 0.5, rtol=1e-15)
    p, n = o.point_at(s)
    assert_allclose(pos, p, atol=0)
    assert_allclose(nor, n, atol=0)


def test_translation_and_json_form() -> None:
    o = Outline(SQUARE).translated([1.0, -1.0])
    assert_allclose(o.vertices, SQUARE + [1.0, -1.0], atol=0)
    assert_allclose(o.center_of_mass, [2.0, -0.5], rtol=1e-15)
    d = o.to_dict()
    assert d["format"] == "exgrasp.polygon/1" and d["vertices"] == o.vertices.tolist()


def test_disk_and_builtins() -> None:
    d = disk_outline(0.05, sides=360)
    assert d.area == pytest.approx(math.pi * 0.05**2, rel=1e-4)  # 360-gon vs circle: 5e-5
    assert_allclose(np.linalg.norm(regular_polygon(7, 2.0), axis=1), 2.0, rtol=1e-15)
    assert builtin_outline("square").area == pytest.approx(0.01, rel=1e-12)
    assert builtin_outline("disk-12").n_vertices == 12
    with pytest.raises(InputError, match="builtin"):
        builtin_outline("no-such-shape")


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

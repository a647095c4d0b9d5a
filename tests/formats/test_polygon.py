"""exgrasp.formats.polygon: SVG paths and polygon files into outlines; errors name the file and the field."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exgrasp.formats.polygon as polygon
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.polygon import (
    CURVE_SEGMENTS,
    is_outline_spec,
    load_outline,
    outline_from_dict,
    outline_from_svg,
    parse_svg_path,
)
from exgrasp.tol import LIMITS

SQUARE_SVG = '<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 10 0 L 10 10 L 0 10 Z"/></svg>'


def _rows(v) -> list[tuple[float, float]]:
    return sorted(map(tuple, np.round(np.asarray(v), 12)))


def _de_casteljau(ctrl: np.ndarray, t: float) -> np.ndarray:
    pts = np.array(ctrl, dtype=float)
    while len(pts) > 1:
        pts = (1 - t) * pts[:-1] + t * pts[1:]
    return pts[0]


@pytest.mark.parametrize(("d", "expected"), [
    ("M 0 0 L 10 0 L 10 10 Z", [[0, 0], [10, 0], [10, 10]]),
    ("M0,0 10,0 10,10z", [[0, 0], [10, 0], [10, 10]]),  # implicit line-tos after M
    ("m 1 1 l 2 0 0 2 z", [[1, 1], [3, 1], [3, 3]]),  # relative, repeated
    ("M 1 1 H 5 V 4 h -2 v -1", [[1, 1], [5, 1], [5, 4], [3, 4], [3, 3]]),
    ("M1e1-2.5L.5+3", [[10, -2.5], [0.5, 3]]),  # numbers without separators
])
def test_lines_known_vertices(d, expected):
    (sub,) = parse_svg_path(d)
    assert_allclose(sub, expected, rtol=0, atol=1e-15)


def test_two_subpaths_and_relative_move_after_close():
    a, b = parse_svg_path("M 0 0 L 4 0 L 4 4 Z m 1 1 l 1 0 l 0 1 z")
    assert_allclose(a, [[0, 0], [4, 0], [4, 4]], rtol=0, atol=0)
    assert_allclose(b, [[1, 1], [2, 1], [2, 2]], rtol=0, atol=0)  # m is relative to the start


def test_cubic_and_smooth_curves_follow_de_casteljau():
    (sub,) = parse_svg_path("M 0 0 C 1 2 3 2 4 0 S 7 -2 8 0")
    assert len(sub) == 1 + 2 * CURVE_SEGMENTS
    t = np.arange(1, CURVE_SEGMENTS + 1) / CURVE_SEGMENTS
    first = np.array([_de_casteljau([[0, 0], [1, 2], [3, 2], [4, 0]], x) for x in t])
    # S reflects the previous second control point (3, 2) about (4, 0): (5, -2)
    second = np.array([_de_casteljau([[4, 0], [5, -2], [7, -2], [8, 0]], x) for x in t])
    assert_allclose(sub[1:], np.vstack([first, second]), rtol=0, atol=1e-12)


def test_quadratic_and_smooth_quadratic_curves():
    (sub,) = parse_svg_path("M 0 0 Q 1 1 2 0 T 4 0")
    t = np.arange(1, CURVE_SEGMENTS + 1) / CURVE_SEGMENTS
    first = np.array([_de_casteljau([[0, 0], [1, 1], [2, 0]], x) for x in t])
    second = np.array([_de_casteljau([[2, 0], [3, -1], [4, 0]], x) for x in t])  # reflected
    assert_allclose(sub[1:], np.vstack([first, second]), rtol=0, atol=1e-12)
    (rel,) = parse_svg_path("m 0 0 q 1 1 2 0 t 2 0")
    assert_allclose(rel, sub, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("d", "message"), [
    ("M 0 0 A 1 1 0 0 1 2 2", "arc commands (A) are not supported"),
    ("M 0 0 L 1", "command L needs 2 numbers"),
    ("5 5 L 1 1", "expected a command letter first, got 5.0"),
    ("M 0 0 L 1 1 # 2", "unexpected text '#'"),
    ("M 0 0 L 1 1 junk", "unexpected text 'junk'"),
    ("M 0 0 L 1 1 Z 3 3", "numbers after Z"),
])
def test_bad_paths_name_the_file(d, message):
    with pytest.raises(InputError) as info:
        parse_svg_path(d, "shape.svg")
    assert str(info.value).startswith("shape.svg: path d: ") and message in str(info.value)


def test_outline_from_svg_flips_y_and_scales():
    out = outline_from_svg(SQUARE_SVG, "sq.svg", scale=0.01)
    assert _rows(out.vertices) == _rows([[0, 0], [0.1, 0], [0.1, -0.1], [0, -0.1]])
    assert_allclose(out.area, 0.01, rtol=1e-12)
    assert out.source == "sq.svg"
    poly = outline_from_svg('<svg><polygon points="0,0 4,0 4,3 0,0"/></svg>', "p.svg")
    assert _rows(poly.vertices) == _rows([[0, 0], [4, 0], [4, -3]])  # closing vertex dropped
    assert_allclose(poly.area, 6.0, rtol=1e-12)


def test_outline_from_svg_uses_the_first_subpath_with_a_warning():
    text = '<svg><path d="M 0 0 L 4 0 L 4 4 Z M 10 10 L 11 10 L 11 11 Z"/></svg>'
    with pytest.warns(ExgraspWarning, match=r"^two.svg: the path has 2 subpaths; using the first"):
        out = outline_from_svg(text, "two.svg")
    assert_allclose(out.area, 8.0, rtol=1e-12)


@pytest.mark.parametrize(("text", "message"), [
    ("<svg><path d='M 0 0 L 1 1'", "s.svg: not valid SVG/XML"),
    ("<svg><rect width='3'/></svg>", "s.svg: no <path d=...>, <polygon> or <polyline> element"),
    ("<svg><polygon points='0 0 1'/></svg>", "svg points: expected an even count of numbers"),
])
def test_bad_svg(text, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        outline_from_svg(text, "s.svg")


def test_outline_from_dict_and_its_errors():
    doc = {"format": "exgrasp.polygon/1", "vertices": [[0, 0], [2, 0], [0, 2]],
           "center_of_mass": [0.5, 0.5], "name": "tri"}
    out = outline_from_dict(doc, "t.json")
    assert_allclose(out.area, 2.0, rtol=1e-12)
    assert_allclose(out.center_of_mass, [0.5, 0.5], rtol=0, atol=0)
    for bad, message in [
        ({**doc, "format": "exgrasp.grasp/1"}, 't.json: format: expected "exgrasp.polygon/1", got '
                                               '"exgrasp.grasp/1"'),
        ({**doc, "vertices": [[0, 0], [1, 0]]}, "t.json: vertices: expected a list of at least 3"),
        ({**doc, "vertices": [[0, 0], [1, 0], [1, "x"]]}, 't.json: vertices[2]: expected 2 finite'),
        ({**doc, "colour": "red"}, 't.json: colour: unknown field "colour"'),
        ({**doc, "center_of_mass": [1]}, "t.json: center_of_mass: expected 2 finite numbers"),
        ([1, 2], "t.json: expected a JSON object, got [1, 2]"),
    ]:
        with pytest.raises(InputError) as info:
            outline_from_dict(bad, "t.json")
        assert str(info.value).startswith(message), (str(info.value), message)


def test_is_outline_spec(tmp_path):
    assert is_outline_spec("builtin:square") and is_outline_spec("builtin:disk-12")
    assert not is_outline_spec("builtin:mug") and not is_outline_spec("mesh.stl")
    assert is_outline_spec("SHAPE.SVG")
    poly = tmp_path / "p.json"
    poly.write_text(json.dumps({"format": "exgrasp.polygon/1", "vertices": [[0, 0], [1, 0], [0, 1]]}))
    grasp = tmp_path / "g.json"
    grasp.write_text(json.dumps({"format": "exgrasp.grasp/1"}))
    assert is_outline_spec(str(poly)) and not is_outline_spec(str(grasp))


def test_load_outline_files_scale_and_errors(tmp_path, monkeypatch):
    poly = tmp_path / "p.json"
    poly.write_text(json.dumps({"format": "exgrasp.polygon/1", "vertices": [[0, 0], [2, 0], [0, 2]],
                                "center_of_mass": [0.5, 0.5]}))
    out = load_outline(str(poly), scale=0.1)
    assert_allclose(out.area, 0.02, rtol=1e-12)
    assert_allclose(out.center_of_mass, [0.05, 0.05], rtol=1e-15)
    svg = tmp_path / "s.svg"
    svg.write_text(SQUARE_SVG)
    assert_allclose(load_outline(str(svg)).area, 100.0, rtol=1e-12)
    assert math.isclose(load_outline("builtin:square").area, 0.01, rel_tol=1e-12)
    with pytest.raises(InputError, match=r"missing.svg: no such file"):
        load_outline(str(tmp_path / "missing.svg"))
    bad = tmp_path / "latin1.svg"
    bad.write_bytes(b"<svg>\xe9</svg>")
    with pytest.raises(InputError, match=r"latin1.svg: not UTF-8 text \(invalid continuation byte "
                                         r"at byte 5\)"):
        load_outline(str(bad))
    monkeypatch.setattr(polygon, "LIMITS", dataclasses.replace(LIMITS, outline_bytes=10))
    with pytest.raises(InputError, match=r"s.svg: file is \d+ bytes; the limit for SVG input is 10"):
        load_outline(str(svg))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_outline(str(poly))  # JSON has its own limit, not the SVG one

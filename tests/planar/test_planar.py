"""Planar files and the planar CLI: polygon JSON, SVG paths, grasp2d files, ``exgrasp regions`` in 2-D.

These span modules (formats/polygon, formats/planar, the CLI); the models, outlines and regions
have their own files: tests/planar/test_model.py, test_outline.py, tests/regions/test_planar.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.cli import main
from exgrasp.core.family import Family
from exgrasp.errors import InputError
from exgrasp.formats.planar import (
    is_planar_example,
    load_planar_grasp,
    planar_grasp_from_dict,
    planar_grasp_to_dict,
)
from exgrasp.formats.polygon import load_outline, outline_from_svg, parse_svg_path
from exgrasp.planar.model import PlanarGrasp, planar_example, planar_gravity_task
from exgrasp.regions.planar import load_planar_regions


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

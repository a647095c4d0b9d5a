"""Planar plots (:mod:`exgrasp.pictures.planar_plot`): half-plane polygons, equilibrium forces,
arc widths, and the two PNGs of a planar regions run."""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.pictures.palette import palette
from exgrasp.pictures.planar_plot import (
    arc_degrees,
    colors_for,
    equilibrium_forces,
    halfplane_polygon,
    save_planar_plots,
)
from exgrasp.planar.model import disk_example, planar_ball_task
from exgrasp.planar.outline import builtin_outline
from exgrasp.regions.planar import compute_planar_regions


def test_halfplane_polygon_of_a_square_and_a_triangle() -> None:
    sq = halfplane_polygon([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, 1, 2, 2])
    assert_allclose(sorted(map(tuple, np.round(sq, 12))), [(-1, -2), (-1, 2), (1, -2), (1, 2)], atol=1e-12)
    x, y = sq[:, 0], sq[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    a = np.radians([90.0, 210.0, 330.0])
    tri = halfplane_polygon(np.c_[np.cos(a), np.sin(a)], [0.5, 0.5, 0.5])
    assert len(tri) == 3
    assert_allclose(np.linalg.norm(tri, axis=1), 1.0, rtol=1e-12)  # the vertices of the unit triangle


def test_halfplanes_without_area_are_refused() -> None:
    with pytest.raises(InputError, match="do not enclose an area"):
        halfplane_polygon([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, -1, 1, 1])  # x <= 1 and x >= 1


def test_equilibrium_forces_of_symmetric_and_unbalanced_grasps() -> None:
    forces = equilibrium_forces(disk_example(3))
    assert_allclose(forces, [1 / 3] * 3, rtol=1e-9)
    lone = disk_example(3)
    one = type(lone)(lone.positions[:1], lone.normals[:1], lone.models[:1], dim=lone.dim)
    assert equilibrium_forces(one) is None  # one push cannot be balanced


def test_arc_degrees_on_the_disk() -> None:
    disk = builtin_outline("disk")
    quarter = disk.perimeter / 4
    assert_allclose(arc_degrees(np.array([[0.0, quarter], [quarter, quarter / 2]]), disk), [90, 45],
                    atol=0.2)


def test_colors_are_the_renderer_s_palette() -> None:
    assert_allclose(colors_for(5), palette(5), rtol=0)


@pytest.fixture(scope="module")
def disk_regions():
    fam = Family.build(disk_example(3), planar_ball_task(1.0, 2), "closure", 1.0)
    return compute_planar_regions(fam, builtin_outline("disk"), 1200)


def test_save_planar_plots_writes_both_pngs(disk_regions, tmp_path) -> None:
    files = save_planar_plots(disk_regions, str(tmp_path), dpi=40)
    assert set(files) == {"force_space", "outline"}
    for path in files.values():
        assert os.path.dirname(path) == str(tmp_path)
        with open(path, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    widths = arc_degrees(disk_regions.arcs[0], disk_regions.outline)
    eps = float(disk_regions.family.epsilon.max())
    assert_allclose(widths.sum(), 2 * (math.degrees(math.acos(eps)) - 60), atol=0.5)  # fig. 5's width


def test_without_matplotlib_no_plots_and_a_warning(disk_regions, tmp_path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.warns(ExgraspWarning, match="no plots written: plots need matplotlib"):
        assert save_planar_plots(disk_regions, str(tmp_path)) == {}
    assert list(tmp_path.iterdir()) == []

"""Planar faces of a mesh (:mod:`exgrasp.regions.faces`): the planarity rule and the split.

Meshes are built here (a flat grid, a box, a finely tessellated cylinder), and the rule is
checked against perturbations just inside and just outside ``TOL.plane_distance`` and
``TOL.plane_angle``.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from exgrasp.regions.faces import (
    face_plane,
    is_planar,
    mesh_size,
    planar_groups,
    plane_deviation,
    split_planar,
)
from exgrasp.tol import TOL


def _grid(n: int = 4, size: float = 1.0) -> trimesh.Trimesh:
    """A flat n x n grid of squares in z = 0, two triangles each, normals +z."""
    xs = np.linspace(0.0, size, n + 1)
    v = np.array([[x, y, 0.0] for y in xs for x in xs])
    f = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            f += [[a, a + 1, a + n + 2], [a, a + n + 2, a + n + 1]]
    return trimesh.Trimesh(v, np.array(f), process=False)


def _arrays(m: trimesh.Trimesh):
    v = np.asarray(m.vertices, dtype=np.float64)
    f = np.asarray(m.faces, dtype=np.int64)
    return v, f, np.asarray(m.face_normals), np.asarray(m.area_faces)


def test_mesh_size_is_the_bounding_box_diagonal() -> None:
    assert_allclose(mesh_size(np.array([[0, 0, 0], [1, 2, 2], [0.5, 0.5, 0.5]])), 3.0, rtol=1e-15)


def test_face_plane_of_a_flat_grid() -> None:
    m = _grid()
    m.apply_translation([0, 0, 0.25])
    v, f, nor, area = _arrays(m)
    normal, offset = face_plane(nor, area, v[f])
    assert_allclose(normal, [0, 0, 1], atol=1e-15)
    assert_allclose(offset, 0.25, rtol=1e-15)
    dist, ang = plane_deviation(nor, v[f], normal, offset)
    assert dist <= 1e-15 and ang <= 1e-15


def test_plane_deviation_is_accurate_for_tiny_angles() -> None:
    """A normal tilted by 1e-7 rad: the angle from the cross product, not arccos (which gives 0)."""
    t = 1e-7
    nor = np.array([[0.0, 0.0, 1.0], [np.sin(t), 0.0, np.cos(t)]])
    corners = np.zeros((2, 3, 3))
    _, ang = plane_deviation(nor, corners, np.array([0.0, 0.0, 1.0]), 0.0)
    assert_allclose(ang, t, rtol=1e-6)
    _, back = plane_deviation(-nor[:1], corners[:1], np.array([0.0, 0.0, 1.0]), 0.0)
    assert_allclose(back, np.pi, rtol=1e-12)  # a flipped normal is as far as it gets


@pytest.mark.parametrize(("factor", "planar"), [(0.4, True), (3.0, False)])
def test_planarity_rule_on_a_grid_with_one_vertex_lifted(factor: float, planar: bool) -> None:
    """Lift the centre vertex by ``factor`` times the distance tolerance (normals kept exact)."""
    m = _grid()
    v, f, nor, area = _arrays(m)
    size = mesh_size(v)
    v = v.copy()
    v[12, 2] += factor * TOL.plane_distance * size
    assert is_planar(nor, area, v[f], size) is planar


@pytest.mark.parametrize(("factor", "planar"), [(0.5, True), (3.0, False)])
def test_planarity_rule_on_a_grid_with_one_normal_turned(factor: float, planar: bool) -> None:
    m = _grid()
    v, f, nor, area = _arrays(m)
    t = factor * TOL.plane_angle
    nor = nor.copy()
    nor[5] = [np.sin(t), 0.0, np.cos(t)]
    assert is_planar(nor, area, v[f], mesh_size(v)) is planar


def test_one_triangle_is_always_planar() -> None:
    assert is_planar(np.array([[1.0, 0, 0]]), np.array([1.0]), np.zeros((1, 3, 3)), 1.0)


def test_box_faces_are_its_six_sides() -> None:
    m = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    v, f, nor, area = _arrays(m)
    groups, split = planar_groups(v, f, nor, area, [np.asarray(g) for g in m.facets],
                                  np.asarray(m.face_adjacency))
    assert split == 0 and len(groups) == 6
    assert sorted(len(g) for g in groups) == [2] * 6
    assert [int(g.min()) for g in groups] == sorted(int(g.min()) for g in groups)
    np.testing.assert_array_equal(np.sort(np.concatenate(groups)), np.arange(len(f)))


def test_a_curved_facet_is_split_into_planar_pieces() -> None:
    """trimesh merges the 900-section cylinder's side into facets; each piece here is planar."""
    m = trimesh.creation.cylinder(radius=0.05, height=0.1, sections=900)
    v, f, nor, area = _arrays(m)
    facets = [np.asarray(g) for g in m.facets]
    curved = [g for g in facets if not is_planar(nor[g], area[g], v[f[g]], mesh_size(v))]
    assert curved, "the test needs a trimesh facet that fails the rule"
    groups, split = planar_groups(v, f, nor, area, facets, np.asarray(m.face_adjacency))
    assert split == len(curved)
    size = mesh_size(v)
    for g in groups:
        assert is_planar(nor[g], area[g], v[f[g]], size)
    # every triangle of positive area in exactly one face
    np.testing.assert_array_equal(np.sort(np.concatenate(groups)), np.flatnonzero(area > 0))
    pieces = split_planar(curved[0], v, f, nor, area, np.asarray(m.face_adjacency), size)
    np.testing.assert_array_equal(np.sort(np.concatenate(pieces)), np.sort(curved[0]))


def test_zero_area_triangles_are_left_out() -> None:
    m = _grid(2)
    v, f, nor, area = _arrays(m)
    v = np.vstack([v, [[2.0, 0, 0]]])
    f = np.vstack([f, [[0, 1, 2]]])  # collinear: zero area
    nor = np.vstack([nor, [[0, 0, 1.0]]])
    area = np.append(area, 0.0)
    groups, _ = planar_groups(v, f, nor, area, [np.arange(len(f) - 1)], np.zeros((0, 2), dtype=np.int64))
    assert [g.tolist() for g in groups] == [list(range(len(f) - 1))]

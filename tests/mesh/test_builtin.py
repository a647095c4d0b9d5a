"""exgrasp.mesh.builtin: the built-in objects, their shapes, areas and volumes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exgrasp.errors import InputError
from exgrasp.mesh.builtin import BUILTIN_OBJECTS, builtin_object
from exgrasp.mesh.load import load_object

NAMES = list(BUILTIN_OBJECTS)


def test_builtin_catalogue():
    assert set(BUILTIN_OBJECTS) == {
        "octahedron",
        "box",
        "cylinder",
        "sphere",
        "bowl",
        "mug",
        "basket",
    }
    for description in BUILTIN_OBJECTS.values():
        assert isinstance(description, str) and description and "\n" not in description


@pytest.mark.parametrize("name", NAMES)
def test_builtin_is_watertight_outward_and_centred(name):
    mesh = builtin_object(name)
    assert mesh.source == f"builtin:{name}"
    assert mesh.watertight is True
    tm = mesh.to_trimesh()
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.body_count == 1
    assert tm.volume > 0.0  # outward normals: positive signed volume
    # stored center of mass is exactly zero; recomputed one is zero to atol 1e-12 m
    assert np.array_equal(mesh.center_of_mass, np.zeros(3))
    np.testing.assert_allclose(tm.center_mass, 0.0, atol=1e-12)
    # arrays: dtypes, read-only, unit normals (atol 1e-12)
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    for arr in (
        mesh.vertices,
        mesh.faces,
        mesh.center_of_mass,
        mesh.face_normals,
        mesh.face_areas,
        mesh.vertex_normals,
    ):
        assert not arr.flags.writeable
    np.testing.assert_allclose(np.linalg.norm(mesh.face_normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mesh.vertex_normals, axis=1), 1.0, atol=1e-12)
    assert np.all(mesh.face_areas > 0.0)
    # face normals agree with trimesh's (atol 1e-12)
    np.testing.assert_allclose(mesh.face_normals, tm.face_normals, atol=1e-12)
    np.testing.assert_allclose(mesh.area, tm.area, rtol=1e-12)


def test_builtin_face_counts():
    assert len(builtin_object("octahedron").faces) == 8
    assert len(builtin_object("box").faces) == 12
    assert len(builtin_object("cylinder").faces) == 2 * 48 * 2
    assert len(builtin_object("sphere").faces) == 1280
    assert 780 <= len(builtin_object("bowl").faces) <= 860
    for name in NAMES:  # small enough that sampling is instant
        assert len(builtin_object(name).faces) <= 2000


@pytest.mark.parametrize("name", ["octahedron", "box", "cylinder", "sphere"])
def test_convex_builtins_point_away_from_center(name):
    mesh = builtin_object(name)
    centers = mesh.vertices[mesh.faces].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, centers) > 0.0)


def test_builtin_areas_and_volumes_analytic():
    # exact polyhedra: rtol 1e-12
    octa = builtin_object("octahedron")
    np.testing.assert_allclose(
        octa.area, 8 * math.sqrt(3) / 4 * (0.1 * math.sqrt(2)) ** 2, rtol=1e-12
    )
    np.testing.assert_allclose(octa.to_trimesh().volume, 4 / 3 * 0.1**3, rtol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(octa.vertices), axis=None)[-6:], 0.1, rtol=1e-12)
    box = builtin_object("box")
    np.testing.assert_allclose(box.area, 2 * (0.1 * 0.08 + 0.1 * 0.06 + 0.08 * 0.06), rtol=1e-12)
    np.testing.assert_allclose(box.bounds, [[-0.05, -0.04, -0.03], [0.05, 0.04, 0.03]], atol=1e-12)
    # cylinder: a 48-gon prism exactly (rtol 1e-12)
    r, h, n = 0.04, 0.12, 48
    cyl_area = (
        2 * (n / 2 * r**2 * math.sin(2 * math.pi / n)) + n * 2 * r * math.sin(math.pi / n) * h
    )
    np.testing.assert_allclose(builtin_object("cylinder").area, cyl_area, rtol=1e-12)
    # icosphere: inscribed polyhedron, area within 1 % below 4 pi r^2
    sphere = builtin_object("sphere")
    np.testing.assert_allclose(sphere.area, 4 * math.pi * 0.05**2, rtol=1e-2)
    assert sphere.area < 4 * math.pi * 0.05**2
    np.testing.assert_allclose(np.linalg.norm(sphere.vertices, axis=1), 0.05, rtol=1e-12)
    # basket: exact (rtol 1e-12)
    X, Y, Z, t = 0.30, 0.20, 0.15, 0.008
    xi, yi = X - 2 * t, Y - 2 * t
    basket_area = X * Y + 2 * (X + Y) * Z + (X * Y - xi * yi) + 2 * (xi + yi) * (Z - t) + xi * yi
    basket = builtin_object("basket")
    np.testing.assert_allclose(basket.area, basket_area, rtol=1e-12)
    np.testing.assert_allclose(
        basket.to_trimesh().volume, X * Y * Z - xi * yi * (Z - t), rtol=1e-12
    )
    np.testing.assert_allclose(np.ptp(basket.vertices, axis=0), [X, Y, Z], atol=1e-12)


def test_bowl_shape_and_rounded_rim():
    bowl = builtin_object("bowl")
    # outer radius 0.1 (atol 1e-12 m); height: hemisphere + half the wall (lip)
    np.testing.assert_allclose(bowl.bounds[:, :2], [[-0.1, -0.1], [0.1, 0.1]], atol=1e-12)
    np.testing.assert_allclose(np.ptp(bowl.vertices[:, 2]), 0.1 + 0.003, atol=1e-12)
    # the rim is rounded: near the top, face normals sweep from outward-horizontal over
    # up to inward-horizontal, with no gap wider than 35 degrees
    top = bowl.vertices[:, 2].max()
    centers = bowl.vertices[bowl.faces].mean(axis=1)
    near = centers[:, 2] > top - 0.01
    n = bowl.face_normals[near]
    radial = np.einsum("ij,ij->i", n[:, :2], centers[near, :2]) / np.linalg.norm(
        centers[near, :2], axis=1
    )
    elevation = np.degrees(np.arctan2(n[:, 2], radial))
    levels = np.unique(np.round(elevation, 6))
    assert levels.min() < 20.0 and levels.max() > 160.0
    assert np.all(np.diff(levels[(levels > -1) & (levels < 181)]) < 35.0)
    assert np.any(np.abs(elevation - 90.0) < 16.0)  # a normal close to straight up


def test_mug_shape_and_handle():
    mug = builtin_object("mug")
    ext = np.ptp(mug.vertices, axis=0)
    np.testing.assert_allclose(ext[2], 0.1, atol=1e-12)  # height (atol 1e-12 m)
    assert 0.079 < ext[1] <= 0.08 + 1e-12  # cup diameter across y
    assert ext[0] > 0.08 + 0.015  # the handle sticks out on one side
    # that side is +x: the handle's tube vertices are the largest x
    assert mug.vertices[:, 0].max() > -mug.vertices[:, 0].min() + 0.015
    # the flat strip facing +x on the outer wall, with the two holes where the handle
    # joins: its area is the strip minus two 16-gons of radius 0.006 (rtol 1e-9)
    phi = math.radians(15.0)
    strip_w = 2 * 0.04 * math.sin(phi)
    hole = 0.5 * 16 * 0.006**2 * math.sin(2 * math.pi / 16)
    centers = mug.vertices[mug.faces].mean(axis=1)
    plus_x = (np.abs(mug.face_normals[:, 0] - 1.0) < 1e-12) & (centers[:, 0] > 0.0)
    outer_wall = plus_x & (centers[:, 0] < mug.vertices[:, 0].max() - 0.01)
    expected = strip_w * (0.1 - 0.0025) - 2 * hole
    np.testing.assert_allclose(mug.face_areas[outer_wall].sum(), expected, rtol=1e-9)


def test_builtin_errors_and_aliases():
    with pytest.raises(InputError, match=r"builtin:foo: unknown object; known: .*box.*bowl"):
        builtin_object("foo")
    with pytest.raises(InputError, match="builtin:foo"):
        load_object("builtin:foo")
    assert builtin_object("builtin:box") is builtin_object("box")
    assert load_object("builtin:mug") is builtin_object("mug")

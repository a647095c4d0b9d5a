"""The renderer (:mod:`exgrasp.pictures.render`): views, the z-buffer rasteriser, occlusion, normals."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.objects import sample_surface
from exgrasp.pictures.render import View, crease_normals, parse_size, parse_views, rasterize, render_scene
from exgrasp.pictures.scene import region_scene

from .pixels import grey, near_colour

# --------------------------------------------------------------------------- parsing


def test_parse_views_and_size():
    vs = parse_views("front,back,30:-10")
    assert [v.name for v in vs] == ["front", "back", "30:-10"]
    np.testing.assert_allclose(vs[0].direction @ vs[1].direction, -1.0, atol=1e-12)  # antipodal
    np.testing.assert_allclose(vs[2].direction[2], np.sin(np.radians(-10)), atol=1e-12)
    assert parse_size("64x48") == (64, 48)
    with pytest.raises(InputError, match="^views: .*'sideways'"):  # the parameter, not the CLI flag
        parse_views("front,sideways")
    with pytest.raises(InputError, match="^size: "):
        parse_size("12")
    with pytest.raises(InputError, match="^size: "):
        parse_size("4x4")


def test_view_basis_is_right_handed_and_looks_at_the_centre():
    for v in parse_views("front,back,top,bottom,+x,-y,45:80"):
        r, u, t = v.basis()
        np.testing.assert_allclose(np.cross(r, u), t, atol=1e-12)
        np.testing.assert_allclose([r @ r, u @ u, r @ u], [1, 1, 0], atol=1e-12)


# --------------------------------------------------------------------------- rasteriser


def test_depth_buffer_not_draw_order_decides_visibility():
    # a near and a far triangle covering the same pixels, in both draw orders
    tri = np.array([[2.0, 2.0], [30.0, 2.0], [2.0, 30.0]])
    screen = np.stack([tri, tri])
    for depth, nearest in ((np.array([[1.0] * 3, [2.0] * 3]), 0), (np.array([[2.0] * 3, [1.0] * 3]), 1)):
        zbuf, ids, _ = rasterize(screen, depth, 32, 32)
        assert np.all(ids[ids >= 0] == nearest)
        np.testing.assert_allclose(zbuf[ids >= 0], 1.0, atol=1e-6)


def test_rasterised_area_matches_the_triangle():
    tri = np.array([[[3.2, 4.1], [60.7, 9.9], [20.3, 55.5]]])
    zbuf, ids, coef = rasterize(tri, np.zeros((1, 3)), 64, 64)
    (a, b, c) = tri[0]
    area = abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])) / 2
    # pixel-centre coverage equals the area up to the perimeter's pixels
    assert abs((ids == 0).sum() - area) < 0.5 * (np.linalg.norm(b - a) + np.linalg.norm(c - b)
                                                 + np.linalg.norm(a - c))
    # barycentric coefficients reproduce the corners
    for k in range(3):
        lam = coef[0, :, 0] * tri[0, k, 0] + coef[0, :, 1] * tri[0, k, 1] + coef[0, :, 2]
        np.testing.assert_allclose(lam, np.eye(3)[k], atol=1e-9)


def test_one_pixel_triangles_keep_the_nearest():
    # many tiny triangles on one pixel: the vectorised path must pick the nearest
    rng = np.random.default_rng(3)
    base = np.array([[5.2, 5.2], [5.9, 5.3], [5.3, 5.9]])
    screen = np.repeat(base[None], 20, 0)
    depth = np.repeat(rng.uniform(1, 2, 20)[:, None], 3, 1)
    zbuf, ids, _ = rasterize(screen, depth, 10, 10)
    assert ids[5, 5] == int(np.argmin(depth[:, 0]))
    np.testing.assert_allclose(zbuf[5, 5], depth[:, 0].min(), rtol=1e-6)


def test_crease_normals_flat_on_a_box_smooth_on_a_sphere():
    box = builtin_object("box")
    cn = crease_normals(box.vertices, box.faces)
    np.testing.assert_allclose(cn, np.repeat(box.face_normals[:, None, :], 3, 1), atol=1e-12)
    sph = builtin_object("sphere")
    cn = crease_normals(sph.vertices, sph.faces)
    radial = sph.vertices[sph.faces] / np.linalg.norm(sph.vertices[sph.faces], axis=-1, keepdims=True)
    assert np.einsum("fkj,fkj->fk", cn, radial).min() > 0.995


# --------------------------------------------------------------------------- pictures


def test_mug_handle_hides_the_region_behind_it(mug_doc):
    """Camera at +x: the handle is in front of the body; a region painted on the body
    right behind the handle must show around the handle but not through it."""
    mug = builtin_object("mug")
    pos, nor, _ = sample_surface(mug, 6000, seed=1)
    behind = (nor[:, 0] > 0.9) & (np.abs(pos[:, 1]) < 0.03) & (pos[:, 0] < 0.045)  # body wall, +x
    doc = copy.deepcopy(mug_doc)
    doc["contacts"][0]["samples"] = np.hstack([pos[behind], nor[behind]]).tolist()
    doc["samples"] = 6000
    scene = region_scene(doc)
    (r,) = render_scene(scene.mesh.vertices, scene.mesh.faces, splats=scene.splats,
                        views=[View("+x", 0.0, 0.0)], size=(200, 200), supersample=2)
    img = r.image
    orange = near_colour(img, scene.colors[0])
    assert orange.sum() > 300, "the region behind the handle should be visible around it"
    # the handle's tube: vertices far out on +x, projected (camera right is +y, up is +z)
    v = scene.mesh.vertices
    tube = v[v[:, 0] > v[:, 0].max() - 0.003]
    from exgrasp.pictures.render import Frame

    fr = Frame.around(v)
    scale = 0.5 * 200 / fr.radius
    cols = (100 + (tube[:, 1] - fr.center[1]) * scale).astype(int)
    rows = (100 - (tube[:, 2] - fr.center[2]) * scale).astype(int)
    covered = [img[y, x] for y, x in zip(rows, cols, strict=True)]
    assert all(grey(px) for px in covered), "the handle must hide the region behind it"
    assert not orange[rows, cols].any()

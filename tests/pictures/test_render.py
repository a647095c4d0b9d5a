"""Pictures: the z-buffer rasteriser, occlusion, colours, legend, regions.glb, ``exgrasp render``."""

from __future__ import annotations

import copy
import json
import os
import warnings

import numpy as np
import pytest

from exgrasp.apps.pipeline import run_regions
from exgrasp.cli import main
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.objects import sample_surface
from exgrasp.pictures.glb import export_glb, read_glb_json, srgb_to_linear
from exgrasp.pictures.palette import OKABE_ITO, palette
from exgrasp.pictures.render import View, crease_normals, parse_size, parse_views, rasterize, render_scene
from exgrasp.pictures.scene import region_scene, render_regions

SMALL = (120, 120)


@pytest.fixture(scope="module")
def mug_doc(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("mug")
    run_regions("builtin:mug-5-hard", "builtin:mug", "gravity", "quality", 0.8, "sample", 1500, 0,
                str(out), render=False)
    with open(out / "regions.json") as fh:
        return json.load(fh)


@pytest.fixture(scope="module")
def octa_doc(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("octa")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4, "sample",
                1500, 0, str(out), render=False)
    with open(out / "regions.json") as fh:
        return json.load(fh)


def _chroma(img: np.ndarray) -> np.ndarray:
    """Chromaticity r/(r+g+b), g/(r+g+b) of each pixel: unchanged by Lambert shading."""
    f = img.astype(np.float64)
    return f[..., :2] / np.maximum(f.sum(-1, keepdims=True), 1.0)


def _near_colour(img: np.ndarray, rgb, tol: float = 0.025) -> np.ndarray:
    """Pixels whose chromaticity is within ``tol`` of ``rgb``'s and that are not grey."""
    c = np.asarray(rgb, dtype=np.float64)
    target = c[:2] / c.sum()
    f = img.astype(np.float64)
    saturated = (f.max(-1) - f.min(-1)) > 30
    return saturated & (np.abs(_chroma(img) - target).max(-1) < tol)


def _grey(px: np.ndarray) -> bool:
    px = px.astype(int)
    return int(px.max() - px.min()) <= 12


# --------------------------------------------------------------------------- palette, parsing


def test_palette_is_okabe_ito_up_to_seven_and_distinct_beyond():
    np.testing.assert_allclose(palette(3)[0], [0xE6 / 255, 0x9F / 255, 0x00], atol=1e-12)
    assert len(OKABE_ITO) == 7 and palette(7).shape == (7, 3)
    for n, apart in ((8, 0.08), (12, 0.08), (17, 0.08), (30, 0.03)):
        p = palette(n)
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 9
        assert d.min() > apart, f"{n} colours: two closer than {apart} in RGB"
        # none is the object's grey
        assert np.all(p.max(1) - p.min(1) > 0.15)


def test_parse_views_and_size():
    vs = parse_views("front,back,30:-10")
    assert [v.name for v in vs] == ["front", "back", "30:-10"]
    np.testing.assert_allclose(vs[0].direction @ vs[1].direction, -1.0, atol=1e-12)  # antipodal
    np.testing.assert_allclose(vs[2].direction[2], np.sin(np.radians(-10)), atol=1e-12)
    assert parse_size("64x48") == (64, 48)
    with pytest.raises(InputError, match="--views.*'sideways'"):
        parse_views("front,sideways")
    with pytest.raises(InputError, match="--size"):
        parse_size("12")
    with pytest.raises(InputError, match="--size"):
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
    orange = _near_colour(img, scene.colors[0])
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
    assert all(_grey(px) for px in covered), "the handle must hide the region behind it"
    assert not orange[rows, cols].any()


def test_region_colours_spheres_and_legend(octa_doc):
    img = render_regions(octa_doc, views="front,back", size=SMALL, supersample=2)
    assert img.shape[1] == 2 * SMALL[0]
    scene = region_scene(octa_doc)
    seen = 0
    for n, c in enumerate(scene.colors):
        # the legend swatch is the exact colour
        exact = np.all(img == np.round(np.asarray(c) * 255).astype(np.uint8), axis=-1)
        assert exact.sum() >= 100, f"legend swatch of contact {n} missing"
        seen += _near_colour(img[: -40], c).sum() > 20
    assert seen == len(scene.colors), "every region appears in one of the two antipodal views"


def test_render_is_deterministic(octa_doc):
    a = render_regions(octa_doc, views="front", size=(64, 64), supersample=2)
    b = render_regions(octa_doc, views="front", size=(64, 64), supersample=2)
    assert np.array_equal(a, b)


def test_projection_patches_drawn_over_their_face_without_z_fighting(octa_doc):
    octa = builtin_object("octahedron")
    doc = copy.deepcopy(octa_doc)
    # face whose normal points most towards the front camera
    toward = parse_views("front")[0].direction
    f = int(np.argmax(octa.face_normals @ toward))
    corners = octa.vertices[octa.faces[f]]
    centroid = corners.mean(0)
    poly = centroid + 0.6 * (corners - centroid)
    for c in doc["contacts"]:
        c.pop("samples", None)
        c["patches"] = []
    doc["contacts"][0]["patches"] = [{"face": f, "normal": octa.face_normals[f].tolist(),
                                      "polygon": poly.tolist()}]
    scene = region_scene(doc)
    assert scene.splats is None and len(scene.patches[0]) == 1
    (r,) = render_scene(scene.mesh.vertices, scene.mesh.faces, overlays=scene.overlays(),
                        views="front", size=(160, 160), supersample=1, outline=False)
    mask = _near_colour(r.image, scene.colors[0])
    # the patch's screen-space triangle, shrunk a little to stay off its edges
    rgt, up, _ = parse_views("front")[0].basis()
    from exgrasp.pictures.render import Frame

    fr = Frame.around(scene.mesh.vertices)
    k = 0.5 * 160 / fr.radius
    inner = centroid + 0.8 * (poly - centroid)
    xy = np.stack([80 + ((inner - fr.center) @ rgt) * k, 80 - ((inner - fr.center) @ up) * k], 1)
    yy, xx = np.mgrid[0:160, 0:160] + 0.5
    a, b, c = xy

    def side(p, q):
        return (q[0] - p[0]) * (yy - p[1]) - (q[1] - p[1]) * (xx - p[0])

    s1, s2, s3 = side(a, b), side(b, c), side(c, a)
    inside = ((s1 > 0) & (s2 > 0) & (s3 > 0)) | ((s1 < 0) & (s2 < 0) & (s3 < 0))
    assert inside.sum() > 200
    assert mask[inside].all(), "grey pixels inside the patch: z-fighting with its face"
    outside_face = ~inside & ~mask
    assert outside_face.any()


def test_overlapping_regions_show_stripes_of_both_colours(octa_doc):
    doc = copy.deepcopy(octa_doc)
    normals = np.array([c["normal"] for c in doc["example"]["contacts"]])
    k = int(np.argmax(normals @ parse_views("front")[0].direction))   # region facing the camera
    j = (k + 1) % len(normals)
    doc["contacts"][j]["samples"] = doc["contacts"][k]["samples"]
    scene = region_scene(doc)
    both = scene.splats.membership[:, [k, j]].all(1)
    assert both.sum() == len(doc["contacts"][k]["samples"])
    (r,) = render_scene(scene.mesh.vertices, scene.mesh.faces, splats=scene.splats,
                        views="front", size=(200, 200), supersample=2)
    assert _near_colour(r.image, scene.colors[k]).sum() > 30
    assert _near_colour(r.image, scene.colors[j]).sum() > 30


# --------------------------------------------------------------------------- glTF


def test_glb_has_regions_as_coloured_non_metallic_nodes(octa_doc, tmp_path):
    path = export_glb(octa_doc, tmp_path / "regions.glb")
    data = open(path, "rb").read()
    gltf = read_glb_json(data)
    names = {n["name"] for n in gltf["nodes"]}
    n = len(octa_doc["contacts"])
    assert {"object"} | {f"region_{i}" for i in range(n)} | {f"contact_{i}" for i in range(n)} <= names
    for m in gltf["materials"]:
        assert m["pbrMetallicRoughness"]["metallicFactor"] == 0.0
    cols = {m["name"]: m["pbrMetallicRoughness"]["baseColorFactor"][:3] for m in gltf["materials"]}
    np.testing.assert_allclose(cols["region_0"], srgb_to_linear(palette(n)[0]), atol=1 / 255 + 1e-9)
    import trimesh

    sc = trimesh.load(path)
    octa = builtin_object("octahedron")
    reg = sc.geometry["region_0"]
    # discs lie on the octahedron's surface (|x|+|y|+|z| = 0.1) within their offset and size
    l1 = np.abs(reg.vertices).sum(1)
    assert np.all(np.abs(l1 - 0.1) < 0.01)
    assert len(sc.geometry["object"].faces) == len(octa.faces)


# --------------------------------------------------------------------------- CLI and pipeline


def test_render_command(octa_doc, tmp_path, capsys):
    src = tmp_path / "regions.json"
    src.write_text(json.dumps(octa_doc))
    with pytest.raises(SystemExit) as exc:
        main(["render", str(src), "--views", "front,back,top", "--size", "80x60", "--supersample", "1",
              "--glb", str(tmp_path / "r.glb")])
    assert exc.value.code == 0
    out = capsys.readouterr().out.split()
    assert out[0] == str(tmp_path / "regions.png") and os.path.exists(out[0])
    from PIL import Image

    assert Image.open(out[0]).size[0] == 3 * 80
    assert os.path.getsize(tmp_path / "r.glb") > 1000
    with pytest.raises(SystemExit) as exc:
        main(["render", str(src), "--views", "sideways"])
    assert exc.value.code == 2
    assert "exgrasp: error: --views" in capsys.readouterr().err


def test_render_names_a_missing_mesh(octa_doc, tmp_path, capsys):
    doc = copy.deepcopy(octa_doc)
    doc["object"]["source"] = "no-such-mesh.stl"
    src = tmp_path / "regions.json"
    src.write_text(json.dumps(doc))
    with pytest.raises(SystemExit) as exc:
        main(["render", str(src)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "object.source" in err and "no-such-mesh.stl" in err and "--object" in err


def test_regions_writes_png_and_glb_and_survives_a_render_failure(tmp_path, monkeypatch):
    out = tmp_path / "a"
    s = run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4,
                    "sample", 400, 0, str(out))
    assert s["pictures"] == [str(out / "regions.png"), str(out / "regions.glb")]
    from PIL import Image

    assert Image.open(out / "regions.png").size[0] == 2 * 512

    import exgrasp.pictures.scene

    def boom(*a, **k):
        raise RuntimeError("no pixels today")

    monkeypatch.setattr(exgrasp.pictures.scene, "render_regions", boom)
    out2 = tmp_path / "b"
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        s = run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4,
                        "sample", 400, 0, str(out2))
    assert s["pictures"] == []
    assert (out2 / "regions.json").exists() and not (out2 / "regions.png").exists()
    msgs = [str(x.message) for x in w if issubclass(x.category, ExgraspWarning)]
    assert any("no pixels today" in m and "regions.json written" in m for m in msgs)

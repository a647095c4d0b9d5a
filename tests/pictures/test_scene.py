"""Region scenes (:mod:`exgrasp.pictures.scene`): colours, legend, patches, overlaps, titles."""

from __future__ import annotations

import copy

import numpy as np

from exgrasp.mesh.builtin import builtin_object
from exgrasp.pictures.render import parse_views, render_scene
from exgrasp.pictures.scene import fmt_area, fmt_pct, region_scene, region_title, render_regions

from .pixels import near_colour

SMALL = (120, 120)


def test_region_colours_spheres_and_legend(octa_doc):
    img = render_regions(octa_doc, views="front,back", size=SMALL, supersample=2)
    assert img.shape[1] == 2 * SMALL[0]
    scene = region_scene(octa_doc)
    seen = 0
    for n, c in enumerate(scene.colors):
        # the legend swatch is the exact colour
        exact = np.all(img == np.round(np.asarray(c) * 255).astype(np.uint8), axis=-1)
        assert exact.sum() >= 100, f"legend swatch of contact {n} missing"
        seen += near_colour(img[: -40], c).sum() > 20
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
    mask = near_colour(r.image, scene.colors[0])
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
    assert near_colour(r.image, scene.colors[k]).sum() > 30
    assert near_colour(r.image, scene.colors[j]).sum() > 30


def test_area_and_percentage_formats() -> None:
    assert fmt_area(1e-4) == "1 cm²" and fmt_area(1.234e-3) == "12.3 cm²"
    assert [fmt_pct(f) for f in (0.5, 0.05, 0.0005, 0.0)] == ["50%", "5.0%", "0.05%", "0%"]


def test_region_title_states_task_goal_and_guarantee(octa_doc) -> None:
    title = region_title(octa_doc)
    parts = title.split(" · ")
    assert parts[0] == octa_doc["object"]["source"]
    assert "goal quality" in parts and "β = 0.4" in parts
    assert f"guarantee Q(C) ≥ {octa_doc['guaranteed_quality']:.4g} (β·Q(G))" in parts
    closure = dict(octa_doc, goal="closure", force_closure=True)
    assert region_title(closure).endswith("guarantee: force-closure")
    assert "β" not in region_title(closure)

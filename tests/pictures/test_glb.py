"""regions.glb (:mod:`exgrasp.pictures.glb`): nodes, materials, geometry read back with trimesh."""

from __future__ import annotations

import numpy as np
import pytest

from exgrasp.mesh.builtin import builtin_object
from exgrasp.pictures.glb import export_glb, glb_bytes, read_glb_json, region_geometry, srgb_to_linear
from exgrasp.pictures.palette import palette
from exgrasp.pictures.scene import region_scene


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


def test_srgb_to_linear_known_values() -> None:
    np.testing.assert_allclose(srgb_to_linear(np.array([0.0, 0.04045, 0.5, 1.0, 1.5])),
                               [0.0, 0.04045 / 12.92, ((0.5 + 0.055) / 1.055) ** 2.4, 1.0, 1.0],
                               rtol=1e-12)


def test_glb_bytes_parse_back_with_trimesh(octa_doc) -> None:
    """The bytes alone (no file): nodes, region triangles on the regions' samples, metadata."""
    import io

    import trimesh

    scene = region_scene(octa_doc)
    data = glb_bytes(scene)
    assert data[:4] == b"glTF"
    sc = trimesh.load(io.BytesIO(data), file_type="glb")
    n = len(octa_doc["contacts"])
    assert set(sc.geometry) >= {"object"} | {f"contact_{i}" for i in range(n)}
    for i in range(n):
        tris = region_geometry(scene, i)
        if f"region_{i}" in sc.geometry:
            assert len(tris) > 0
            # every disc corner lies within a disc radius (plus the offset) of some sample
            samples = np.asarray(octa_doc["contacts"][i]["samples"])[:, :3]
            d = np.linalg.norm(sc.geometry[f"region_{i}"].vertices[:, None] - samples[None], axis=-1).min(1)
            assert d.max() < 0.02
        else:
            assert len(tris) == 0
    assert read_glb_json(data)["asset"]["version"] == "2.0"


def test_export_glb_of_a_scene_needs_a_path(octa_doc) -> None:
    with pytest.raises(ValueError, match="out is required"):
        export_glb(region_scene(octa_doc))

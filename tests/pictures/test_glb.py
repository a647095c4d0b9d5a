"""regions.glb (:mod:`exgrasp.pictures.glb`): nodes, materials, geometry read back with trimesh."""

from __future__ import annotations

import numpy as np

from exgrasp.mesh.builtin import builtin_object
from exgrasp.pictures.glb import export_glb, read_glb_json, srgb_to_linear
from exgrasp.pictures.palette import palette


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

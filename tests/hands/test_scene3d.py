"""hand.glb and the hand viewer: the GLB holds the hand's link meshes at the grasp's configuration."""

from __future__ import annotations

import base64
import json
import re
import warnings

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.pictures.glb import read_glb_json


@pytest.fixture(scope="module")
def fitted_dir(tmp_path_factory, cylinder_regions):
    from exgrasp.hands.app import run_fit

    out = tmp_path_factory.mktemp("fit3d")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = run_fit(str(cylinder_regions), "builtin:exhand", 1, str(out), seed=2, tries=40,
                          simulate=False)
    assert summary["found"] == 1  # seeded: the cylinder case is reachable
    return out


def _glb_meshes(data: bytes) -> dict[str, np.ndarray]:
    """Node name -> POSITION array of its mesh, read from the GLB's own buffers."""
    import struct

    gltf = read_glb_json(data)
    json_len = struct.unpack_from("<I", data, 12)[0]
    bin_start = 20 + json_len + 8
    out = {}
    for node in gltf["nodes"]:
        if "mesh" not in node:
            continue
        prim = gltf["meshes"][node["mesh"]]["primitives"][0]
        acc = gltf["accessors"][prim["attributes"]["POSITION"]]
        view = gltf["bufferViews"][acc["bufferView"]]
        start = bin_start + view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        arr = np.frombuffer(data, dtype="<f4", count=3 * acc["count"], offset=start).reshape(-1, 3)
        m = np.eye(4) if "matrix" not in node else np.array(node["matrix"]).reshape(4, 4).T
        out[node["name"]] = arr @ m[:3, :3].T + m[:3, 3]
    return out


def test_fit_writes_a_glb_with_the_hand_links_at_the_grasp(fitted_dir, exhand):
    from exgrasp.hands.scene3d import hand_grasp_scene

    data = (fitted_dir / "hand.glb").read_bytes()
    meshes = _glb_meshes(data)
    scene = hand_grasp_scene(str(fitted_dir / "handgrasps.json"), 0, hand=exhand)
    assert [n for n, _, _ in scene.links] == list(exhand.links)  # every link with colliding geoms
    for name, v, _ in scene.links:  # every link, with its vertices where MuJoCo puts them
        np.testing.assert_allclose(meshes[f"hand_{name}"], v, atol=1e-6)
    assert "object" in meshes and any(k.startswith("region_") for k in meshes)
    doc = json.loads((fitted_dir / "handgrasps.json").read_text())
    chosen = sorted((c for c in doc["grasps"][0]["contacts"] if c["region"] is not None),
                    key=lambda c: c["region"])
    for n, c in enumerate(chosen):  # a ball around each certified contact
        np.testing.assert_allclose(meshes[f"certified_{n}"].mean(axis=0), c["point"], atol=1e-4)


def test_glb_hand_touches_the_object_where_the_contacts_are(fitted_dir, exhand):
    """The link meshes come from the grasp's configuration: each certified contact lies on its
    own link's triangles, up to the penetration (<= 1 mm), the touch distance (0.1 mm) and the
    facets of the capsule meshes (12 segments around 9 mm: 0.3 mm)."""
    import trimesh

    from exgrasp.hands.scene3d import hand_grasp_scene

    meshes = _glb_meshes((fitted_dir / "hand.glb").read_bytes())
    faces = {n: f for n, _, f in hand_grasp_scene(str(fitted_dir), 0, hand=exhand).links}
    doc = json.loads((fitted_dir / "handgrasps.json").read_text())
    for c in doc["grasps"][0]["contacts"]:
        if c["region"] is None:
            continue
        link = trimesh.Trimesh(meshes[f"hand_{c['link']}"], faces[c["link"]], process=False)
        _, dist, _ = trimesh.proximity.closest_point(link, np.array([c["point"]]))
        assert dist[0] < 1.5e-3, (c["link"], dist[0])


def test_hand_view_command_writes_viewer_with_the_hand(fitted_dir, tmp_path, capsys, exhand):
    from exgrasp.hands.scene3d import hand_grasp_scene

    out = tmp_path / "v.html"
    glb = tmp_path / "v.glb"
    with pytest.raises(SystemExit) as code:
        main(["hand", "view", str(fitted_dir), "--out", str(out), "--glb", str(glb)])
    assert code.value.code == 0
    assert capsys.readouterr().out.split() == [str(out), str(glb)]
    page = out.read_text()
    blob = re.search(r'<script type="application/json" id="exgrasp-data">(.*?)</script>', page, re.S)
    data = json.loads(blob.group(1).replace("<\\/", "</"))
    links = hand_grasp_scene(str(fitted_dir), 0, hand=exhand).links
    assert [e["name"] for e in data["extra"]] == [n for n, _, _ in links]
    for e, (_, v, f) in zip(data["extra"], links, strict=True):
        pos = np.frombuffer(base64.b64decode(e["positions"]), dtype="<f4").reshape(-1, 3)
        np.testing.assert_allclose(pos, v[f].reshape(-1, 3), atol=1e-6)
    assert "D.extra" in page  # the page's script draws them
    assert set(_glb_meshes(glb.read_bytes())) >= {f"hand_{n}" for n, _, _ in links}


@pytest.mark.parametrize("args,match", [
    (["--grasp", "5"], r"grasps\[5\]: out of range"),
    (["--regions", "/no/such/regions.json"], r"/no/such/regions\.json"),
])
def test_hand_view_bad_input_is_exit_2(fitted_dir, tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as code:
        main(["hand", "view", str(fitted_dir / "handgrasps.json"), "--out", str(tmp_path / "x.html"),
              *args])
    assert code.value.code == 2
    err = capsys.readouterr().err
    assert re.search(match, err) and err.count("\n") == 1
    assert not (tmp_path / "x.html").exists()


def test_hand_view_refuses_a_regions_file(cylinder_regions, tmp_path, capsys):
    with pytest.raises(SystemExit) as code:
        main(["hand", "view", str(cylinder_regions), "--out", str(tmp_path / "x.html")])
    assert code.value.code == 2
    assert "format: expected 'exgrasp.handgrasps/1'" in capsys.readouterr().err

"""The offline HTML viewer: self-contained page, and a real headless chromium run.

The browser test skips, saying why, where Debian's chromium is absent; ``make
test`` installs it (target ``deps-browser``) so CI runs it.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from exgrasp.apps.pipeline import run_regions
from exgrasp.cli import main
from exgrasp.pictures.render import NAMED_VIEWS, View
from exgrasp.pictures.scene import region_scene
from exgrasp.pictures.viewer import viewer_data, viewer_html, write_viewer


@pytest.fixture(scope="module")
def octa(tmp_path_factory):
    out = tmp_path_factory.mktemp("view")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4, "sample",
                1500, 0, str(out), render=False)
    return out / "regions.json"


def _data_of(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="exgrasp-data">(.*?)</script>', page, re.S)
    assert m, "the page embeds its data"
    return json.loads(m.group(1))


def test_page_is_self_contained(octa):
    page = viewer_html(region_scene(octa))
    # nothing fetched: no external script, stylesheet, image or font, no URL at all
    assert not re.search(r"https?://", page)
    assert not re.search(r"<(script|link|img)[^>]*\b(src|href)=", page)
    assert "@import" not in page and "url(" not in page
    data = _data_of(page)
    assert len(data["regions"]) == 8 and len(data["contacts"]) == 8
    assert all(re.fullmatch(r"#[0-9A-F]{6}", r["color"]) for r in data["regions"])
    assert "exgrasp region viewer" in page            # the inlined script


def test_viewer_data_round_trips_the_geometry(octa):
    scene = region_scene(octa)
    data = viewer_data(scene)
    import base64

    tri = np.frombuffer(base64.b64decode(data["object"]["positions"]), dtype="<f4").reshape(-1, 3, 3)
    np.testing.assert_allclose(tri, scene.mesh.vertices[scene.mesh.faces], atol=1e-7)
    k = int(np.flatnonzero(scene.areas > 0)[0])
    discs = np.frombuffer(base64.b64decode(data["regions"][k]["discs"]), dtype="<f4").reshape(-1, 7)
    assert len(discs) == scene.splats.membership[:, k].sum()
    np.testing.assert_allclose(np.linalg.norm(discs[:, 3:6], axis=1), 1.0, atol=1e-6)
    assert data["regions"][k]["area"] == pytest.approx(float(scene.areas[k]), rel=1e-12)


def test_view_command_writes_the_page(octa, tmp_path, capsys):
    out = tmp_path / "v.html"
    with pytest.raises(SystemExit) as exc:
        main(["view", str(octa), "--out", str(out)])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert out.read_text().startswith("<!DOCTYPE html>")


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _run_chromium(url: str, tmp_path, tag: str) -> tuple[np.ndarray, str]:
    exe = _chromium()
    shot = tmp_path / f"{tag}.png"
    profile = tmp_path / f"profile-{tag}"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-default-apps", "--mute-audio", "--enable-unsafe-swiftshader",
           f"--user-data-dir={profile}", f"--screenshot={shot}", "--window-size=800,600",
           "--virtual-time-budget=5000", "--dump-dom", url]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=90,
                          env={**os.environ, "HOME": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    from PIL import Image

    return np.asarray(Image.open(shot).convert("RGB")), proc.stdout


def _chroma_hits(img: np.ndarray, hexcolor: str, tol: float = 0.03) -> int:
    c = np.array([int(hexcolor[i:i + 2], 16) for i in (1, 3, 5)], dtype=np.float64)
    target = c[:2] / c.sum()
    f = img.astype(np.float64)
    ch = f[..., :2] / np.maximum(f.sum(-1, keepdims=True), 1.0)
    sat = (f.max(-1) - f.min(-1)) > 30
    return int((sat & (np.abs(ch - target).max(-1) < tol)).sum())


@pytest.mark.skipif(_chromium() is None,
                    reason="Debian's chromium is not installed (make test installs it: make deps-browser)")
@pytest.mark.parametrize("mode", ["default", "canvas2d"])
def test_viewer_draws_regions_in_headless_chromium(octa, tmp_path, mode):
    page = write_viewer(octa, tmp_path / "regions.html")
    data = _data_of(open(page).read())
    # the region facing the page's initial camera, and its example contact
    az, el = NAMED_VIEWS["front"]
    toward = View("front", az, el).direction
    normals = np.array([json.load(open(octa))["example"]["contacts"][i]["normal"] for i in range(8)])
    k = int(np.argmax(normals @ toward))
    frag = f"#hover=contact:{k}" + ("&renderer=canvas2d" if mode == "canvas2d" else "")
    url = "file://" + os.path.abspath(page) + frag
    img, dom = _run_chromium(url, tmp_path, mode)
    body = re.search(r"<body[^>]*data-ready[^>]*>", dom)
    assert body, "the page's script ran to the end (data-ready)"
    renderer = re.search(r'data-renderer="([^"]+)"', body.group(0)).group(1)
    if mode == "canvas2d":
        assert renderer == "canvas2d"
    else:
        assert renderer in ("webgl", "canvas2d")      # canvas2d: WebGL missing, fell back
    hover = re.search(r'data-hover="([^"]*)"', body.group(0))
    assert hover and f"contact {k} " in hover.group(1) and "area" in hover.group(1)
    # the 3-D view (right of the 270 px panel) shows the object and the facing regions' colours
    view = img[:, 280:]
    grey = (np.ptp(view.astype(int), axis=-1) < 8) & (view.min(-1) < 235) & (view.min(-1) > 40)
    assert grey.sum() > 5000, "the object is drawn"
    facing = [n for n in range(8) if normals[n] @ toward > 0.3 and data["regions"][n]["area"] > 0]
    assert facing
    for n in facing:
        assert _chroma_hits(view, data["regions"][n]["color"]) > 40, f"region {n} colour not on screen"

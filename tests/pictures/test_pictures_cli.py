"""``exgrasp render`` and the pictures ``exgrasp regions`` writes.

These span the CLI, the pipeline and the pictures modules.
"""

from __future__ import annotations

import copy
import json
import os
import warnings

import pytest

from exgrasp.apps.pipeline import run_regions
from exgrasp.cli import main
from exgrasp.errors import ExgraspWarning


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

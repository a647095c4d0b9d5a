"""Every JSON, shell and Python block of the README runs as written (issue 11, items 2-4).

Blocks are fenced with a language: ``sh``, ``json`` and ``python`` blocks are run;
``text`` blocks are outputs, synopses and trees. A runnable block that cannot run
here is preceded by ``<!-- illustrative: WHY -->``; there are few, each says why.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BIN = Path(sys.executable).parent
RUNNABLE = ("sh", "json", "python")
_FENCE = re.compile(r"(?:<!-- illustrative: (?P<why>[^>]+?) -->\n)?```(?P<lang>[a-z]*)\n(?P<body>.*?)\n```",
                    re.S)


def readme_blocks() -> list[tuple[str, str, str | None]]:
    """``(language, body, illustrative reason or None)`` of every fenced block."""
    return [(m["lang"], m["body"], m["why"]) for m in _FENCE.finditer(README.read_text())]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    return env


def _sh(line: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", line], cwd=cwd, env=_env(), capture_output=True,
                          text=True, timeout=600)


def test_item2_item3_every_block_has_a_language_and_few_are_illustrative():
    blocks = readme_blocks()
    assert sum(README.read_text().count(f) for f in ("```\n",)) == len(blocks)  # closers only
    langs = [lang for lang, _, _ in blocks]
    assert all(lang in RUNNABLE + ("text",) for lang in langs), langs
    illustrative = [why for lang, _, why in blocks if why is not None]
    assert all(len(why) > 20 for why in illustrative)
    assert len(illustrative) <= 3
    assert langs.count("json") >= 3 and langs.count("sh") >= 2 and langs.count("python") >= 1


def test_item2_readme_json_blocks_work(tmp_path):
    """Each grasp JSON works with `exgrasp quality` without a warning (hand-typed normals
    such as 0.577 normalise silently); a rough one snaps and gives regions; the
    illustrative regions outline names only keys a real regions.json has."""
    ran = 0
    for k, (lang, body, why) in enumerate(readme_blocks()):
        if lang != "json":
            continue
        if why is not None:
            keys = set(re.findall(r'"([a-z_0-9]+)":', body))
            real = _real_regions_keys(tmp_path)
            assert keys - {"..."} <= real, keys - real
            ran += 1
            continue
        path = tmp_path / f"block{k}.json"
        path.write_text(body)
        doc = json.loads(body)
        assert doc["format"] == "exgrasp.grasp/1"
        if all("normal" in c for c in doc["contacts"]):
            r = _sh(f"exgrasp quality {path}", tmp_path)
            assert r.returncode == 0, r.stderr
            assert r.stderr == "", r.stderr  # no non-unit-normal warning
            assert set(json.loads(r.stdout)) == {"quality", "force_closure", "facets", "rank"}
        else:
            snapped = tmp_path / f"snapped{k}.json"
            r = _sh(f"exgrasp snap {path} --object {doc['object']} --out {snapped}", tmp_path)
            assert r.returncode == 0, r.stderr
            r = _sh(f"exgrasp regions {snapped} --object {doc['object']} --samples 4000 "
                    f"--out {tmp_path / f'out{k}'}", tmp_path)
            assert r.returncode == 0, r.stderr
            assert json.loads(r.stdout)["empty_regions"] == []
        ran += 1
    assert ran >= 3


def _real_regions_keys(tmp_path: Path) -> set[str]:
    out = tmp_path / "real"
    if not (out / "regions.json").exists():
        r = _sh(f"exgrasp regions builtin:mug-5-hard --object builtin:mug --task gravity "
                f"--samples 2000 --out {out}", tmp_path)
        assert r.returncode == 0, r.stderr
    keys: set[str] = set()

    def walk(v: object) -> None:
        if isinstance(v, dict):
            keys.update(v)
            for x in v.values():
                walk(x)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for x in v:
                walk(x)

    walk(json.loads((out / "regions.json").read_text()))
    return keys


def _session_files(tmp_path: Path) -> None:
    """``part.stl`` and ``rough.json`` that the README's example session names."""
    import numpy as np
    import trimesh

    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.mesh.examples import builtin_example

    mug = builtin_object("mug")
    trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(tmp_path / "part.stl")
    g = builtin_example("mug-5-hard")
    rng = np.random.default_rng(3)
    rough = {"format": "exgrasp.grasp/1", "contact_model": g.models[0].to_dict(),
             "contacts": [{"position": (p + rng.normal(scale=0.002, size=3)).tolist()}
                          for p in g.positions]}
    (tmp_path / "rough.json").write_text(json.dumps(rough))


def test_item2_readme_shell_blocks_run_as_written(tmp_path):
    _session_files(tmp_path)
    ran = 0
    for lang, body, why in readme_blocks():
        if lang != "sh" or why is not None:
            continue
        for line in body.splitlines():
            r = _sh(line, tmp_path)
            assert r.returncode == 0, f"{line}: {r.stderr}"
            ran += 1
    assert ran >= 6
    assert len((tmp_path / "grasps.jsonl").read_text().splitlines()) == 5
    assert (tmp_path / "out" / "part" / "regions.json").is_file()
    snapped = json.loads((tmp_path / "my_grasp.json").read_text())
    assert snapped["object"] == "part.stl" and all("normal" in c for c in snapped["contacts"])


def test_item3_readme_python_blocks_run_as_written(tmp_path):
    """In a fresh interpreter: `exgrasp.io` without its own import, draw_grasps on the
    Regions of compute_regions, save_regions; and `from exgrasp import *`."""
    code = [body for lang, body, why in readme_blocks() if lang == "python" and why is None]
    assert code
    for body in code:
        r = subprocess.run([sys.executable, "-c", body], cwd=tmp_path, capture_output=True,
                           text=True, timeout=600)
        assert r.returncode == 0, r.stderr
    from exgrasp.regions.file import load_regions

    rf = load_regions(str(tmp_path / "regions.json"))
    assert rf.example.n_contacts == 5 and all(len(r.positions) for r in rf.regions)
    r = subprocess.run([sys.executable, "-c", "from exgrasp import *; print(len(dir()))"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_item4_quick_start_says_how_to_run_the_cli():
    quick = README.read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert ".venv/bin/exgrasp" in quick and "source .venv/bin/activate" in quick
    makefile = (ROOT / "Makefile").read_text()
    demo = makefile.split("\ndemo:", 1)[1].split("\n\n", 1)[0]
    assert "$(BIN)/exgrasp --help" in demo and "$(BIN)/activate" in demo


@pytest.mark.parametrize("normal", [[0.577, 0.577, 0.577], [0.5, 0.866, 0.0], [0.0, 0.707, 0.707]])
def test_item2_hand_typed_normals_normalise_silently(normal, recwarn):
    from numpy.testing import assert_allclose

    from exgrasp.formats.grasp import grasp_from_dict

    doc = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
           "contacts": [{"position": [0, 0, 0], "normal": normal}]}
    g = grasp_from_dict(doc, "g.json")
    assert not [w for w in recwarn.list if "normal" in str(w.message)]
    assert_allclose(g.normals[0], normal / __import__("numpy").linalg.norm(normal), rtol=1e-15)


def test_item2_normals_beyond_the_tolerance_warn():
    from exgrasp.errors import ExgraspWarning
    from exgrasp.formats.grasp import grasp_from_dict
    from exgrasp.tol import TOL

    assert TOL.unit_normal == 1e-3
    length = 1 + 1.5 * TOL.unit_normal
    doc = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
           "contacts": [{"position": [0, 0, 0], "normal": [0, 0, length]}]}
    with pytest.warns(ExgraspWarning, match=r"g.json: contacts\[0\]\.normal: normal has length"):
        grasp_from_dict(doc, "g.json")

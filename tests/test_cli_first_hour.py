"""Issue 11, items 9, 11, 12 (--no-pictures), 15 and 18: the command line as a new user meets it."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.formats.grasp import load_grasp

from .helpers import TESTS_DIR, independent_quality

BATCH_MANIFEST = TESTS_DIR / "data" / "batch" / "manifest.json"


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code), out, err


@pytest.fixture(scope="module")
def mug_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("mug")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", "builtin:mug-5-hard", "--object", "builtin:mug", "--task", "gravity",
              "--samples", "800", "--out", str(out / "r")])
    assert exc.value.code == 0
    return out / "r"


# --------------------------------------------------------------------------- item 9


def test_item9_schema_check_without_name_uses_the_format_field(mug_dir: Path, tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    regions = mug_dir / "regions.json"
    code, out, _ = _run(["schema", "--check", str(regions)], capsys)
    assert (code, out) == (0, f"{regions}: valid\n")

    # a grasp file: validated as a grasp (a broken one fails with the grasp loader's message)
    doc = json.loads(regions.read_text())["example"]
    good = tmp_path / "g.json"
    good.write_text(json.dumps(doc))
    assert _run(["schema", "--check", str(good)], capsys)[:2] == (0, f"{good}: valid\n")
    doc["contacts"][0]["normal"] = [0, 0, 0]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    code, out, err = _run(["schema", "--check", str(bad)], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"exgrasp: error: {bad}") and "normal" in err and err.count("\n") == 1

    # no format field: one line naming the file and the field, not the list of schemas
    none = tmp_path / "none.json"
    none.write_text(json.dumps({"contacts": []}))
    code, out, err = _run(["schema", "--check", str(none)], capsys)
    assert code == 2 and out == ""
    assert f"{none}: format: expected one of exgrasp.grasp/1" in err and "got None" in err


@pytest.mark.parametrize("named", [True, False], ids=["schema-batch", "by-format"])
def test_item9_schema_batch_check_works_without_jsonschema(
        named: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "jsonschema", None)  # `import jsonschema` raises ImportError
    with pytest.raises(ImportError):
        import jsonschema  # noqa: F401
    name = ["batch"] if named else []
    code, out, err = _run(["schema", *name, "--check", str(BATCH_MANIFEST)], capsys)
    assert (code, out, err) == (0, f"{BATCH_MANIFEST}: valid\n", "")

    doc = json.loads(BATCH_MANIFEST.read_text())
    doc["product"]["goals"] = ["qualty"]
    bad = tmp_path / "manifest.json"
    bad.write_text(json.dumps(doc))
    for sub in ("meshes", "examples", "tasks"):
        os.symlink(BATCH_MANIFEST.parent / sub, tmp_path / sub)
    code, out, err = _run(["schema", *name, "--check", str(bad)], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"exgrasp: error: {bad}") and "qualty" in err and err.count("\n") == 1


# --------------------------------------------------------------------------- item 11


@pytest.mark.parametrize("where", ["before", "after"])
def test_item11_verbose_and_quiet_work_after_the_subcommand(where: str, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    args = ["regions", "builtin:mug-5-hard", "--object", "builtin:mug", "--task", "gravity",
            "--samples", "300", "--no-pictures", "--out", str(tmp_path / "v")]
    code, out, err = _run(["-v", *args] if where == "before" else [*args, "-v"], capsys)
    assert code == 0
    lines = err.splitlines()
    # stages, counts and timings, one line each
    assert "exgrasp: example builtin:mug-5-hard: 5 contacts; task gravity" in lines
    obj = [x for x in lines if x.startswith("exgrasp: object builtin:mug: ")]
    assert len(obj) == 1 and " faces, area " in obj[0] and obj[0].endswith(" s)")
    fam = [x for x in lines if x.startswith("exgrasp: family (quality, beta 0.8): Q(G) ")]
    assert len(fam) == 1 and "hull facets" in fam[0]
    reg = [x for x in lines if x.startswith("exgrasp: regions (sample): 1500 candidate decisions")]
    assert len(reg) == 1
    summary = json.loads(out)
    doc = json.loads((tmp_path / "v" / "regions.json").read_text())
    per_region = [len(c["samples"]) for c in doc["contacts"]]
    assert f"points per region {per_region}" in reg[0]
    assert summary["out"] == str(tmp_path / "v" / "regions.json")
    assert f"exgrasp: wrote {tmp_path / 'v' / 'regions.json'}" in lines
    assert lines[-1].startswith("exgrasp: done in ")

    # -q after the subcommand silences the empty-region warning that plain runs print
    empty = ["regions", "builtin:octahedron-8-hard", "--object", "builtin:mug", "--samples", "100",
             "--no-pictures", "--force", "--out", str(tmp_path / "q")]
    code, _, err = _run(empty, capsys)
    assert code == 0 and "exgrasp: warning: the region of contact(s)" in err
    code, _, err = _run([*empty, "-q"], capsys)
    assert (code, err) == (0, "")
    code, _, err = _run(["-q", *empty, "-v"], capsys)  # quiet wins wherever it stands
    assert (code, err) == (0, "")


# --------------------------------------------------------------------------- item 12


def test_item12_no_pictures_on_regions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "np"
    out.mkdir()
    (out / "regions.png").write_bytes(b"an older picture")  # must not outlive the new result
    code, stdout, _ = _run(["-q", "regions", "builtin:mug-5-hard", "--object", "builtin:mug",
                            "--task", "gravity", "--samples", "300", "--no-pictures", "--out",
                            str(out)], capsys)
    assert code == 0 and json.loads(stdout)["pictures"] == []
    assert sorted(os.listdir(out)) == ["regions.json"]

    planar = tmp_path / "planar"
    code, _, _ = _run(["-q", "regions", "builtin:disk-3-frictionless", "--object", "builtin:disk",
                       "--samples", "200", "--no-pictures", "--out", str(planar)], capsys)
    assert code == 0 and sorted(os.listdir(planar)) == ["regions.json"]
    code, _, _ = _run(["-q", "regions", "builtin:disk-3-frictionless", "--object", "builtin:disk",
                       "--samples", "200", "--force", "--out", str(planar)], capsys)
    assert code == 0 and sorted(os.listdir(planar)) == ["force_space.png", "outline.png",
                                                        "regions.json"]


# --------------------------------------------------------------------------- item 15


def test_item15_space_defaults_to_each_contacts_own_example_normal(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "space"
    code, stdout, _ = _run(["-q", "space", "builtin:octahedron-8-hard", "--depth", "0", "--out",
                            str(out)], capsys)
    assert code == 0
    summary = json.loads(stdout)
    # one --normal for all left 7 of 8 octahedron contacts empty; each own normal fills them all
    assert summary["empty_regions"] == []
    assert all(v > 0 for v in summary["certified_volumes"])
    doc = json.loads((out / "space.json").read_text())
    example = load_grasp("builtin:octahedron-8-hard")
    assert doc["normals"] == "example"
    for n, c in enumerate(doc["contacts"]):
        np.testing.assert_allclose(c["normals"], example.normals[n:n + 1], rtol=0, atol=1e-15)

    # drawn grasps carry each contact's own normal and meet the guarantee, checked by a hull of
    # each grasp's own wrenches (the ball has no finite LP form; tests/helpers.py)
    code, stdout, _ = _run(["-q", "sample", str(out / "space.json"), "--count", "40"], capsys)
    assert code == 0
    from exgrasp.formats.grasp import grasp_from_dict
    from exgrasp.formats.task import load_task

    task = load_task("ball")
    for line in stdout.splitlines():
        g = grasp_from_dict(json.loads(line))
        np.testing.assert_allclose(g.normals, example.normals, rtol=0, atol=1e-12)
        assert independent_quality(g, task) >= doc["guaranteed_quality"] * (1 - 1e-9)

    # the old behaviour is still there: one --normal for every contact
    code, stdout, _ = _run(["-q", "space", "builtin:octahedron-8-hard", "--depth", "0", "--normal",
                            "1,1,1", "--out", str(tmp_path / "one")], capsys)
    assert code == 0 and json.loads(stdout)["empty_regions"] == [1, 2, 3, 4, 5, 6, 7]
    one = json.loads((tmp_path / "one" / "space.json").read_text())
    np.testing.assert_allclose(one["normals"], [[3 ** -0.5] * 3], rtol=1e-12)

    # render draws space.json (certified pieces in each contact's colour)
    code, stdout, _ = _run(["render", str(out), "--size", "120x120", "--supersample", "1"], capsys)
    assert code == 0 and stdout.strip() == str(out / "space.png")
    from PIL import Image

    from exgrasp.pictures.palette import palette

    img = np.asarray(Image.open(out / "space.png").convert("RGB"), dtype=np.float64)
    chroma = img / np.maximum(img.sum(axis=2, keepdims=True), 1.0)
    for color in palette(8):
        target = color / color.sum()
        assert (np.abs(chroma - target).sum(axis=2) < 0.01).sum() > 20, color
    code, _, err = _run(["view", str(out)], capsys)
    assert code == 2 and f"exgrasp render {out}" in err


def test_item15_render_and_view_on_planar_results_point_to_the_planar_pictures(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "planar"
    code, _, _ = _run(["-q", "regions", "builtin:disk-3-frictionless", "--object", "builtin:disk",
                       "--samples", "200", "--out", str(out)], capsys)
    assert code == 0
    for command in ("render", "view"):
        code, stdout, err = _run([command, str(out)], capsys)
        assert code == 2 and stdout == ""
        assert err.count("\n") == 1
        assert "exgrasp.regions2d/1 is a planar result" in err
        assert str(out / "force_space.png") in err and str(out / "outline.png") in err


# --------------------------------------------------------------------------- item 18


@pytest.mark.parametrize("command", ["render", "view"])
def test_item18_render_and_view_refuse_to_overwrite_without_force(
        command: str, mug_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / ("p.png" if command == "render" else "p.html")
    target.write_bytes(b"keep me")
    extra = ["--size", "64x64", "--supersample", "1"] if command == "render" else []
    code, stdout, err = _run([command, str(mug_dir), "--out", str(target), *extra], capsys)
    assert code == 2 and stdout == ""
    assert err == f"exgrasp: error: --out {target}: already exists; pass --force to overwrite it\n"
    assert target.read_bytes() == b"keep me"
    code, stdout, _ = _run([command, str(mug_dir), "--out", str(target), "--force", *extra], capsys)
    assert code == 0 and stdout.strip() == str(target) and target.read_bytes() != b"keep me"
    if command == "render":
        # regions already wrote regions.png beside regions.json: the default target is guarded too
        code, _, err = _run(["render", str(mug_dir), *extra], capsys)
        assert code == 2 and "regions.png: already exists; pass --force" in err
        glb = tmp_path / "x.glb"
        glb.write_bytes(b"keep")
        code, _, err = _run(["render", str(mug_dir), "--out", str(tmp_path / "new.png"), "--glb",
                             str(glb), *extra], capsys)
        assert code == 2 and f"--out {glb}: already exists" in err and glb.read_bytes() == b"keep"
        assert not (tmp_path / "new.png").exists()

"""Files through the command line, across formats, regions and cli: provenance, unrounded samples,
``--force``, and bad arguments (exit 2, one line).

What belongs to one module lives in that module's test file (formats/test_grasp.py,
formats/test_schemas.py, core/test_hull.py, mesh/test_load.py, ...).
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from ..helpers import run_cli

# --------------------------------------------------------------------------- provenance


def test_provenance_is_complete(small_run):
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    prov = doc["provenance"]
    for key in ("example", "task", "object"):
        path = small_run / {"example": "example.json", "task": "task.json", "object": "octa.stl"}[key]
        assert prov[key] == str(path)
        assert prov[f"{key}_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert len(prov[f"{key}_content_sha256"]) == 64
    assert prov["parameters"] == {"goal": "closure", "beta": 0.8, "epsilon": 1e-3,
                                  "method": "sample", "samples": 500, "seed": 7, "at": "area"}
    assert prov["tolerances"]["membership"] == pytest.approx(1e-12, rel=0)
    assert set(prov["versions"]) >= {"exgrasp", "python", "numpy", "scipy", "trimesh"}
    assert prov["exgrasp_version"] == prov["versions"]["exgrasp"]


def test_samples_are_written_unrounded(small_run):
    """The file holds exactly the certified contacts (rounding would move them)."""
    from exgrasp.regions.file import load_regions

    rf = load_regions(str(small_run / "out"))
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    for region, c in zip(rf.regions, doc["contacts"], strict=True):
        rows = np.array(c["samples"])
        assert np.array_equal(region.positions, rows[:, :3])


# --------------------------------------------------------------------------- outputs


def test_force_is_needed_to_overwrite(tmp_path, capsys, small_run):
    regions = small_run / "out"
    target = tmp_path / "grasps.jsonl"
    target.write_text("keep")
    code, _, err = run_cli(["sample", str(regions), "--out", str(target)], capsys)
    assert code == 2 and err == f"exgrasp: error: --out {target}: already exists; pass --force to " \
                                "overwrite it\n"
    assert target.read_text() == "keep"
    code, _, _ = run_cli(["sample", str(regions), "--out", str(target), "--count", "2", "--force"], capsys)
    assert code == 0 and len(target.read_text().splitlines()) == 2
    code, _, err = run_cli(["sample", str(regions), "--out", str(tmp_path)], capsys)
    assert code == 2 and "is a directory" in err
    demo = tmp_path / "demo"
    demo.mkdir()
    (demo / "summary.json").write_text("{}")
    code, _, err = run_cli(["demo", "--out", str(demo), "--count", "1"], capsys)
    assert code == 2 and "summary.json already exists; pass --force" in err
    (tmp_path / "file").write_text("")
    code, _, err = run_cli(["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                            "--out", str(tmp_path / "file")], capsys)
    assert code == 2 and "exists and is not a directory" in err


@pytest.mark.parametrize(("args", "message"), [
    (["--seed", "-1"], "--seed"),
    (["--samples", "0"], "--samples"),
    (["--samples", "100000000"], "--samples"),
    (["--epsilon", "-0.1", "--goal", "closure"], "expected a finite number > 0, got -0.1"),
    (["--epsilon", "nan", "--goal", "closure"], "--epsilon"),
    (["--beta", "nan"], "--beta"),
    (["--beta", "inf"], "beta"),
])
def test_bad_arguments_exit_2(args, message, tmp_path, capsys):
    code, _, err = run_cli(["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                            "--out", str(tmp_path / "o"), *args], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("task", [{"type": "polytope", "wrenches": [[0, 0, 1], [0, 1, 0]]},
                                  {"type": "ball", "dim": 3}])
def test_a_task_of_the_wrong_dimension_is_bad_input(task, tmp_path, capsys):
    path = tmp_path / "t.json"
    path.write_text(json.dumps(task))
    for args in (["quality", "builtin:octahedron-8-hard", "--task", str(path)],
                 ["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                  "--task", str(path), "--out", str(tmp_path / "o")]):
        code, _, err = run_cli(args, capsys)
        assert code == 2 and "wrench dimension 3 does not match the grasp's 6" in err


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf"])
def test_space_refuses_a_closure_margin_that_is_not_positive(value, tmp_path, capsys):
    code, _, err = run_cli(["space", "builtin:octahedron-8-hard", "--goal", "closure", "--epsilon", value,
                            "--normal", "0,0,1", "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "'--epsilon': expected a finite number > 0" in err
    assert not (tmp_path / "o").exists()

"""The command line: each command on built-ins, and the exit-code contract for bad input."""

import json
import os
import subprocess
import sys

import pytest

from exgrasp.cli import main


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


@pytest.fixture(scope="module")
def mug_regions(tmp_path_factory):
    out = tmp_path_factory.mktemp("mug")
    with pytest.raises(SystemExit) as exc:
        main(["regions", "builtin:mug-5-hard", "--object", "builtin:mug", "--task", "gravity",
              "--samples", "4000", "--out", str(out)])
    assert exc.value.code == 0
    return out


def test_quality_command(capsys):
    code, out, _ = run(["quality", "builtin:octahedron-8-hard"], capsys)
    data = json.loads(out)
    assert code == 0 and data["force_closure"] is True and data["facets"] > 0
    assert 0 < data["quality"] < 1
    code, out, _ = run(["quality", "builtin:octahedron-12-frictionless", "--task", "gravity",
                        "--object", "builtin:octahedron"], capsys)
    data = json.loads(out)
    assert code == 0 and data["force_closure"] is False and data["quality"] > 0


def test_regions_writes_the_documented_format(mug_regions):
    doc = json.loads((mug_regions / "regions.json").read_text())
    assert doc["format"] == "exgrasp.regions/1"
    for key in ("object", "example", "task", "goal", "beta", "example_quality",
                "guaranteed_quality", "method", "samples", "seed", "timings", "contacts"):
        assert key in doc
    assert set(doc["timings"]) >= {"hull", "epsilon", "regions", "total"}
    assert doc["example"]["format"] == "exgrasp.grasp/1"
    assert len(doc["contacts"]) == 5
    for c in doc["contacts"]:
        assert c["area"] > 0 and 0 < c["fraction"] < 1 and len(c["samples"][0]) == 6
    assert abs(doc["guaranteed_quality"] - 0.8 * doc["example_quality"]) < 1e-9


def test_sample_and_verify(mug_regions, capsys, tmp_path):
    code, out, _ = run(["sample", str(mug_regions / "regions.json"), "--count", "3"], capsys)
    lines = out.strip().splitlines()
    assert code == 0 and len(lines) == 3
    assert all(json.loads(line)["format"] == "exgrasp.grasp/1" for line in lines)
    target = tmp_path / "grasps.jsonl"
    code, _, _ = run(["sample", str(mug_regions), "--count", "2", "--out", str(target)], capsys)
    assert code == 0 and len(target.read_text().splitlines()) == 2
    # a drawn grasp is a valid input to `quality`
    (tmp_path / "g.json").write_text(lines[0])
    code, out, _ = run(["quality", str(tmp_path / "g.json"), "--task", "gravity"], capsys)
    assert code == 0 and json.loads(out)["quality"] > 0
    code, out, _ = run(["verify", str(mug_regions / "regions.json"), "--count", "40"], capsys)
    data = json.loads(out)
    assert code == 0 and data["all_pass"] and data["min"] >= data["guaranteed_quality"]


def test_verify_exits_1_when_the_guarantee_is_broken(mug_regions, capsys, tmp_path):
    doc = json.loads((mug_regions / "regions.json").read_text())
    doc["guaranteed_quality"] = 50.0  # no grasp of a mug is that good
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(doc))
    code, out, err = run(["verify", str(path), "--count", "5"], capsys)
    assert code == 1 and json.loads(out)["all_pass"] is False and "check failed" in err


def test_listings(capsys):
    code, out, _ = run(["objects"], capsys)
    assert code == 0 and "builtin:mug" in out and "builtin:bowl" in out
    code, out, _ = run(["examples"], capsys)
    assert code == 0 and "builtin:octahedron-8-hard" in out


def test_empty_region_set_is_reported_not_an_error(capsys, tmp_path):
    # the mug example cannot be carried onto a tiny octahedron far from its contacts
    code, out, err = run(["regions", "builtin:mug-5-hard", "--object", "builtin:box",
                          "--task", "gravity", "--beta", "1.5", "--samples", "500",
                          "--out", str(tmp_path / "o")], capsys)
    data = json.loads(out)
    assert code == 0 and data["empty_regions"], data
    assert "empty" in err


def test_refuses_to_overwrite_without_force(mug_regions, capsys):
    code, _, err = run(["regions", "builtin:mug-5-hard", "--object", "builtin:mug",
                        "--out", str(mug_regions)], capsys)
    assert code == 2 and "--force" in err


def _bad(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


GOOD = {"format": "exgrasp.grasp/1", "contact_model": {"type": "hard", "friction": 0.5},
        "contacts": [{"position": [0.1, 0, 0], "normal": [1, 0, 0]}]}


def _grasp(**changes):
    g = json.loads(json.dumps(GOOD))
    for path, value in changes.items():
        target = g
        keys = path.split(".")
        for k in keys[:-1]:
            target = target[int(k)] if k.isdigit() else target[k]
        last = keys[-1]
        if isinstance(target, list):
            target[int(last)] = value
        else:
            target[last] = value
    return json.dumps(g)


BAD_GRASPS = {
    "invalid json": ("{not json", "invalid JSON"),
    "format version": (_grasp(format="exgrasp.grasp/9"), "format"),
    "zero normal": (_grasp(**{"contacts.0.normal": [0, 0, 0]}), "contacts[0].normal"),
    "nan normal": ('{"format": "exgrasp.grasp/1", "contact_model": {"type": "hard"}, '
                   '"contacts": [{"position": [0,0,0], "normal": [NaN, 0, 1]}]}', "NaN"),
    "string in normal": (_grasp(**{"contacts.0.normal": [0, 0, "a"]}), "contacts[0].normal"),
    "negative friction": (_grasp(**{"contact_model.friction": -0.5}), "friction"),
    "edges below 3": (_grasp(**{"contact_model.edges": 2}), "edges"),
    "no contacts": (_grasp(contacts=[]), "contacts"),
}


@pytest.mark.parametrize("case", sorted(BAD_GRASPS))
def test_bad_grasp_files_exit_2_with_one_line(case, tmp_path, capsys):
    text, needle = BAD_GRASPS[case]
    path = _bad(tmp_path, "bad.json", text)
    code, out, err = run(["quality", path], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == ""
    assert len(lines) == 1 and lines[0].startswith("exgrasp: error: ") and "Traceback" not in err
    assert "bad.json" in lines[0] and needle in lines[0]


def test_non_unit_normal_is_normalised_with_a_warning(tmp_path, capsys):
    path = _bad(tmp_path, "g.json", _grasp(**{"contacts.0.normal": [2, 0, 0]}))
    from exgrasp.formats.grasp import load_grasp

    with pytest.warns(UserWarning, match="normalised"):
        g = load_grasp(path)
    assert abs(g.normals[0, 0] - 1.0) < 1e-15


@pytest.mark.parametrize("args,needle", [
    (["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron", "--beta", "0",
      "--out", "{tmp}/o"], "beta"),
    (["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron", "--beta", "-1",
      "--out", "{tmp}/o"], "beta"),
    (["regions", "builtin:octahedron-8-hard", "--object", "builtin:teapot", "--out", "{tmp}/o"],
     "teapot"),
    (["regions", "builtin:octahedron-8-hard", "--object", "{tmp}/missing.stl", "--out", "{tmp}/o"],
     "missing.stl"),
    (["regions", "builtin:octahedron-8-hard", "--object", "{tmp}/garbage.stl", "--out", "{tmp}/o"],
     "garbage.stl"),
    (["regions", "builtin:nothing", "--object", "builtin:box", "--out", "{tmp}/o"], "nothing"),
    (["quality", "builtin:octahedron-8-hard", "--task", "juggling"], "juggling"),
    (["regions", "{tmp}/flat.json", "--object", "builtin:box", "--out", "{tmp}/o"],
     "missing direction"),
    (["regions", "builtin:octahedron-12-frictionless", "--object", "builtin:octahedron",
      "--task", "ball", "--out", "{tmp}/o"], "cannot perform the task"),
    (["regions"], "Missing argument"),
    (["frobnicate"], "No such command"),
    (["regions", "builtin:octahedron-8-hard", "--object", "builtin:box", "--samples", "x",
      "--out", "{tmp}/o"], "samples"),
])
def test_bad_input_exits_2(args, needle, tmp_path, capsys):
    (tmp_path / "garbage.stl").write_bytes(b"\x00\x01garbage" * 10)
    flat = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
            "contacts": [{"position": [0, 0, 0.1 * i], "normal": [0, 0, 1]} for i in range(8)]}
    (tmp_path / "flat.json").write_text(json.dumps(flat))
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out, err = run(args, capsys)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("exgrasp: error: ") and needle in lines[0]
    assert not (tmp_path / "o" / "regions.json").exists()


def test_console_script_end_to_end(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "exgrasp")
    res = subprocess.run([exe, "quality", "builtin:octahedron-8-hard"], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0 and json.loads(res.stdout)["force_closure"] is True
    res = subprocess.run([exe, "quality", str(tmp_path / "nope.json")], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "nope.json" in res.stderr


def test_demo_runs_and_every_case_meets_its_guarantee(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "exgrasp")
    res = subprocess.run([exe, "demo", "--out", str(tmp_path / "d"), "--count", "30"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "every drawn grasp meets its guarantee: yes" in res.stdout
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert len(summary["cases"]) >= 4
    for case in summary["cases"]:
        assert not case["empty_regions"] and case["all_pass"]
        assert case["min_drawn_quality"] >= case["guaranteed_quality"] * (1 - 1e-9)


def test_planar_regions_sample_and_verify(capsys, tmp_path):
    """The planar path (fig. 5) through regions, sample and verify."""
    out = tmp_path / "disk"
    code, stdout, _ = run(["regions", "builtin:disk-3-frictionless", "--object", "builtin:disk",
                           "--goal", "closure", "--out", str(out)], capsys)
    assert code == 0 and json.loads(stdout)["dim"] == 2
    code, stdout, _ = run(["sample", str(out), "--count", "2"], capsys)
    lines = stdout.strip().splitlines()
    assert code == 0 and len(lines) == 2
    assert json.loads(lines[0])["format"] == "exgrasp.grasp2d/1"
    code, stdout, _ = run(["verify", str(out), "--count", "30"], capsys)
    assert code == 0 and json.loads(stdout)["all_pass"] is True
    code, stdout, _ = run(["examples"], capsys)
    assert "builtin:disk-3-frictionless" in stdout

"""Issue 10: ``exgrasp quality grasps.jsonl``, one JSON line per grasp (the output of ``sample``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.cli import main
from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import gravity_task
from exgrasp.formats.grasp_lines import is_grasp_lines, iter_grasp_lines
from exgrasp.io import grasp_to_dict

FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
PAIR = Grasp([[0.05, 0, 0], [-0.05, 0, 0]], [[1, 0, 0], [-1, 0, 0]], (FRICTIONLESS,))


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _random_grasps(count: int, seed: int) -> list[Grasp]:
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.mesh.examples import builtin_example
    from exgrasp.mesh.objects import sample_surface

    ex = builtin_example("mug-5-hard")
    pos, nor, _ = sample_surface(builtin_object("mug"), 5 * count, seed=seed)
    return [ex.with_contacts(pos[5 * i: 5 * i + 5], nor[5 * i: 5 * i + 5]) for i in range(count)]


def _jsonl(path, grasps) -> str:
    path.write_text("".join(json.dumps(grasp_to_dict(g)) + "\n" for g in grasps))
    return str(path)


@pytest.fixture(scope="module")
def sampled(tmp_path_factory):
    """``exgrasp regions`` then ``exgrasp sample --count 25``: a real sample output."""
    out = tmp_path_factory.mktemp("oct")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
              "--task", "gravity", "--beta", "0.5", "--samples", "400", "--out", str(out)])
    assert exc.value.code == 0
    lines = out / "grasps.jsonl"
    with pytest.raises(SystemExit) as exc:
        main(["sample", str(out / "regions.json"), "--count", "25", "--seed", "3",
              "--out", str(lines)])
    assert exc.value.code == 0
    return out


def test_quality_of_sample_output_one_line_per_grasp_and_the_guarantee_holds(sampled, capsys):
    lines = sampled / "grasps.jsonl"
    code, out, err = run(["quality", str(lines), "--task", "gravity"], capsys)
    assert code == 0 and err == ""  # no progress bar when stderr is not a terminal
    rows = [json.loads(x) for x in out.splitlines()]
    assert len(rows) == 25
    guarantee = json.loads((sampled / "regions.json").read_text())["guaranteed_quality"]
    assert guarantee > 0
    task = gravity_task()
    grasps = [g for _, g in iter_grasp_lines(lines)]
    for row, g in zip(rows, grasps, strict=True):
        q_lp = quality_lp(g.extremes()[0], task.points)  # independent of the hull code
        assert_allclose(row["quality"], q_lp, rtol=1e-6)
        assert q_lp >= guarantee * (1 - 1e-9)
        assert set(row) == {"quality", "force_closure", "facets", "rank"}


def test_quality_lines_equal_single_grasp_quality(tmp_path, capsys):
    grasps = _random_grasps(6, seed=11) + [PAIR]
    path = _jsonl(tmp_path / "g.jsonl", grasps)
    code, out, _ = run(["quality", path, "--task", "ball"], capsys)
    assert code == 0
    many = [json.loads(x) for x in out.splitlines()]
    for i, g in enumerate(grasps):
        one = tmp_path / f"one{i}.json"
        one.write_text(json.dumps(grasp_to_dict(g), indent=2))
        code, out, _ = run(["quality", str(one), "--task", "ball"], capsys)
        assert code == 0 and json.loads(out) == many[i]
    assert many[-1] == {"quality": 0.0, "force_closure": False, "facets": 2, "rank": 1}


def test_quality_lines_recognised_by_content_without_the_jsonl_suffix(tmp_path, capsys):
    path = _jsonl(tmp_path / "grasps.txt", _random_grasps(2, seed=1))
    assert is_grasp_lines(path)
    code, out, _ = run(["quality", path], capsys)
    assert code == 0 and len(out.splitlines()) == 2
    single = tmp_path / "single.json"
    single.write_text(json.dumps(grasp_to_dict(PAIR), indent=2))
    assert not is_grasp_lines(str(single)) and not is_grasp_lines("builtin:mug-5-hard")
    two = tmp_path / "two.json"  # a .json file is one document: two are an error, not lines
    two.write_text(Path(path).read_text())
    assert not is_grasp_lines(str(two))
    code, out, err = run(["quality", str(two)], capsys)
    assert code == 2 and out == "" and "two.json: invalid JSON: Extra data at line 2" in err


def test_quality_lines_with_object_take_its_centre_of_mass(tmp_path, capsys):
    from exgrasp.mesh.builtin import builtin_object

    grasps = _random_grasps(3, seed=2)
    path = _jsonl(tmp_path / "g.jsonl", grasps)
    com = builtin_object("mug").center_of_mass
    code, out, _ = run(["quality", path, "--task", "gravity", "--object", "builtin:mug"], capsys)
    assert code == 0
    task = gravity_task()
    for line, g in zip(out.splitlines(), grasps, strict=True):
        moved = Grasp(g.positions, g.normals, g.models, com, g.torque_scale)
        assert_allclose(json.loads(line)["quality"],
                        quality_lp(moved.extremes()[0], task.points), rtol=1e-6)


def test_quality_lines_of_planar_grasps(tmp_path, capsys):
    from exgrasp.formats.planar import planar_grasp_to_dict
    from exgrasp.planar.model import planar_example

    ex = planar_example("square-3-hard")
    rng = np.random.default_rng(4)
    grasps = [ex.with_contacts(ex.positions + rng.normal(scale=0.002, size=ex.positions.shape),
                               ex.normals) for _ in range(4)]
    path = tmp_path / "p.jsonl"
    path.write_text("".join(json.dumps(planar_grasp_to_dict(g)) + "\n" for g in grasps))
    code, out, err = run(["quality", str(path), "--task", "gravity"], capsys)
    assert code == 0, err
    for i, line in enumerate(out.splitlines()):
        one = tmp_path / f"p{i}.json"
        one.write_text(json.dumps(planar_grasp_to_dict(grasps[i]), indent=2))
        code, single, _ = run(["quality", str(one), "--task", "gravity"], capsys)
        assert code == 0 and json.loads(single) == json.loads(line)
        assert json.loads(line)["rank"] == 3


@pytest.mark.parametrize("case,needle", [
    ("json", "g.jsonl: line 2: invalid JSON"),
    ("field", "g.jsonl: line 3: contacts[0].normal: expected"),
    ("blank", "g.jsonl: line 2: blank line"),
    ("format", "g.jsonl: line 2: format: expected"),
    ("mixed", "g.jsonl: line 3: a planar (3-D wrench) grasp after 3-D ones"),
])
def test_quality_lines_bad_line_names_file_line_and_field(case, needle, tmp_path, capsys):
    from exgrasp.formats.planar import planar_grasp_to_dict
    from exgrasp.planar.model import planar_example

    good = json.dumps(grasp_to_dict(PAIR))
    broken = grasp_to_dict(PAIR)
    broken["contacts"][0]["normal"] = [0, 0, "up"]
    lines = {
        "json": [good, "{not json", good],
        "field": [good, good, json.dumps(broken)],
        "blank": [good, "", good],
        "format": [good, json.dumps({"format": "exgrasp.grasp/9"})],
        "mixed": [good, good, json.dumps(planar_grasp_to_dict(planar_example("square-3-hard")))],
    }[case]
    path = tmp_path / "g.jsonl"
    path.write_text("\n".join(lines) + "\n")
    code, out, err = run(["quality", str(path)], capsys)
    lines_err = err.strip().splitlines()
    assert code == 2 and len(lines_err) == 1 and lines_err[0].startswith("exgrasp: error: ")
    assert needle in lines_err[0], err
    assert "Traceback" not in err


def test_quality_lines_empty_file_is_an_error(tmp_path, capsys):
    path = tmp_path / "g.jsonl"
    path.write_text("")
    code, _, err = run(["quality", str(path)], capsys)
    assert code == 2 and "g.jsonl: no grasps" in err


def test_quality_lines_progress_bar_on_a_terminal_only(tmp_path, capsys, monkeypatch):
    path = _jsonl(tmp_path / "g.jsonl", _random_grasps(3, seed=5))
    code, plain, err = run(["quality", path], capsys)
    assert code == 0 and err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    code, out, err = run(["quality", path], capsys)
    assert code == 0 and out == plain  # the bar goes to stderr, the lines are unchanged
    assert "quality" in err and "|" in err
    code, out, err = run(["-q", "quality", path], capsys)
    assert code == 0 and out == plain and err == ""

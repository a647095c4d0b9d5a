"""``exgrasp simulate`` end to end, its files, and its bad input."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.cli import main
from exgrasp.errors import InputError

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _regions(tmp_path_factory, name, example, obj, task, extra=()):
    out = tmp_path_factory.mktemp(name)
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", example, "--object", obj, "--task", task, "--beta", "0.8",
              "--samples", "3000", "--out", str(out), *extra])
    assert exc.value.code == 0
    return out


@pytest.fixture(scope="module")
def octa_regions(tmp_path_factory):
    return _regions(tmp_path_factory, "octa", "builtin:octahedron-8-hard", "builtin:octahedron", "gravity")


@pytest.fixture(scope="module")
def octa_result(octa_regions, tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "simulate", str(octa_regions), "--count", "4", "--compare", "random", "--seed", "3",
              "--out", str(out)])
    assert exc.value.code == 0
    return out


def test_simulate_writes_the_documented_files(octa_result, octa_regions):
    data = json.loads((octa_result / "simulate.json").read_text())
    assert data["format"] == "exgrasp.simulate/1"
    assert (octa_result / "simulate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    regions = json.loads((octa_regions / "regions.json").read_text())
    assert_allclose(data["params"]["guaranteed_quality"], regions["guaranteed_quality"], rtol=0)
    assert data["params"]["mu"] == 0.5 and data["params"]["edges"] == 6
    assert data["params"]["count"] == 4 and data["params"]["seed"] == 3
    assert data["object"]["method"] == "convex" and data["object"]["pieces"] == 1
    for name in ("regions", "random"):
        s = data["summary"][name]
        grasps = [g for g in data["grasps"] if g["set"] == name]
        assert s["count"] == len(grasps) == 4
        assert s["held"] == sum(g["held"] for g in grasps)
        assert_allclose(s["hold_rate"], s["held"] / 4, rtol=0)
        for g in grasps:
            assert np.array(g["contacts"]).shape == (8, 6)
            assert len(g["directions"]) == 5
            assert g["held"] == all(d["held"] for d in g["directions"])
            for d in g["directions"]:
                assert len(d["wrench"]) == 6
                if d["status"] == "simulated":
                    assert d["translation"] is not None and d["penetration"] < 1e-3
                    assert d["total_force"] <= d["budget"] * (1 + 1e-9)


def test_region_grasps_reach_the_guarantee_and_hold(octa_result):
    from exgrasp.draw import grasp_quality
    from exgrasp.results import load_regions

    data = json.loads((octa_result / "simulate.json").read_text())
    rf = load_regions(data["regions_file"])
    for g in data["grasps"]:
        c = np.array(g["contacts"])
        # the recorded Q(C) is the LP's; the hull's (an independent implementation) agrees
        assert_allclose(g["quality"], grasp_quality(rf.example.with_contacts(c[:, :3], c[:, 3:]), rf.task),
                        rtol=1e-6)
        if g["set"] == "regions":
            assert g["guaranteed"] and g["held"], g
    assert data["summary"]["regions"]["guaranteed_fell"] == 0


def test_summary_line_is_printed(octa_regions, tmp_path, capsys):
    code, out, _ = run(["-q", "simulate", str(octa_regions / "regions.json"), "--count", "2",
                        "--out", str(tmp_path)], capsys)
    assert code == 0
    assert out.startswith("region grasps: ") and "held" in out and "random" not in out
    code, _, err = run(["simulate", str(octa_regions), "--count", "2", "--out", str(tmp_path)], capsys)
    assert code == 2 and "simulate.json already exists" in err


@pytest.mark.parametrize("args", [["--count", "0"], ["--count", "-3"], ["--seed", "-1"], ["--seed", "x"],
                                  ["--compare", "everything"]])
def test_bad_arguments_exit_2(octa_regions, tmp_path, capsys, args):
    code, _, err = run(["simulate", str(octa_regions), "--out", str(tmp_path), *args], capsys)
    assert code == 2
    assert err.startswith("exgrasp: error: ") and err.count("\n") == 1


def test_bad_arguments_from_python(octa_regions):
    from exgrasp.sim.run import simulate

    for kwargs, field in [({"count": 0}, "--count"), ({"seed": -1}, "--seed"), ({"count": True}, "--count"),
                          ({"compare": "x"}, "--compare")]:
        with pytest.raises(InputError, match=field):
            simulate(octa_regions, **kwargs)


def test_missing_extra_gives_the_hint(octa_regions, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    code, _, err = run(["simulate", str(octa_regions), "--out", str(tmp_path)], capsys)
    assert code == 2
    assert "pip install -e '.[sim]'" in err and err.count("\n") == 1
    import exgrasp
    import exgrasp.sim  # importable without MuJoCo

    assert exgrasp.sim.SIM_HINT == "pip install -e '.[sim]'"


def test_frictionless_example_is_simulated_frictionless(tmp_path_factory, capsys):
    reg = _regions(tmp_path_factory, "octa12", "builtin:octahedron-12-frictionless", "builtin:octahedron",
                   "gravity")
    out = tmp_path_factory.mktemp("sim12")
    code, _, _ = run(["-q", "simulate", str(reg), "--count", "2", "--out", str(out)], capsys)
    assert code == 0
    data = json.loads((out / "simulate.json").read_text())
    assert data["params"]["mu"] == 0.0 and data["params"]["edges"] == 1
    assert all(d["shrink"] == 0.0 for g in data["grasps"] for d in g["directions"])

"""Simulation runs (:mod:`exgrasp.sim.run`): ``simulate`` and ``exgrasp simulate`` end to end, bad input."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.errors import InputError

from .runs import regions_dir, run

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")


def test_region_grasps_reach_the_guarantee_and_hold(octa_result):
    from exgrasp.regions.draw import grasp_quality
    from exgrasp.regions.file import load_regions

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

    # parameter names, not CLI flags
    for kwargs, field in [({"count": 0}, "^count: "), ({"seed": -1}, "^seed: "),
                          ({"count": True}, "^count: "), ({"compare": "x"}, "^compare: ")]:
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
    reg = regions_dir(tmp_path_factory, "octa12", "builtin:octahedron-12-frictionless", "builtin:octahedron",
                   "gravity")
    out = tmp_path_factory.mktemp("sim12")
    code, _, _ = run(["-q", "simulate", str(reg), "--count", "2", "--out", str(out)], capsys)
    assert code == 0
    data = json.loads((out / "simulate.json").read_text())
    assert data["params"]["mu"] == 0.0 and data["params"]["edges"] == 1
    assert all(d["shrink"] == 0.0 for g in data["grasps"] for d in g["directions"])

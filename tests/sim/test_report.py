"""simulate.json and simulate.png (:mod:`exgrasp.sim.report`): documented fields, counts, summary line."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.tol import PHYSICS, TOL

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")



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


@pytest.fixture(scope="module")
def octa_python(octa_regions):
    """A small run through the Python API (2 grasps per set), not written anywhere yet."""
    from exgrasp.sim.run import simulate

    return simulate(octa_regions, count=2, seed=5, compare="random")


def test_result_to_dict_counts_agree_with_its_grasps(octa_python):
    """Every summary count recomputed from the grasp list, by the documented rules."""
    from exgrasp.sim.report import SIMULATE_FORMAT, result_to_dict

    data = result_to_dict(octa_python)
    assert data["format"] == SIMULATE_FORMAT == "exgrasp.simulate/1"
    gq = data["params"]["guaranteed_quality"]
    assert gq == octa_python.regions.guaranteed_quality
    assert data["params"]["count"] == 2 and data["params"]["seed"] == 5
    assert set(data["summary"]) == {"regions", "random"}
    for name, s in data["summary"].items():
        grasps = [g for g in data["grasps"] if g["set"] == name]
        assert len(grasps) == s["count"] == 2
        assert s["held"] == sum(g["held"] for g in grasps)
        assert s["held_loose"] == sum(g["held_loose"] for g in grasps)
        flags = [g["quality"] is not None and g["quality"] >= gq * (1 - TOL.verify) for g in grasps]
        assert [g["guaranteed"] for g in grasps] == flags
        assert s["guaranteed"] == sum(flags)
        fell = [g for g, f in zip(grasps, flags, strict=True) if f and not g["held"]]
        assert s["guaranteed_fell"] == len(fell)
        assert s["guaranteed_fell_fingers_fit"] == sum(g["finger_clearance"] >= -PHYSICS.finger_overlap
                                                       for g in fell)
        for g in grasps:
            assert (g["cause"] is None) == g["held"]
            assert g["cause"] in (None, "over budget", "infeasible", "moved",
                                  "moved; a finger does not fit", "moved; penetration over 1 mm")
    json.dumps(data, allow_nan=False)  # strict JSON: no NaN or infinity anywhere


def test_write_results_writes_the_json_atomically_and_the_picture_on_request(octa_python, tmp_path):
    from exgrasp.sim.report import result_to_dict, write_results

    old = os.umask(0o027)
    try:
        data = write_results(octa_python, tmp_path / "a", picture=False)
    finally:
        os.umask(old)
    assert sorted(os.listdir(tmp_path / "a")) == ["simulate.json"]
    assert stat.S_IMODE(os.stat(tmp_path / "a" / "simulate.json").st_mode) == 0o640
    on_disk = json.loads((tmp_path / "a" / "simulate.json").read_text())
    assert on_disk == json.loads(json.dumps(result_to_dict(octa_python))) == json.loads(json.dumps(data))
    write_results(octa_python, tmp_path / "b")
    assert (tmp_path / "b" / "simulate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_summary_line_known_text() -> None:
    from exgrasp.sim.report import summary_line

    data = {"summary": {"regions": {"held": 3, "count": 4, "hold_rate": 0.75, "hold_rate_loose": 1.0},
                        "random": {"held": 0, "count": 4, "hold_rate": 0.0, "hold_rate_loose": 0.25}}}
    assert summary_line(data) == ("region grasps: 3/4 held (75.0 %; 2 cm/15 deg: 100.0 %); "
                                  "random grasps: 0/4 held (0.0 %; 2 cm/15 deg: 25.0 %)")
    del data["summary"]["random"]
    assert summary_line(data) == "region grasps: 3/4 held (75.0 %; 2 cm/15 deg: 100.0 %)"

"""exgrasp.apps.simulate: paths, the run and the printed line, called directly."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

from exgrasp.apps.pipeline import run_regions
from exgrasp.apps.simulate import run_simulate, simulate_paths, simulate_summary
from exgrasp.errors import ExgraspError

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")


@pytest.fixture(scope="module")
def regions_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("simregions")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "gravity", "quality", 0.8,
                "sample", 1500, 0, str(out), render=False)
    return out


def test_a_directory_names_its_regions_json_and_the_output_goes_beside_it(regions_dir) -> None:
    src, out = simulate_paths(str(regions_dir))
    assert src == str(regions_dir / "regions.json")
    assert out == str(regions_dir.resolve())
    assert simulate_paths(src, "elsewhere") == (src, "elsewhere")


def test_without_mujoco_the_paths_name_the_extra(regions_dir, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    with pytest.raises(ExgraspError, match=r"pip install -e '\.\[sim\]'"):
        simulate_paths(str(regions_dir))


def test_run_writes_simulate_json_whose_counts_the_summary_line_reports(regions_dir,
                                                                         tmp_path: Path) -> None:
    src, _ = simulate_paths(str(regions_dir))
    done: list[int] = []
    data = run_simulate(src, str(tmp_path), count=2, seed=1, progress=done.append)
    on_disk = json.loads((tmp_path / "simulate.json").read_text())
    assert on_disk == json.loads(json.dumps(data))
    assert (tmp_path / "simulate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    s = data["summary"]["regions"]
    assert s["count"] == 2 and "random" not in data["summary"]
    assert len(data["grasps"]) == 2 and {g["set"] for g in data["grasps"]} == {"regions"}
    assert done and done[-1] == 2
    line = simulate_summary(data, str(tmp_path))
    assert line.startswith(f"region grasps: {s['held']}/2 held (")
    assert line.endswith(f"; wrote {os.path.join(str(tmp_path), 'simulate.json')}")

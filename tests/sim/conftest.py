"""Shared fixtures of the simulation tests: a regions file of the octahedron and one simulate
run on it, computed once per test process."""

from __future__ import annotations

import pytest

from exgrasp.cli import main

from .runs import regions_dir


@pytest.fixture(scope="session")
def octa_regions(tmp_path_factory):
    return regions_dir(tmp_path_factory, "octa", "builtin:octahedron-8-hard", "builtin:octahedron", "gravity")


@pytest.fixture(scope="session")
def octa_result(octa_regions, tmp_path_factory):
    pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")
    out = tmp_path_factory.mktemp("sim")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "simulate", str(octa_regions), "--count", "4", "--compare", "random", "--seed", "3",
              "--out", str(out)])
    assert exc.value.code == 0
    return out

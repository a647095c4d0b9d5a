"""exgrasp.apps.regions: which path ``exgrasp regions`` takes and the options each accepts."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from exgrasp.apps.regions import check_planar_options, is_planar_run, region_options
from exgrasp.errors import InputError
from exgrasp.formats.grasp import load_grasp
from exgrasp.formats.planar import planar_grasp_to_dict


def test_a_planar_example_or_an_outline_object_takes_the_planar_path(tmp_path: Path) -> None:
    assert is_planar_run("builtin:disk-3-frictionless", "builtin:disk")
    assert is_planar_run("builtin:octahedron-8-hard", "builtin:square")  # the outline decides
    assert not is_planar_run("builtin:octahedron-8-hard", "builtin:octahedron")
    f = tmp_path / "p.json"
    f.write_text(json.dumps(planar_grasp_to_dict(load_grasp("builtin:disk-3-frictionless"))))
    assert is_planar_run(str(f), "builtin:octahedron")


def test_planar_runs_refuse_3d_options_naming_them() -> None:
    check_planar_options("sample", "area")  # the defaults are fine
    with pytest.raises(InputError, match="^--connected: only for 3-D examples and objects"):
        check_planar_options("sample", "area", connected=True)
    with pytest.raises(InputError, match="^--method project: planar regions are computed by "
                                         "sampling the outline only$"):
        check_planar_options("project", "area")
    with pytest.raises(InputError, match="^--at vertices: planar candidates are evenly spaced"):
        check_planar_options("sample", "vertices")


def test_method_options_go_to_the_method_that_has_them() -> None:
    assert region_options("sample", 12, "hull") == {}
    assert region_options("project", 12, "hull") == {"wrench_samples": 12, "construction": "hull"}
    assert region_options("sample", connected=True) == {"connected": True}
    assert region_options("sample", connected=True, radius=0.01) == {"connected": True,
                                                                      "radius": 0.01}
    assert region_options("sample", radius=0.01) == {}  # a radius only matters when connected


@pytest.mark.parametrize("radius", [0.0, -1.0, math.inf, math.nan])
def test_a_radius_must_be_finite_and_positive(radius: float) -> None:
    with pytest.raises(InputError, match=r"^--radius: expected a finite number > 0 \(m\), got "):
        region_options("sample", connected=True, radius=radius)

"""Fixtures shared by the format tests: one small regions run from files."""

from __future__ import annotations

import json

import pytest

from exgrasp.mesh.builtin import builtin_object

from ..helpers import grasp_doc


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):  # noqa: ANN001
    """One small regions run from files (so that input hashes exist); shared, read only."""
    from exgrasp.cli import main

    d = tmp_path_factory.mktemp("run")
    (d / "example.json").write_text(json.dumps(grasp_doc()))
    (d / "task.json").write_text(json.dumps({"type": "gravity", "cone_deg": 15}))
    builtin_object("octahedron").to_trimesh().export(d / "octa.stl")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", str(d / "example.json"), "--object", str(d / "octa.stl"),
              "--task", str(d / "task.json"), "--samples", "500", "--seed", "7", "--goal",
              "closure", "--epsilon", "1e-3", "--out", str(d / "out")])
    assert exc.value.code == 0
    return d

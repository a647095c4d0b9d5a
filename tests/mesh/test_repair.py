"""exgrasp.mesh.repair: welding, orientation, cavities and bodies, directly and through loading."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exgrasp.mesh.builtin import builtin_object

from ..helpers import run_cli


def _mesh_case(tmp_path: Path, case: str) -> Path:
    box = builtin_object("box").to_trimesh()
    if case == "inverted":
        box.faces = box.faces[:, ::-1]
        path = tmp_path / "inverted.ply"
        box.export(path)
    elif case == "open":
        box.faces = box.faces[2:]
        path = tmp_path / "open.stl"
        box.export(path)
    elif case == "two-bodies":
        import trimesh

        other = builtin_object("box").translated([0.3, 0, 0]).to_trimesh()
        path = tmp_path / "two.obj"
        trimesh.util.concatenate([box, other]).export(path)
    elif case == "textured":
        path = tmp_path / "textured.obj"
        lines = ["mtllib missing.mtl", "usemtl wood"]
        lines += [f"v {x} {y} {z}" for x, y, z in box.vertices]
        lines += ["vt 0 0", "vt 1 0", "vt 0 1"]
        lines += [f"f {a + 1}/1 {b + 1}/2 {c + 1}/3" for a, b, c in box.faces]
        path.write_text("\n".join(lines) + "\n")
    else:
        raise AssertionError(case)
    return path


@pytest.mark.parametrize(("case", "warning"), [
    ("inverted", "re-wound them outward"),
    ("open", "not watertight; using the area-weighted surface centroid"),
    ("two-bodies", "2 separate bodies; keeping all of them"),
    ("textured", None),
])
def test_repairable_meshes_through_the_cli(case, warning, tmp_path, capsys):
    path = _mesh_case(tmp_path, case)
    code, out, err = run_cli(["regions", "builtin:octahedron-8-hard", "--object", str(path),
                          "--samples", "300", "--out", str(tmp_path / "out")], capsys)
    assert code == 0, err
    assert json.loads(out)["out"] == str(tmp_path / "out" / "regions.json")
    warned = [line for line in err.splitlines() if line.startswith("exgrasp: warning: ")]
    if warning is None:  # nothing repaired (the family's regions may be empty on a box)
        assert all("is empty on" in line for line in warned), err
    else:
        assert any(warning in line and str(path) in line for line in warned), err
    assert "Traceback" not in err

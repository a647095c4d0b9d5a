"""exgrasp.mesh.load: reading mesh files, size limits, errors that name the file."""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

import exgrasp.mesh.load as mesh_load
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.load import load_object

from ..helpers import run_cli


def _binary_stl_header(path: Path, triangles: int) -> None:
    with open(path, "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", triangles))
        fh.truncate(84 + 50 * triangles)  # sparse: nothing of it is read


def test_huge_meshes_are_refused_from_the_header(tmp_path):
    stl = tmp_path / "big.stl"
    _binary_stl_header(stl, 3_000_000)
    with pytest.raises(InputError) as info:
        load_object(str(stl))
    assert str(info.value).startswith(f"{stl}: mesh has 3000000 triangles, over the limit of "
                                      f"{mesh_load.MAX_FACES}")
    ply = tmp_path / "big.ply"
    ply.write_text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 2500000\n"
                   "property list uchar int vertex_indices\nend_header\n")
    with pytest.raises(InputError, match="2500000 triangles, over the limit"):
        load_object(str(ply))
    off = tmp_path / "big.off"
    off.write_text("OFF\n3 2100000 0\n0 0 0\n")
    with pytest.raises(InputError, match="2100000 triangles, over the limit"):
        load_object(str(off))


def test_face_limit_after_parsing(tmp_path, monkeypatch):
    path = tmp_path / "sphere.obj"
    builtin_object("sphere").to_trimesh().export(path)
    monkeypatch.setattr(mesh_load, "MAX_FACES", 1000)
    with pytest.raises(InputError, match="1280 triangles, over the limit of 1000"):
        load_object(str(path))


@pytest.mark.parametrize(("content", "name", "message"), [
    (None, "missing.stl", "no such mesh file"),
    ("v 0 0 0\n", "mesh.xyz123", "unknown file type"),
    ("", "empty.obj", "the file is empty"),
    ("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "nan.obj", "not finite"),
    ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "line.obj", "all 1 triangles have zero area"),
    ("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "cut.stl", "mesh is empty"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n", "short.off", "cannot read mesh"),
])
def test_bad_meshes_exit_2_through_the_cli(content, name, message, tmp_path, capsys):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    code, out, err = run_cli(["regions", "builtin:octahedron-8-hard", "--object", str(path),
                          "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"exgrasp: error: {path}: ") and err.count("\n") == 1
    assert message in err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_million_face_mesh_loads_within_the_bound(tmp_path):
    """1,310,720 triangles (icosphere, 8 subdivisions) load; make test-long only (10-20 s)."""
    import resource

    import trimesh

    path = tmp_path / "big.ply"
    trimesh.creation.icosphere(subdivisions=8, radius=0.05).export(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_object(str(path))
    assert len(mesh.faces) == 1_310_720 and mesh.watertight
    assert_allclose(mesh.center_of_mass, 0.0, atol=1e-9)
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert peak_kib * 1024 < 1100 * mesh_load.MAX_FACES + 2**30  # the documented 1.1 kB a triangle

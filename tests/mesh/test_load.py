"""exgrasp.mesh.load: reading mesh files, size limits, errors that name the file."""

from __future__ import annotations

import dataclasses
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh import load as mesh_load
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.load import load_object
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.tol import LIMITS

from ..helpers import SHARED, run_cli, snapped_builtin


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
                                      f"{LIMITS.faces}")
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
    monkeypatch.setattr(mesh_load, "LIMITS", dataclasses.replace(LIMITS, faces=1000))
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
    assert peak_kib * 1024 < 1100 * LIMITS.faces + 2**30  # the documented 1.1 kB a triangle


MESH_DIR = SHARED / "meshes"


needs_meshes = pytest.mark.skipif(
    not MESH_DIR.is_dir(), reason=f"shared test meshes not found at {MESH_DIR}"
)


def _load_quietly(path) -> ObjectMesh:
    """Load, failing on any ExgraspWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExgraspWarning)
        return load_object(path)


def _trimesh_surface_centroid(tm: trimesh.Trimesh) -> np.ndarray:
    return (tm.area_faces[:, None] * tm.triangles_center).sum(axis=0) / tm.area


@needs_meshes
def test_load_bunny_watertight_volume_centroid():
    path = MESH_DIR / "bunny.obj"
    mesh = _load_quietly(str(path))
    assert mesh.source == str(path)
    assert mesh.watertight
    ref = trimesh.load(path, force="mesh")
    assert ref.is_watertight
    np.testing.assert_allclose(mesh.center_of_mass, ref.center_mass, atol=1e-12)
    np.testing.assert_allclose(mesh.area, ref.area, rtol=1e-12)
    tm = mesh.to_trimesh()
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0.0


@needs_meshes
def test_load_mug_not_watertight_surface_centroid():
    path = MESH_DIR / "mug.obj"
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        mesh = load_object(str(path))
    assert all(issubclass(w.category, ExgraspWarning) for w in record)
    assert any(
        str(w.message) == f"{path}: mesh is not watertight; using the area-weighted "
        "surface centroid as center of mass"
        for w in record
    )
    assert not mesh.watertight
    ref = trimesh.load(path, force="mesh")
    np.testing.assert_allclose(mesh.center_of_mass, _trimesh_surface_centroid(ref), atol=1e-12)
    np.testing.assert_allclose(mesh.area, ref.area, rtol=1e-12)
    # the handle and the cup are separate bodies in this file: both kept, with a warning
    assert any("separate bodies" in str(w.message) for w in record)
    assert len(mesh.faces) == len(ref.faces)


@pytest.mark.parametrize("ext", ["stl", "ply", "off", "glb", "obj"])
def test_round_trip_formats(tmp_path, ext):
    src = snapped_builtin("mug")
    path = tmp_path / f"mug.{ext}"
    kwargs = {"digits": 17} if ext in ("off", "obj") else {}
    src.export(path, **kwargs)
    mesh = _load_quietly(str(path))
    assert mesh.watertight  # STL is a triangle soup: welding must rejoin it
    assert len(mesh.faces) == len(src.faces) and len(mesh.vertices) == len(src.vertices)
    np.testing.assert_allclose(mesh.area, src.area, rtol=1e-9)
    np.testing.assert_allclose(mesh.center_of_mass, src.center_mass, atol=1e-12)
    assert mesh.to_trimesh().volume > 0.0


def test_load_accepts_path_objects_and_uppercase_extension(tmp_path):
    path = tmp_path / "BOX.STL"
    builtin_object("box").to_trimesh().export(path, file_type="stl")
    mesh = load_object(path)
    assert mesh.source == str(path) and len(mesh.faces) == 12


def test_textured_obj_with_missing_image_loads(tmp_path):
    box = builtin_object("box")
    (tmp_path / "tex.mtl").write_text("newmtl skin\nKa 1 1 1\nKd 1 1 1\nmap_Kd missing.png\n")
    lines = ["mtllib tex.mtl", "usemtl skin"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in box.vertices]
    lines += ["vt 0 0", "vt 1 0", "vt 0 1", "vt 1 1"]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in box.face_normals]
    lines += [
        f"f {a + 1}/{k % 4 + 1}/{k + 1} {b + 1}/{(k + 1) % 4 + 1}/{k + 1} "
        f"{c + 1}/{(k + 2) % 4 + 1}/{k + 1}"
        for k, (a, b, c) in enumerate(box.faces)
    ]
    path = tmp_path / "tex.obj"
    path.write_text("\n".join(lines) + "\n")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        mesh = load_object(str(path))
    assert all(issubclass(w.category, (ExgraspWarning, UserWarning)) for w in record)
    assert mesh.watertight and len(mesh.faces) == 12 and len(mesh.vertices) == 8
    np.testing.assert_allclose(mesh.area, box.area, rtol=1e-12)
    np.testing.assert_allclose(mesh.center_of_mass, 0.0, atol=1e-12)


def _write_error_case(tmp_path: Path, case: str) -> Path:
    if case == "missing":
        return tmp_path / "missing.stl"
    if case == "garbage_stl":
        path = tmp_path / "garbage.stl"
        path.write_bytes(np.random.default_rng(0).bytes(1000))
    elif case == "empty":
        path = tmp_path / "empty.obj"
        path.write_bytes(b"")
    elif case == "nan":
        path = tmp_path / "nan.obj"
        path.write_text(
            "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
        )
    elif case == "inf":
        path = tmp_path / "inf.off"
        path.write_text(
            "OFF\n4 4 0\n0 0 0\n1 0 0\n0 inf 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
        )
    elif case == "unknown_ext":
        path = tmp_path / "mesh.xyz123"
        path.write_text("v 0 0 0\n")
    elif case == "no_triangles":
        path = tmp_path / "points.obj"
        path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    elif case == "all_degenerate":
        path = tmp_path / "line.obj"
        path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    elif case == "directory":
        path = tmp_path / "folder.stl"
        path.mkdir()
    else:  # pragma: no cover
        raise AssertionError(case)
    return path


@pytest.mark.parametrize(
    ("case", "pattern"),
    [
        ("missing", "no such mesh file"),
        ("garbage_stl", "cannot read mesh: not a valid STL"),
        ("empty", "empty"),
        ("nan", "not finite"),
        ("inf", "not finite"),
        ("unknown_ext", "cannot read mesh: unknown file type"),
        ("no_triangles", "empty"),
        ("all_degenerate", "empty"),
        ("directory", "not a regular file"),
    ],
)
def test_load_errors_name_the_file(tmp_path, case, pattern):
    path = _write_error_case(tmp_path, case)
    with pytest.raises(InputError) as info:
        load_object(str(path))
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert pattern in message
    assert "\n" not in message


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "off", "glb", "gltf"])
@pytest.mark.parametrize("content", ["random", "text"])
def test_unparseable_files_raise_input_error(tmp_path, ext, content):
    path = tmp_path / f"bad.{ext}"
    if content == "random":
        path.write_bytes(np.random.default_rng(1).bytes(3000))
    else:
        path.write_text("solid\n{ this is [ not a mesh \n f 1 2 3\n 3 0 1 2\n")
    with pytest.raises(InputError) as info:
        load_object(str(path))
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_file_size_limit(tmp_path, monkeypatch):
    assert LIMITS.mesh_bytes == 512 * 2**20
    path = tmp_path / "big.stl"
    builtin_object("box").to_trimesh().export(path)
    monkeypatch.setattr(mesh_load, "LIMITS", dataclasses.replace(LIMITS, mesh_bytes=100))
    with pytest.raises(InputError, match="limit") as info:
        load_object(str(path))
    assert str(path) in str(info.value)


def test_load_object_rejects_non_paths():
    with pytest.raises(InputError):
        load_object(42)  # type: ignore[arg-type]

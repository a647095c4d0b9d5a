"""Tests of exgrasp.mesh.objects: built-in meshes, loading and repair, surface sampling."""

from __future__ import annotations

import dataclasses
import math
import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy import stats

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh import load as mesh_load
from exgrasp.mesh.builtin import BUILTIN_OBJECTS, builtin_object
from exgrasp.mesh.load import load_object
from exgrasp.mesh.objects import ObjectMesh, sample_surface, vertex_candidates

from ..helpers import SHARED

MESH_DIR = SHARED / "meshes"
needs_meshes = pytest.mark.skipif(
    not MESH_DIR.is_dir(), reason=f"shared test meshes not found at {MESH_DIR}"
)

NAMES = list(BUILTIN_OBJECTS)


def _load_quietly(path) -> ObjectMesh:
    """Load, failing on any ExgraspWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExgraspWarning)
        return load_object(path)


def _trimesh_surface_centroid(tm: trimesh.Trimesh) -> np.ndarray:
    return (tm.area_faces[:, None] * tm.triangles_center).sum(axis=0) / tm.area


# --------------------------------------------------------------------------------------
# Built-in objects
# --------------------------------------------------------------------------------------


def test_builtin_catalogue():
    assert set(BUILTIN_OBJECTS) == {
        "octahedron",
        "box",
        "cylinder",
        "sphere",
        "bowl",
        "mug",
        "basket",
    }
    for description in BUILTIN_OBJECTS.values():
        assert isinstance(description, str) and description and "\n" not in description


@pytest.mark.parametrize("name", NAMES)
def test_builtin_is_watertight_outward_and_centred(name):
    mesh = builtin_object(name)
    assert mesh.source == f"builtin:{name}"
    assert mesh.watertight is True
    tm = mesh.to_trimesh()
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.body_count == 1
    assert tm.volume > 0.0  # outward normals: positive signed volume
    # stored center of mass is exactly zero; recomputed one is zero to atol 1e-12 m
    assert np.array_equal(mesh.center_of_mass, np.zeros(3))
    np.testing.assert_allclose(tm.center_mass, 0.0, atol=1e-12)
    # arrays: dtypes, read-only, unit normals (atol 1e-12)
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    for arr in (
        mesh.vertices,
        mesh.faces,
        mesh.center_of_mass,
        mesh.face_normals,
        mesh.face_areas,
        mesh.vertex_normals,
    ):
        assert not arr.flags.writeable
    np.testing.assert_allclose(np.linalg.norm(mesh.face_normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mesh.vertex_normals, axis=1), 1.0, atol=1e-12)
    assert np.all(mesh.face_areas > 0.0)
    # face normals agree with trimesh's (atol 1e-12)
    np.testing.assert_allclose(mesh.face_normals, tm.face_normals, atol=1e-12)
    np.testing.assert_allclose(mesh.area, tm.area, rtol=1e-12)


def test_builtin_face_counts():
    assert len(builtin_object("octahedron").faces) == 8
    assert len(builtin_object("box").faces) == 12
    assert len(builtin_object("cylinder").faces) == 2 * 48 * 2
    assert len(builtin_object("sphere").faces) == 1280
    assert 780 <= len(builtin_object("bowl").faces) <= 860
    for name in NAMES:  # small enough that sampling is instant
        assert len(builtin_object(name).faces) <= 2000


@pytest.mark.parametrize("name", ["octahedron", "box", "cylinder", "sphere"])
def test_convex_builtins_point_away_from_center(name):
    mesh = builtin_object(name)
    centers = mesh.vertices[mesh.faces].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, centers) > 0.0)


def test_builtin_areas_and_volumes_analytic():
    # exact polyhedra: rtol 1e-12
    octa = builtin_object("octahedron")
    np.testing.assert_allclose(
        octa.area, 8 * math.sqrt(3) / 4 * (0.1 * math.sqrt(2)) ** 2, rtol=1e-12
    )
    np.testing.assert_allclose(octa.to_trimesh().volume, 4 / 3 * 0.1**3, rtol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(octa.vertices), axis=None)[-6:], 0.1, rtol=1e-12)
    box = builtin_object("box")
    np.testing.assert_allclose(box.area, 2 * (0.1 * 0.08 + 0.1 * 0.06 + 0.08 * 0.06), rtol=1e-12)
    np.testing.assert_allclose(box.bounds, [[-0.05, -0.04, -0.03], [0.05, 0.04, 0.03]], atol=1e-12)
    # cylinder: a 48-gon prism exactly (rtol 1e-12)
    r, h, n = 0.04, 0.12, 48
    cyl_area = (
        2 * (n / 2 * r**2 * math.sin(2 * math.pi / n)) + n * 2 * r * math.sin(math.pi / n) * h
    )
    np.testing.assert_allclose(builtin_object("cylinder").area, cyl_area, rtol=1e-12)
    # icosphere: inscribed polyhedron, area within 1 % below 4 pi r^2
    sphere = builtin_object("sphere")
    np.testing.assert_allclose(sphere.area, 4 * math.pi * 0.05**2, rtol=1e-2)
    assert sphere.area < 4 * math.pi * 0.05**2
    np.testing.assert_allclose(np.linalg.norm(sphere.vertices, axis=1), 0.05, rtol=1e-12)
    # basket: exact (rtol 1e-12)
    X, Y, Z, t = 0.30, 0.20, 0.15, 0.008
    xi, yi = X - 2 * t, Y - 2 * t
    basket_area = X * Y + 2 * (X + Y) * Z + (X * Y - xi * yi) + 2 * (xi + yi) * (Z - t) + xi * yi
    basket = builtin_object("basket")
    np.testing.assert_allclose(basket.area, basket_area, rtol=1e-12)
    np.testing.assert_allclose(
        basket.to_trimesh().volume, X * Y * Z - xi * yi * (Z - t), rtol=1e-12
    )
    np.testing.assert_allclose(np.ptp(basket.vertices, axis=0), [X, Y, Z], atol=1e-12)


def test_bowl_shape_and_rounded_rim():
    bowl = builtin_object("bowl")
    # outer radius 0.1 (atol 1e-12 m); height: hemisphere + half the wall (lip)
    np.testing.assert_allclose(bowl.bounds[:, :2], [[-0.1, -0.1], [0.1, 0.1]], atol=1e-12)
    np.testing.assert_allclose(np.ptp(bowl.vertices[:, 2]), 0.1 + 0.003, atol=1e-12)
    # the rim is rounded: near the top, face normals sweep from outward-horizontal over
    # up to inward-horizontal, with no gap wider than 35 degrees
    top = bowl.vertices[:, 2].max()
    centers = bowl.vertices[bowl.faces].mean(axis=1)
    near = centers[:, 2] > top - 0.01
    n = bowl.face_normals[near]
    radial = np.einsum("ij,ij->i", n[:, :2], centers[near, :2]) / np.linalg.norm(
        centers[near, :2], axis=1
    )
    elevation = np.degrees(np.arctan2(n[:, 2], radial))
    levels = np.unique(np.round(elevation, 6))
    assert levels.min() < 20.0 and levels.max() > 160.0
    assert np.all(np.diff(levels[(levels > -1) & (levels < 181)]) < 35.0)
    assert np.any(np.abs(elevation - 90.0) < 16.0)  # a normal close to straight up


def test_mug_shape_and_handle():
    mug = builtin_object("mug")
    ext = np.ptp(mug.vertices, axis=0)
    np.testing.assert_allclose(ext[2], 0.1, atol=1e-12)  # height (atol 1e-12 m)
    assert 0.079 < ext[1] <= 0.08 + 1e-12  # cup diameter across y
    assert ext[0] > 0.08 + 0.015  # the handle sticks out on one side
    # that side is +x: the handle's tube vertices are the largest x
    assert mug.vertices[:, 0].max() > -mug.vertices[:, 0].min() + 0.015
    # the flat strip facing +x on the outer wall, with the two holes where the handle
    # joins: its area is the strip minus two 16-gons of radius 0.006 (rtol 1e-9)
    phi = math.radians(15.0)
    strip_w = 2 * 0.04 * math.sin(phi)
    hole = 0.5 * 16 * 0.006**2 * math.sin(2 * math.pi / 16)
    centers = mug.vertices[mug.faces].mean(axis=1)
    plus_x = (np.abs(mug.face_normals[:, 0] - 1.0) < 1e-12) & (centers[:, 0] > 0.0)
    outer_wall = plus_x & (centers[:, 0] < mug.vertices[:, 0].max() - 0.01)
    expected = strip_w * (0.1 - 0.0025) - 2 * hole
    np.testing.assert_allclose(mug.face_areas[outer_wall].sum(), expected, rtol=1e-9)


def test_builtin_errors_and_aliases():
    with pytest.raises(InputError, match=r"builtin:foo: unknown object; known: .*box.*bowl"):
        builtin_object("foo")
    with pytest.raises(InputError, match="builtin:foo"):
        load_object("builtin:foo")
    assert builtin_object("builtin:box") is builtin_object("box")
    assert load_object("builtin:mug") is builtin_object("mug")


# --------------------------------------------------------------------------------------
# The dataclass
# --------------------------------------------------------------------------------------


def test_objectmesh_is_immutable():
    mesh = builtin_object("box")
    with pytest.raises(dataclasses.FrozenInstanceError):
        mesh.source = "x"  # type: ignore[misc]
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        mesh.faces[0, 0] = 1
    assert "builtin:box" in repr(mesh) and "faces=12" in repr(mesh)


def test_translated_moves_vertices_and_com_keeps_area():
    mesh = builtin_object("mug")
    offset = np.array([0.3, -0.2, 0.1])
    moved = mesh.translated(offset)
    np.testing.assert_allclose(moved.vertices, mesh.vertices + offset, atol=1e-15)
    np.testing.assert_allclose(moved.center_of_mass, offset, atol=1e-15)
    np.testing.assert_allclose(moved.area, mesh.area, rtol=1e-12)
    np.testing.assert_allclose(moved.face_normals, mesh.face_normals, atol=1e-12)
    assert np.array_equal(moved.faces, mesh.faces)
    assert moved.source == mesh.source and moved.watertight
    assert not moved.vertices.flags.writeable
    # recomputed volume centroid follows (atol 1e-12 m)
    np.testing.assert_allclose(moved.to_trimesh().center_mass, offset, atol=1e-12)
    with pytest.raises(InputError):
        mesh.translated([1.0, 2.0])
    with pytest.raises(InputError):
        mesh.translated([np.nan, 0.0, 0.0])


def test_objectmesh_pickle_and_trimesh_copy():
    mesh = builtin_object("bowl")
    back = pickle.loads(pickle.dumps(mesh))
    assert np.array_equal(back.vertices, mesh.vertices)
    assert np.array_equal(back.faces, mesh.faces)
    assert back.source == mesh.source and back.watertight == mesh.watertight
    assert not back.vertices.flags.writeable and not back.face_normals.flags.writeable
    tm = mesh.to_trimesh()
    tm.vertices[0] = [9.0, 9.0, 9.0]
    assert not np.allclose(mesh.vertices[0], 9.0)


def test_objectmesh_validates():
    v = np.eye(3)
    ObjectMesh(v, [[0, 1, 2]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="vertices"):
        ObjectMesh(np.zeros((3, 2)), [[0, 1, 2]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="faces"):
        ObjectMesh(v, [[0, 1, 3]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="faces"):
        ObjectMesh(v, [[0.0, 1.0, 2.0]], "t", [0, 0, 0], False)
    with pytest.raises(InputError, match="center_of_mass"):
        ObjectMesh(v, [[0, 1, 2]], "t", [0, 0], False)
    with pytest.raises(InputError, match="vertices"):
        ObjectMesh(np.full((3, 3), np.inf), [[0, 1, 2]], "t", [0, 0, 0], False)


def test_vertex_candidates():
    sphere = builtin_object("sphere")
    pos, nrm = vertex_candidates(sphere)
    assert pos.shape == nrm.shape == (len(sphere.vertices), 3)
    assert np.array_equal(pos, sphere.vertices)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    # on an icosphere the area-weighted vertex normal is radial to within 1 degree
    radial = pos / np.linalg.norm(pos, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", nrm, radial) > math.cos(math.radians(1.0)))
    octa = builtin_object("octahedron")
    _, n_oct = vertex_candidates(octa)
    # at the octahedron's vertices the normal is the axis direction (atol 1e-12)
    np.testing.assert_allclose(n_oct, octa.vertices / 0.1, atol=1e-12)


# --------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------


def test_sample_surface_is_deterministic():
    mesh = builtin_object("mug")
    a = sample_surface(mesh, 1000, seed=3)
    b = sample_surface(mesh, 1000, seed=3)
    c = sample_surface(mesh, 1000, seed=4)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    assert np.array_equal(sample_surface(mesh, 10)[0], sample_surface(mesh, 10, seed=0)[0])
    pos, nrm, face = sample_surface(mesh, 5, seed=None)
    assert pos.shape == nrm.shape == (5, 3) and face.shape == (5,)


@pytest.mark.parametrize("name", ["mug", "bowl", "basket"])
def test_samples_lie_on_their_faces(name):
    mesh = builtin_object(name)
    pos, nrm, face = sample_surface(mesh, 20_000, seed=1)
    assert pos.dtype == np.float64 and nrm.dtype == np.float64 and face.dtype == np.int64
    assert face.min() >= 0 and face.max() < len(mesh.faces)
    # barycentric check: p = a + u (b - a) + v (c - a), u, v >= 0, u + v <= 1;
    # residual of the fit within atol 1e-12 m, coordinates within 1e-9
    tri = mesh.vertices[mesh.faces[face]]
    a = tri[:, 0]
    basis = np.stack([tri[:, 1] - a, tri[:, 2] - a], axis=2)  # (S, 3, 2)
    gram = np.einsum("sik,sil->skl", basis, basis)
    rhs = np.einsum("sik,si->sk", basis, pos - a)
    coords = np.linalg.solve(gram, rhs[..., None])[..., 0]
    recon = a + np.einsum("sik,sk->si", basis, coords)
    np.testing.assert_allclose(recon, pos, rtol=0, atol=1e-12)
    assert np.all(coords >= -1e-9) and np.all(coords.sum(axis=1) <= 1 + 1e-9)
    # normals: unit (atol 1e-12) and exactly the sampled face's normal
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    assert np.array_equal(nrm, mesh.face_normals[face])


def test_samples_on_surface_by_trimesh_proximity():
    mesh = builtin_object("bowl")
    pos, _, _ = sample_surface(mesh, 500, seed=2)
    _, dist, _ = trimesh.proximity.closest_point(mesh.to_trimesh(), pos)
    assert np.all(dist < 1e-12)  # metres


@pytest.mark.parametrize("name", ["box", "basket"])
def test_sampling_is_area_uniform_across_faces(name):
    # faces of very different areas; chi-square goodness of fit of per-face counts.
    # Statistical tolerance: rejecting at p < 1e-4 (a false alarm 1 time in 10^4; the
    # seed is fixed, so the test is deterministic)
    mesh = builtin_object(name)
    count = 200_000
    _, _, face = sample_surface(mesh, count, seed=11)
    observed = np.bincount(face, minlength=len(mesh.faces))
    expected = count * mesh.face_areas / mesh.area
    assert stats.chisquare(observed, expected).pvalue > 1e-4


def test_sampling_is_uniform_within_a_face():
    # one triangle split into its 4 midpoint sub-triangles of equal area: counts must be
    # equal (chi-square, p > 1e-4), and the mean point is the centroid (5 sigma)
    mesh = ObjectMesh(
        np.array([[0, 0, 0], [1, 0, 0], [0.3, 2, 0]], float), [[0, 1, 2]], "tri", [0, 0, 0], False
    )
    count = 100_000
    pos, nrm, _ = sample_surface(mesh, count, seed=5)
    np.testing.assert_allclose(nrm, [[0, 0, 1]] * count, atol=1e-12)
    a, b, c = mesh.vertices
    m = np.linalg.solve(np.stack([b - a, c - a], axis=1)[:2], (pos - a)[:, :2].T).T
    u, v = m[:, 0], m[:, 1]
    region = np.where(u > 0.5, 1, np.where(v > 0.5, 2, np.where(u + v < 0.5, 0, 3)))
    assert stats.chisquare(np.bincount(region, minlength=4)).pvalue > 1e-4
    sigma = pos[:, :2].std(axis=0) / math.sqrt(count)
    assert np.all(np.abs(pos[:, :2].mean(axis=0) - mesh.vertices[:, :2].mean(axis=0)) < 5 * sigma)


def test_sample_surface_arguments():
    mesh = builtin_object("box")
    pos, nrm, face = sample_surface(mesh, 0)
    assert pos.shape == (0, 3) and nrm.shape == (0, 3) and face.shape == (0,)
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(InputError):
            sample_surface(mesh, bad)  # type: ignore[arg-type]


def test_sample_surface_million_shape():
    # speed is measured in benchmarks/, never asserted here
    pos, nrm, face = sample_surface(builtin_object("mug"), 1_000_000, seed=0)
    assert pos.shape == (1_000_000, 3) and nrm.shape == (1_000_000, 3)
    assert face.shape == (1_000_000,)


# --------------------------------------------------------------------------------------
# Loading files
# --------------------------------------------------------------------------------------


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


def _snap(vertices) -> np.ndarray:
    return np.round(np.asarray(vertices) * 2**16) / 2**16


def _snapped_builtin(name: str) -> trimesh.Trimesh:
    """A built-in with vertices on a 2^-16 m grid: exact in float32 and in 17 decimals,
    so that every format stores it without rounding (STL and glTF hold float32)."""
    mesh = builtin_object(name)
    return trimesh.Trimesh(_snap(mesh.vertices), mesh.faces, process=False)


@pytest.mark.parametrize("ext", ["stl", "ply", "off", "glb", "obj"])
def test_round_trip_formats(tmp_path, ext):
    src = _snapped_builtin("mug")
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


@pytest.mark.parametrize("name", ["mug", "bowl"])
def test_inverted_mesh_is_fixed_with_warning(tmp_path, name):
    src = _snapped_builtin(name)
    inverted = trimesh.Trimesh(src.vertices, np.asarray(src.faces)[:, ::-1], process=False)
    assert inverted.volume < 0.0
    path = tmp_path / f"inverted_{name}.ply"
    inverted.export(path)
    with pytest.warns(ExgraspWarning, match="inverted") as record:
        mesh = load_object(str(path))
    assert any(str(path) in str(w.message) for w in record)
    assert mesh.watertight
    assert mesh.to_trimesh().volume > 0.0
    # vertex and face order are kept, so the normals match face by face (atol 1e-12)
    np.testing.assert_allclose(mesh.face_normals, src.face_normals, atol=1e-12)


def test_partly_flipped_faces_are_made_consistent(tmp_path):
    src = _snapped_builtin("sphere")
    faces = np.array(src.faces)
    faces[::7] = faces[::7, ::-1]
    path = tmp_path / "messy.ply"
    trimesh.Trimesh(src.vertices, faces, process=False).export(path)
    with pytest.warns(ExgraspWarning, match="inconsistent"):
        mesh = load_object(str(path))
    assert mesh.watertight
    np.testing.assert_allclose(mesh.face_normals, src.face_normals, atol=1e-12)


def test_several_bodies_kept_with_warning(tmp_path):
    a = builtin_object("box").to_trimesh()
    b = builtin_object("box").translated([0.3, 0.0, 0.0]).to_trimesh()
    path = tmp_path / "two.glb"
    trimesh.Scene([a, b]).export(path)
    with pytest.warns(ExgraspWarning, match="2 separate bodies"):
        mesh = load_object(str(path))
    assert mesh.watertight and len(mesh.faces) == 24
    # volume-weighted centroid of two equal boxes: the midpoint (atol 1e-6 m: glTF
    # stores float32)
    np.testing.assert_allclose(mesh.center_of_mass, [0.15, 0.0, 0.0], atol=1e-6)


@pytest.mark.parametrize("inner_inverted", [True, False])
def test_nested_shell_is_a_cavity(tmp_path, inner_inverted):
    sphere = builtin_object("sphere")
    outer = trimesh.Trimesh(_snap(sphere.vertices), sphere.faces, process=False)
    inner_faces = sphere.faces[:, ::-1] if inner_inverted else sphere.faces  # a correct
    # hollow-shell file has the inner shell facing inward
    inner = trimesh.Trimesh(
        _snap(0.5 * sphere.vertices + [0.01, 0.0, 0.0]), inner_faces, process=False
    )
    path = tmp_path / "hollow.ply"
    trimesh.util.concatenate([outer, inner]).export(path)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        mesh = load_object(str(path))
    messages = " ".join(str(w.message) for w in record)
    assert "cavit" in messages
    assert ("inverted" in messages) == (not inner_inverted)
    expected_volume = outer.volume - abs(inner.volume)
    np.testing.assert_allclose(mesh.to_trimesh().volume, expected_volume, rtol=1e-12)
    expected_com = (
        outer.volume * outer.center_mass - abs(inner.volume) * inner.center_mass
    ) / expected_volume
    np.testing.assert_allclose(mesh.center_of_mass, expected_com, atol=1e-12)


def test_degenerate_and_duplicate_faces_removed(tmp_path):
    tm = builtin_object("box").to_trimesh()
    faces = np.vstack([tm.faces, tm.faces[:2], [[0, 0, 1]]])
    path = tmp_path / "dirty.off"
    trimesh.Trimesh(tm.vertices, faces, process=False).export(path, digits=17)
    with pytest.warns(ExgraspWarning, match="removed 1 zero-area and 2 duplicate"):
        mesh = load_object(str(path))
    assert len(mesh.faces) == 12 and mesh.watertight


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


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
    assert mesh_load.MAX_FILE_BYTES == 512 * 2**20
    path = tmp_path / "big.stl"
    builtin_object("box").to_trimesh().export(path)
    monkeypatch.setattr(mesh_load, "MAX_FILE_BYTES", 100)
    with pytest.raises(InputError, match="limit") as info:
        load_object(str(path))
    assert str(path) in str(info.value)


def test_load_object_rejects_non_paths():
    with pytest.raises(InputError):
        load_object(42)  # type: ignore[arg-type]

"""exgrasp.mesh.repair: welding, orientation, cavities and bodies, directly and through loading."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose, assert_array_equal

from exgrasp.errors import ExgraspWarning
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.load import load_object
from exgrasp.mesh.repair import closed_and_consistent, compact, count_bodies, orient, weld

from ..helpers import run_cli, snap, snapped_builtin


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


@pytest.mark.parametrize("name", ["mug", "bowl"])
def test_inverted_mesh_is_fixed_with_warning(tmp_path, name):
    src = snapped_builtin(name)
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
    src = snapped_builtin("sphere")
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
    outer = trimesh.Trimesh(snap(sphere.vertices), sphere.faces, process=False)
    inner_faces = sphere.faces[:, ::-1] if inner_inverted else sphere.faces  # a correct
    # hollow-shell file has the inner shell facing inward
    inner = trimesh.Trimesh(
        snap(0.5 * sphere.vertices + [0.01, 0.0, 0.0]), inner_faces, process=False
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
# The array functions directly
# --------------------------------------------------------------------------------------


def _signed_volume(vertices, faces) -> float:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_weld_joins_a_triangle_soup_and_compact_drops_unused_vertices():
    box = builtin_object("box")
    soup_v = box.vertices[box.faces].reshape(-1, 3)  # every triangle its own 3 vertices
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    welded = weld(soup_v, soup_f)
    assert len(np.unique(welded)) == 8  # the box's 8 corners
    assert_allclose(soup_v[welded], soup_v[soup_f], rtol=0, atol=0)  # same coordinates
    v, f = compact(soup_v, welded)
    assert v.shape == (8, 3) and f.dtype == np.int64 and f.max() == 7
    assert_allclose(v[f], box.vertices[box.faces], rtol=0, atol=0)
    assert closed_and_consistent(f, len(v))
    # vertices 1e-12 apart on a 0.1 m mesh are one; 1e-6 apart are two
    near = np.array([[0.0, 0, 0], [1e-12, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [1e-6, 0, 0]])
    assert_array_equal(weld(near, np.array([[0, 2, 3], [1, 2, 3], [4, 2, 3]]))[:, 0], [0, 0, 4])


def test_closed_and_consistent():
    box = builtin_object("box")
    f = np.array(box.faces)
    assert closed_and_consistent(f, len(box.vertices))
    flipped = f.copy()
    flipped[3] = flipped[3, ::-1]
    assert not closed_and_consistent(flipped, len(box.vertices))
    assert not closed_and_consistent(f[1:], len(box.vertices))  # open: a hole


@pytest.mark.parametrize("seed", range(3))
def test_orient_undoes_random_flips(seed):
    sphere = builtin_object("sphere")
    rng = np.random.default_rng(seed)
    flip = rng.random(len(sphere.faces)) < 0.3
    faces = np.array(sphere.faces)
    faces[flip] = faces[flip, ::-1]
    out, n_flipped, n_cavities = orient(sphere.vertices, faces)
    assert_array_equal(out, sphere.faces)  # every face back to its outward winding
    assert n_flipped == int(flip.sum()) and n_cavities == 0
    assert closed_and_consistent(out, len(sphere.vertices))


def test_orient_turns_an_inverted_closed_mesh_and_keeps_a_good_one():
    mug = builtin_object("mug")
    out, n, _ = orient(mug.vertices, np.array(mug.faces)[:, ::-1])
    assert n == len(mug.faces) and _signed_volume(mug.vertices, out) > 0
    same, n0, c0 = orient(mug.vertices, np.array(mug.faces))
    assert_array_equal(same, mug.faces) and n0 == 0 and c0 == 0


def test_orient_makes_a_nested_shell_a_cavity():
    sphere = builtin_object("sphere")
    v = np.vstack([sphere.vertices, 0.5 * sphere.vertices])
    faces = np.vstack([sphere.faces, sphere.faces + len(sphere.vertices)])  # both outward
    out, n_flipped, n_cavities = orient(v, faces)
    assert n_cavities == 1 and n_flipped == len(sphere.faces)  # the inner shell turned inward
    assert_allclose(_signed_volume(v, out), (1 - 0.125) * _signed_volume(v, sphere.faces),
                    rtol=1e-12)


def test_orient_an_open_patch_changes_the_least_area():
    box = builtin_object("box")
    open_faces = np.array(box.faces[2:])  # one side missing: no inside
    mostly = open_faces.copy()
    mostly[0] = mostly[0, ::-1]  # one face disagrees with the rest
    out, n, cav = orient(box.vertices, mostly)
    assert n == 1 and cav == 0
    assert_array_equal(out, open_faces)


def test_count_bodies():
    box = builtin_object("box")
    two = np.vstack([box.faces, box.faces + len(box.vertices)])
    assert count_bodies(np.array(box.faces), len(box.vertices)) == 1
    assert count_bodies(two, 2 * len(box.vertices)) == 2
    assert count_bodies(two, 2 * len(box.vertices) + 1) == 3  # an unused vertex counts alone

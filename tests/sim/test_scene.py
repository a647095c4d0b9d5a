"""The object in a MuJoCo scene: pieces, cache, fallbacks, inertia, placement."""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.errors import ExgraspWarning
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.sim import scene

from .shapes import l_prism

mujoco = pytest.importorskip("mujoco", reason="the [sim] extra (MuJoCo) is not installed")


def test_convex_mesh_is_its_own_hull(tmp_path):
    dec = scene.decompose(builtin_object("box"), cache_dir=tmp_path)
    assert dec.method == "convex"
    assert len(dec.pieces) == 1
    assert_allclose(dec.pieces[0], builtin_object("box").vertices, atol=0)
    assert not any(tmp_path.iterdir())  # nothing cached for a convex mesh


def test_coacd_pieces_cover_the_l_and_are_cached(tmp_path):
    obj = l_prism()
    first = scene.decompose(obj, cache_dir=tmp_path)
    assert first.method == "coacd" and not first.cached
    assert len(first.pieces) >= 2
    files = list((tmp_path / "coacd").iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"
    again = scene.decompose(obj, cache_dir=tmp_path)
    assert again.cached
    assert len(again.pieces) == len(first.pieces)
    for a, b in zip(first.pieces, again.pieces, strict=True):
        assert_allclose(a, b, atol=0)
    # the pieces follow the L: the inner corner's faces are on the collision surface,
    # whereas the hull bridges the notch (its inner corner lies 0.04/sqrt(2) m inside)
    inner = obj.vertices[3] + np.array([[0.02, 0.0, 0.01], [0.0, 0.02, 0.01]])
    dev = scene.surface_deviation(again.pieces, inner)
    assert dev.max() < 1e-3
    hull_dev = scene.surface_deviation((np.array(obj.vertices),), inner)
    assert hull_dev.min() > 5e-3


def test_other_parameters_are_another_cache_entry(tmp_path):
    obj = l_prism()
    scene.decompose(obj, cache_dir=tmp_path)
    scene.decompose(obj, cache_dir=tmp_path, threshold=0.1)
    assert len(list((tmp_path / "coacd").iterdir())) == 2


def test_missing_coacd_falls_back_to_the_hull_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "coacd", None)  # import coacd -> ImportError
    with pytest.warns(ExgraspWarning, match="CoACD is not installed.*convex hull.*bridges every concavity"):
        dec = scene.decompose(l_prism(), cache_dir=tmp_path)
    assert dec.method == "hull" and len(dec.pieces) == 1


def test_coacd_failure_falls_back_to_the_hull_with_a_warning(tmp_path, monkeypatch):
    import coacd

    def broken(*args, **kwargs):
        raise RuntimeError("cannot decompose")

    monkeypatch.setattr(coacd, "run_coacd", broken)
    with pytest.warns(ExgraspWarning, match="could not decompose.*cannot decompose.*convex hull"):
        dec = scene.decompose(l_prism(), cache_dir=tmp_path)
    assert dec.method == "hull"


def test_default_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("EXGRASP_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert scene.default_cache_dir() == tmp_path / "exgrasp"
    monkeypatch.setenv("EXGRASP_CACHE_DIR", str(tmp_path / "x"))
    assert scene.default_cache_dir() == tmp_path / "x"


def test_solid_inertia_of_the_box_is_the_textbook_one():
    box = builtin_object("box")  # 0.10 x 0.08 x 0.06 m
    com, inertia, kind = scene.mesh_inertia(box, 0.3)
    a, b, c = 0.10, 0.08, 0.06
    expected = 0.3 / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    assert kind == "solid"
    assert_allclose(com, box.center_of_mass, atol=1e-12)
    assert_allclose(inertia, expected, rtol=1e-9, atol=1e-15)


def test_open_mesh_gets_shell_inertia_with_a_warning():
    sphere = builtin_object("sphere")
    keep = np.ones(len(sphere.faces), bool)
    keep[0] = False  # one triangle off: not watertight, still almost a full shell
    open_sphere = ObjectMesh(sphere.vertices, sphere.faces[keep], "test:open-sphere", np.zeros(3), False)
    with pytest.warns(ExgraspWarning, match="not watertight.*thin shell"):
        _, inertia, kind = scene.mesh_inertia(open_sphere, 0.2)
    assert kind == "surface"
    r = np.linalg.norm(sphere.vertices, axis=1).mean()
    # a thin spherical shell: 2/3 m r^2 (the icosphere's flat faces sit slightly inside r)
    assert_allclose(np.diag(inertia), 2 / 3 * 0.2 * r * r, rtol=0.03)
    assert_allclose(inertia - np.diag(np.diag(inertia)), 0, atol=2e-3 * 0.2 * r * r)


def test_add_object_builds_a_free_body_at_the_mesh_place():
    obj = builtin_object("box")
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, 0, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the box face centres are on the hull: no warning
        info = scene.add_object(spec, obj, mass=0.25, check_points=[[0.05, 0, 0], [0, 0, -0.03]])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert info.method == "convex" and info.n_pieces == 1 and info.inertia_from == "solid"
    assert info.max_deviation is not None and info.max_deviation < 1e-9
    bid = model.body(info.body).id
    assert_allclose(model.body_mass[bid], 0.25, rtol=1e-12)
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    # the collision surface is where the mesh is: rays from outside hit each face at its place
    geom = np.array([0], dtype=np.int32)
    for origin, direction, hit in [([1, 0, 0], [-1, 0, 0], 0.95), ([0, 0, -1], [0, 0, 1], 1 - 0.03)]:
        dist = mujoco.mj_ray(model, data, np.array(origin, float), np.array(direction, float),
                             None, 1, -1, geom)
        assert_allclose(dist, hit, atol=1e-9)


def test_far_collision_surface_is_warned_about(tmp_path):
    bowl_like = l_prism()
    spec = mujoco.MjSpec()
    inner = bowl_like.vertices[3] + np.array([[0.02, 0.0, 0.01]])
    with pytest.warns(ExgraspWarning, match=r"more than 1 mm from the mesh at 1 of 1 contacts"):
        info = scene.add_object(spec, bowl_like, method="hull", check_points=inner)
    assert info.method == "hull"
    assert_allclose(info.max_deviation, 0.01, rtol=1e-9)  # depth under the top face, the nearest
    # along the inner face's normal (+y) a finger meets the hull's bridging face 0.02 m out
    along = scene.surface_deviation((np.array(bowl_like.vertices),), inner, [[0.0, 1.0, 0.0]])
    assert_allclose(along, 0.02, rtol=1e-9)
    pieces = scene.convex_pieces(bowl_like, method="coacd", cache_dir=tmp_path)
    assert scene.surface_deviation(pieces, inner, [[0.0, 1.0, 0.0]]).max() < 1e-3


def test_finger_clearance_finds_spheres_that_do_not_fit():
    obj = l_prism()
    corner = obj.vertices[3]  # the inner corner of the L (its two inner faces meet there)
    # on the inner face y = corner_y (normal +y): 1 mm and 10 mm from the other inner face x = corner_x
    pos = corner + np.array([[0.001, 0.0, 0.01], [0.010, 0.0, 0.01]])
    nor = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    clearance = scene.finger_clearance(obj, pos, nor, 0.004)
    assert_allclose(clearance, [0.001 - 0.004, 0.0], atol=1e-12)
    box = builtin_object("box")
    assert_allclose(scene.finger_clearance(box, [[0.05, 0.039, 0.0]], [[1.0, 0.0, 0.0]], 0.004), 0.0,
                    atol=1e-12)  # convex: a sphere on a face fits even next to its edge


def test_add_object_meshes_are_the_convex_hulls_of_the_pieces():
    """add_object gives MuJoCo vertices only: the compiled mesh of every piece is its convex
    hull (scipy's Qhull volume, every compiled vertex a piece vertex and inside every hull
    facet), to MuJoCo's float32 storage of mesh vertices. Seeded random pieces, some points
    inside each."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(5)
    obj = builtin_object("box")
    pieces = tuple(rng.uniform(-0.03, 0.03, size=(int(rng.integers(8, 40)), 3)) + rng.uniform(-0.02, 0.02, 3)
                   for _ in range(4))
    spec = mujoco.MjSpec()
    info = scene.add_object(spec, obj, pieces=pieces, free=False)
    model = spec.compile()
    assert len(info.geoms) == len(pieces)
    for i, piece in enumerate(pieces):
        mid = model.geom_dataid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, info.geoms[i])]
        v0, nv = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        f0, nf = model.mesh_faceadr[mid], model.mesh_facenum[mid]
        # mesh vertices are stored in the mesh's own frame (centred, principal axes): back
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.mesh_quat[mid])
        verts = model.mesh_vert[v0 : v0 + nv].astype(np.float64) @ rot.reshape(3, 3).T + model.mesh_pos[mid]
        faces = model.mesh_face[f0 : f0 + nf]
        hull = ConvexHull(piece)
        a, b, c = (verts[faces[:, k]] for k in range(3))
        volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # outward faces: > 0
        assert_allclose(volume, hull.volume, rtol=1e-5)
        gap = np.min(np.linalg.norm(verts[:, None] - piece[None], axis=2), axis=1)
        assert gap.max() <= 1e-7  # float32 at a few cm: about 1e-9 m
        normals, offsets, _ = scene.hull_halfspaces(piece)
        assert np.all(verts @ normals.T - offsets <= 1e-7)
        assert len(np.unique(faces)) == len(hull.vertices)  # the hull's vertices, no interior point

"""Regions in 3-D space for expected normals (section 8.3, eqs. 40-41)."""

import json

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.core.family import Family
from exgrasp.core.task import gravity_task
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.project import planar_faces
from exgrasp.regions.space import space_regions

VOL_RTOL = 1e-6  # volumes and areas of the same polytopes computed two ways


def _family(example, beta=0.8):
    return Family.build(builtin_example(example), gravity_task(), "quality", beta)


def _inside_box(rng, bounds, count):
    return rng.uniform(bounds[0], bounds[1], size=(count, 3))


def test_frictionless_region_is_the_extrusion_of_the_face_projection():
    fam = _family("octahedron-8-frictionless")
    g = fam.example
    n = 0
    f = g.normals[n]
    res = space_regions(fam, [f])
    reg = res.regions[n]
    assert reg.certified and not reg.empty
    np.testing.assert_allclose(reg.extrusion, -f, rtol=0, atol=1e-12)
    # every facet is a box side or parallel to the normal (an extrusion along f)
    a = reg.halfspaces[:, :3]
    box_side = np.isclose(np.abs(a).max(axis=1), 1.0, atol=1e-9)
    assert np.all(np.abs(a[~box_side] @ f) < 1e-9)
    # points inside pass the exact test with that normal; points outside fail
    rng = np.random.default_rng(1)
    pts = _inside_box(rng, res.bounds, 100000)
    inside = reg.contains(pts)
    margin = (pts @ a.T - reg.halfspaces[:, 3]).max(axis=1)
    clear = np.abs(margin) > 1e-7  # metres from the polyhedron's boundary
    member = fam.contains(n, pts, np.repeat(f[None], len(pts), axis=0))
    assert inside.sum() > 100
    assert np.array_equal(member[clear], inside[clear])
    # on the octahedron's face, it is the face projection (within the face)
    big = space_regions(fam, [f], bounds=[[-1, -1, -1], [1, 1, 1]]).regions[n]
    r = compute_regions(fam, builtin_object("octahedron"), method="project", samples=100)
    faces = planar_faces(r.object)
    patch = r.extra["patches"][n][0]
    face = faces[patch["face"]]
    corners = r.object.vertices[r.object.faces[face.triangles[0]]]
    on_face = rng.dirichlet(np.ones(3), size=50000) @ corners
    poly = np.asarray(patch["polygon"])
    uv = np.stack([(on_face - face.origin) @ face.e1, (on_face - face.origin) @ face.e2], axis=1)
    p2 = np.stack([(poly - face.origin) @ face.e1, (poly - face.origin) @ face.e2], axis=1)
    e = np.roll(p2, -1, axis=0) - p2
    nrm = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    dist = ((uv[:, None, :] - p2[None]) * nrm[None]).sum(axis=2).min(axis=1)
    in_patch = dist > 0
    in_space = big.contains(on_face)
    gap = (on_face @ big.halfspaces[:, :3].T - big.halfspaces[:, 3]).max(axis=1)
    clear = (np.abs(dist) > 1e-7) & (np.abs(gap) > 1e-7)  # metres from either boundary
    assert in_patch.sum() > 100
    assert np.array_equal(in_patch[clear], in_space[clear])


def test_friction_certified_pieces_are_members():
    fam = _family("octahedron-8-hard")
    g = fam.example
    n = 0
    res = space_regions(fam, [g.normals[n]], depth=0)
    reg = res.regions[n]
    assert not reg.empty and len(reg.pieces)
    assert reg.certified_volume <= reg.volume * (1 + VOL_RTOL)
    rng = np.random.default_rng(2)
    t = reg.pieces[rng.integers(0, len(reg.pieces), size=3000)]
    w = rng.dirichlet(np.ones(4), size=3000)
    pts = np.einsum("ki,kij->kj", w, t)
    assert fam.contains(n, pts, np.repeat(g.normals[n][None], len(pts), axis=0)).all()
    # all pieces lie in the polyhedron
    assert reg.contains(reg.pieces.reshape(-1, 3), tol=1e-9).all()


def test_more_normals_only_shrink():
    fam = _family("octahedron-8-frictionless")
    g = fam.example
    one = space_regions(fam, [g.normals[0]]).regions[0]
    tilt = g.normals[0] + np.array([0.05, -0.05, 0.0])
    two = space_regions(fam, [g.normals[0], tilt]).regions[0]
    assert two.volume <= one.volume * (1 + VOL_RTOL)
    assert two.extrusion is None  # several normals: no longer an extrusion


def test_bad_input():
    fam = _family("octahedron-8-frictionless")
    with pytest.raises(InputError):
        space_regions(fam, [[0.0, 0.0, 0.0]])
    with pytest.raises(InputError):
        space_regions(fam, [[0.0, 0.0, 1.0]], bounds=[[0, 0, 0], [0, 1, 1]])


def test_cli_space(tmp_path, capsys):
    out = tmp_path / "s"
    with pytest.raises(SystemExit) as exc:
        main(["-q", "space", "builtin:octahedron-8-frictionless", "--task", "gravity",
              "--normal", "0.57735,0.57735,0.57735", "--bounds", "-0.2,-0.2,-0.2,0.2,0.2,0.2",
              "--out", str(out)])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    doc = json.loads((out / "space.json").read_text())
    assert doc["format"] == "exgrasp.space/1"
    assert doc["bounds"] == [[-0.2, -0.2, -0.2], [0.2, 0.2, 0.2]]
    assert "extrusion" in doc["note"]
    c = next(c for c in doc["contacts"] if not c["empty"])
    assert c["certified"] and len(c["vertices"]) >= 4 and len(c["halfspaces"][0]) == 4
    assert summary["volumes"][c["index"]] == pytest.approx(c["volume"], rel=VOL_RTOL)
    with pytest.raises(SystemExit) as exc:
        main(["-q", "space", "builtin:octahedron-8-frictionless", "--normal", "1,2",
              "--out", str(tmp_path / "t")])
    assert exc.value.code == 2
    assert "--normal" in capsys.readouterr().err

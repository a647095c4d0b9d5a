"""Regions in 3-D space for expected normals (section 8.3, eqs. 40-41)."""

import json

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import gravity_task
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.io import grasp_from_dict
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.project import planar_faces
from exgrasp.regions.space import in_tetrahedra, space_regions, space_to_dict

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
    with pytest.warns(ExgraspWarning, match="outer_bound"):
        res = space_regions(fam, [g.normals[n]], depth=0)
    reg = res.regions[n]
    assert reg.status == "partial" and len(reg.pieces)
    assert reg.volume == reg.certified_volume
    assert reg.certified_volume <= reg.outer_bound.volume * (1 + VOL_RTOL)
    rng = np.random.default_rng(2)
    t = reg.pieces[rng.integers(0, len(reg.pieces), size=3000)]
    w = rng.dirichlet(np.ones(4), size=3000)
    pts = np.einsum("ki,kij->kj", w, t)
    assert fam.contains(n, pts, np.repeat(g.normals[n][None], len(pts), axis=0)).all()
    # all pieces lie in the outer bound
    ob = reg.outer_bound.halfspaces
    assert np.all(reg.pieces.reshape(-1, 3) @ ob[:, :3].T <= ob[:, 3] + 1e-9)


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
    assert doc["format"] == "exgrasp.space/2"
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


def test_leaking_space_polyhedron():
    """Issue 9: the eq. 41 polyhedron with friction leaks (many of its points fail the exact
    test). It is no region: kept as outer_bound, never sampled; the region is the pieces."""
    fam = _family("octahedron-8-hard")
    g = fam.example
    n = 0
    with pytest.warns(ExgraspWarning, match="outer_bound"):
        res = space_regions(fam, [g.normals[n]], depth=1)
    reg = res.regions[n]
    assert reg.status == "partial" and not reg.certified and reg.outer_bound is not None
    assert len(reg.halfspaces) == 0 and len(reg.vertices) == 0  # no polyhedron as the region
    rng = np.random.default_rng(5)
    ob = reg.outer_bound
    pts = _inside_box(rng, res.bounds, 200000)
    pts = pts[np.all(pts @ ob.halfspaces[:, :3].T <= ob.halfspaces[:, 3], axis=1)][:4000]
    nor = np.repeat(g.normals[n][None], len(pts), axis=0)
    member = fam.contains(n, pts, nor)
    assert len(pts) > 1000 and member.mean() < 0.9  # the leak: measured 45 % members
    inside = reg.contains(pts)
    assert inside.any() and member[inside].all()  # the region holds no leaking point
    # the file: the polyhedron only under outer_bound, with its warning
    c = space_to_dict(res)["contacts"][n]
    assert c["status"] == "partial" and "halfspaces" not in c and "vertices" not in c
    assert "never sampled" in c["outer_bound"]["warning"]


def _tray_grasp(path):
    """Four contacts pushing up from below (normal -z), as a grasp file."""
    a, h = 0.03, 0.02
    pos = [[a, a, -h], [-a, a, -h], [-a, -a, -h], [a, -a, -h]]
    doc = {"format": "exgrasp.grasp/1", "center_of_mass": [0, 0, 0], "torque_scale": 0.05,
           "contact_model": {"type": "hard", "friction": 0.5, "edges": 6},
           "contacts": [{"position": p, "normal": [0, 0, -1]} for p in pos]}
    path.write_text(json.dumps(doc))
    return str(path)


def test_sample_and_verify_on_space_results_draw_only_from_certified_pieces(tmp_path, capsys):
    out = tmp_path / "s"
    with pytest.raises(SystemExit) as exc:
        main(["-q", "space", _tray_grasp(tmp_path / "tray.json"), "--task", "gravity",
              "--normal", "0,0,-1", "--depth", "1", "--out", str(out)])
    assert exc.value.code == 0
    capsys.readouterr()
    doc = json.loads((out / "space.json").read_text())
    assert all(c["status"] == "certified" for c in doc["contacts"])
    # make contact 0 partial by hand: half of its tetrahedra certified, the rest only in the
    # outer bound; sampling must never land in the other half
    c0 = doc["contacts"][0]
    tets = np.asarray(c0["pieces"])
    keep, drop = tets[: len(tets) // 2], tets[len(tets) // 2 :]
    c0.update(status="partial", certified=False, pieces=keep.tolist(),
              outer_bound={"halfspaces": c0.pop("halfspaces"), "vertices": c0.pop("vertices"),
                           "volume": c0["volume"]})
    (out / "space.json").write_text(json.dumps(doc))
    with pytest.raises(SystemExit) as exc:
        main(["-q", "sample", str(out), "--count", "400", "--seed", "3"])
    assert exc.value.code == 0
    grasps = [grasp_from_dict(json.loads(x)) for x in capsys.readouterr().out.splitlines()]
    assert len(grasps) == 400
    first = np.array([gr.positions[0] for gr in grasps])
    assert in_tetrahedra(keep, first, tol=1e-12).all()
    strictly_dropped = in_tetrahedra(drop, first, tol=-1e-6) & ~in_tetrahedra(keep, first, 1e-6)
    assert not strictly_dropped.any()
    for n, c in enumerate(doc["contacts"]):
        pos = np.array([gr.positions[n] for gr in grasps])
        assert in_tetrahedra(np.asarray(c["pieces"]), pos, tol=1e-12).all()
    fam_task = grasp_from_dict(doc["example"])
    assert fam_task.n_contacts == 4
    from exgrasp.io import task_from_dict

    task = task_from_dict(doc["task"])
    worst = min(quality_lp(gr.extremes()[0], task.points) for gr in grasps[:100])
    assert worst >= doc["guaranteed_quality"] * (1 - 1e-6)  # by the LP, not the hull code
    with pytest.raises(SystemExit) as exc:
        main(["-q", "verify", str(out), "--count", "200"])
    assert exc.value.code == 0
    assert json.loads(capsys.readouterr().out)["all_pass"] is True


def test_space_failure_is_not_empty(monkeypatch):
    """Issue 10: when Qhull or the LP fails, the region is reported failed, not empty."""
    import scipy.optimize
    import scipy.spatial

    fam = _family("octahedron-8-frictionless")
    f = fam.example.normals[0]

    def broken_hull(*args, **kwargs):
        raise scipy.spatial.QhullError("QH6154 simulated precision error")

    monkeypatch.setattr(scipy.spatial, "ConvexHull", broken_hull)
    with pytest.warns(ExgraspWarning, match="failed, not as empty"):
        res = space_regions(fam, [f])
    # contact 0's region is not empty (see the extrusion test): failed, with Qhull's reason;
    # no region is reported certified or partial
    assert res.regions[0].status == "failed" and not res.regions[0].empty
    assert "QH6154" in res.regions[0].reason
    assert all(r.status in ("failed", "empty") for r in res.regions)
    monkeypatch.undo()

    real = scipy.optimize.linprog

    def failing_lp(*args, **kwargs):
        out = real(*args, **kwargs)
        out.status, out.message = 4, "simulated numerical difficulties"
        return out

    monkeypatch.setattr(scipy.optimize, "linprog", failing_lp)
    with pytest.warns(ExgraspWarning):
        res = space_regions(fam, [f])
    assert all(r.status == "failed" for r in res.regions)  # the first LP of each fails
    assert "numerical difficulties" in res.regions[0].reason

"""Regions by projection onto planar faces (section 8.2, eqs. 36-39)."""

import json

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.errors import InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import compute_regions
from exgrasp.regions.file import load_regions
from exgrasp.regions.project import planar_faces, wrench_samples

AREA_RTOL = 1e-9  # areas of the same polygons computed two ways
LP_TOL = 1e-9  # HiGHS margins of points of certified patches must be >= -LP_TOL


def _family(example, task, beta, goal="quality"):
    return Family.build(builtin_example(example), ball_task() if task == "ball" else gravity_task(),
                        goal, beta)


def _patch_points(patches, rng, per_patch=400):
    """Random points inside each convex patch polygon, with the patch normal."""
    pos, nor = [], []
    for p in patches:
        poly = np.asarray(p["polygon"])
        w = rng.dirichlet(np.ones(len(poly)) * 0.5, size=per_patch)
        pos.append(w @ poly)
        nor.append(np.repeat(np.asarray(p["normal"])[None], per_patch, axis=0))
    return np.concatenate(pos), np.concatenate(nor)


def test_planar_faces_merge_coplanar_triangles():
    box = builtin_object("box")
    faces = planar_faces(box)
    assert len(faces) == 6
    assert sum(len(f.triangles) for f in faces) == len(box.faces)
    np.testing.assert_allclose(sum(f.area for f in faces), box.area, rtol=AREA_RTOL)
    for f in faces:  # a box side is one convex outline, a rectangle
        assert len(f.outlines) == 1 and len(f.outlines[0]) == 4
    assert len(planar_faces(builtin_object("octahedron"))) == 8


def test_wrench_samples():
    hard = ContactModel("hard", 0.5, 6)
    np.testing.assert_allclose(wrench_samples(hard), np.eye(6), rtol=0, atol=0)
    twelve = wrench_samples(hard, 12)
    assert twelve.shape == (13, 6)  # 12 on the boundary and the centre
    np.testing.assert_allclose(twelve.sum(axis=1), 1.0, rtol=1e-12)
    assert np.all(twelve >= 0)
    soft = wrench_samples(ContactModel("soft", 0.5, 4, torsion=0.01))
    assert soft.shape == (6, 6)
    assert wrench_samples(ContactModel("frictionless", 0.0, 1)).shape == (1, 1)
    with pytest.raises(InputError):
        wrench_samples(hard, 0)


SOUND_CASES = [
    ("octahedron-8-hard", "octahedron", "ball", 0.4, "quality"),     # fig. 9
    ("octahedron-8-hard", "octahedron", "gravity", 0.8, "quality"),
    ("mug-5-hard", "box", "gravity", 0.5, "any-task"),               # mu 1.0, 6 faces
    ("mug-5-hard", "cylinder", "ball", 0.5, "quality"),
    ("octahedron-8-hard", "bowl", "gravity", 0.8, "quality"),
    ("basket-4-mid", "basket", "gravity", 0.7, "quality"),           # mu 1.0
]


@pytest.mark.parametrize("example,obj,task,beta,goal", SOUND_CASES)
def test_every_point_of_every_certified_patch_is_a_member(example, obj, task, beta, goal):
    fam = _family(example, task, beta, goal)
    r = compute_regions(fam, builtin_object(obj), method="project", samples=500)
    rng = np.random.default_rng(7)
    checked = 0
    for n, patches in enumerate(r.extra["patches"]):
        if not patches:
            continue
        pos, nor = _patch_points(patches, rng, per_patch=max(20, 4000 // len(patches)))
        assert fam.contains(n, pos, nor).all()
        # the points drawn for `exgrasp sample` are members too
        p, q = r.points(n)
        assert fam.contains(n, p, q).all()
        checked += len(pos)
    assert checked > 0
    areas = np.array(r.extra["areas"])
    assert np.all(areas <= np.array(r.extra["hull_areas"]) * (1 + AREA_RTOL))


def test_the_printed_hull_leaks_with_friction():
    """Eq. 38's hull is not conservative: fig. 9's patches hold points outside W_n."""
    fam = _family("octahedron-8-hard", "ball", 0.4)
    r = compute_regions(fam, builtin_object("octahedron"), method="project", construction="hull")
    rng = np.random.default_rng(0)
    worst = np.inf
    for n in (3, 7):
        for p in r.extra["patches"][n]:
            poly = np.asarray(p["polygon"])
            # points just inside the hull's edges, where its chords cut corners
            k = rng.integers(0, len(poly), size=20000)
            t = rng.random((20000, 1))
            edge = poly[k] + t * (np.roll(poly, -1, axis=0)[k] - poly[k])
            s = rng.uniform(1e-4, 0.05, size=(20000, 1))
            pos = edge + s * (poly.mean(axis=0) - edge)
            nor = np.repeat(np.asarray(p["normal"])[None], len(pos), axis=0)
            y = fam.candidate_wrenches(n, pos, nor)
            inside = fam.contains_wrenches(n, y)
            if not inside.all():
                worst = min(worst, float(fam.margin(n, y[~inside]).min()))
    assert worst < -1e-7  # a real violation, far beyond rounding


def _in_convex(poly2d, pts):
    """Signed distance of points to the edges of a ccw convex polygon (min over edges)."""
    p0 = poly2d
    p1 = np.roll(poly2d, -1, axis=0)
    e = p1 - p0
    nrm = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    return ((pts[:, None, :] - p0[None]) * nrm[None]).sum(axis=2).min(axis=1)


@pytest.mark.parametrize("example,beta", [("octahedron-8-frictionless", 0.8),
                                          ("octahedron-12-frictionless", 0.8)])
def test_frictionless_projection_equals_sampling(example, beta):
    fam = _family(example, "gravity", beta)
    r = compute_regions(fam, builtin_object("octahedron"), method="project", samples=200)
    assert r.extra["areas"] == pytest.approx(r.extra["hull_areas"], rel=AREA_RTOL)
    obj = r.object
    faces = planar_faces(obj)
    face_of_tri = np.empty(len(obj.faces), dtype=np.int64)
    for f in faces:
        face_of_tri[f.triangles] = f.index
    pos, nor, tri = sample_surface(obj, 20000, seed=3)
    for n in range(fam.n_contacts):
        member = fam.contains(n, pos, nor)
        dist = np.full(len(pos), -np.inf)
        for p in r.extra["patches"][n]:
            f = faces[p["face"]]
            on = face_of_tri[tri] == f.index
            uv = np.stack([(pos[on] - f.origin) @ f.e1, (pos[on] - f.origin) @ f.e2], axis=1)
            poly = np.asarray(p["polygon"])
            poly2 = np.stack([(poly - f.origin) @ f.e1, (poly - f.origin) @ f.e2], axis=1)
            dist[on] = np.maximum(dist[on], _in_convex(poly2, uv))
        clear = np.abs(dist) > 1e-7  # metres: away from patch boundaries
        assert np.array_equal(member[clear], (dist > 0)[clear])
        assert member.any() == bool(r.extra["patches"][n])


def test_more_wrench_samples_cover_more():
    fam = _family("octahedron-8-hard", "gravity", 0.8)
    bowl = builtin_object("bowl")
    small = compute_regions(fam, bowl, method="project", wrench_samples=6, samples=100)
    large = compute_regions(fam, bowl, method="project", wrench_samples=12, samples=100)
    h6, h12 = np.array(small.extra["hull_areas"]), np.array(large.extra["hull_areas"])
    assert np.all(h12 >= h6 * (1 - AREA_RTOL))  # J = 12 contains the 6 extremes
    assert h12.sum() > h6.sum() * 1.05


def test_projection_needs_a_3d_grasp_and_valid_options():
    fam = _family("octahedron-8-hard", "gravity", 0.8)
    with pytest.raises(InputError):
        compute_regions(fam, builtin_object("octahedron"), method="project", construction="x")
    with pytest.raises(InputError):
        compute_regions(fam, builtin_object("octahedron"), method="project", depth=-1)


def test_cli_regions_project_writes_patches_and_points(tmp_path, capsys):
    out = tmp_path / "r"
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
              "--task", "gravity", "--method", "project", "--wrench-samples", "6",
              "--samples", "300", "--out", str(out)])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    doc = json.loads((out / "regions.json").read_text())
    assert doc["method"] == "project"
    assert doc["params"]["construction"] == "certified"
    c = doc["contacts"][0]
    assert c["patches"] and len(c["points"]) == 300 and "samples" not in c
    p = c["patches"][0]
    assert set(p) == {"face", "normal", "polygon"} and len(p["polygon"]) >= 3
    assert summary["areas"][0] == pytest.approx(c["area"], rel=AREA_RTOL)
    rf = load_regions(str(out))
    assert len(rf.regions[0].positions) == 300
    with pytest.raises(SystemExit) as exc:
        main(["-q", "verify", str(out), "--count", "50"])
    assert exc.value.code == 0
    assert json.loads(capsys.readouterr().out)["all_pass"] is True


def test_project_on_a_grasp_with_a_centre_of_mass_offset():
    """The object is moved to the example's frame first; patches come out in that frame."""
    base = builtin_example("octahedron-8-hard")
    shift = np.array([0.3, -0.2, 0.1])
    moved = Grasp(base.positions + shift, base.normals, base.models, base.center_of_mass + shift)
    fam0 = Family.build(base, gravity_task(), "quality", 0.8)
    fam1 = Family.build(moved, gravity_task(), "quality", 0.8)
    r0 = compute_regions(fam0, builtin_object("octahedron"), method="project", samples=100)
    r1 = compute_regions(fam1, builtin_object("octahedron"), method="project", samples=100)
    np.testing.assert_allclose(r0.extra["areas"], r1.extra["areas"], rtol=1e-6)
    for n in range(fam0.n_contacts):
        for a, b in zip(r0.extra["patches"][n], r1.extra["patches"][n], strict=True):
            assert a["face"] == b["face"]
            pa, pb = np.asarray(a["polygon"]), np.asarray(b["polygon"]) - shift
            # the same polygon up to near-collinear corners: every corner on the other's outline
            d = np.abs(pa[:, None, :] - pb[None]).max(axis=2).min(axis=1)
            assert np.mean(d < 1e-9) > 0.8  # metres


@pytest.mark.parametrize("model", [ContactModel("soft", 0.5, 6, torsion=0.01),
                                   ContactModel("hard", 1.0, 4)])
def test_certified_patches_with_soft_and_coarse_contacts(model):
    base = builtin_example("octahedron-8-hard")
    g = Grasp(base.positions, base.normals, (model,))
    fam = Family.build(g, gravity_task(), "quality", 0.6)
    r = compute_regions(fam, builtin_object("octahedron"), method="project", samples=200)
    rng = np.random.default_rng(9)
    for n in (0, 5):
        patches = r.extra["patches"][n]
        assert patches
        pos, nor = _patch_points(patches, rng, per_patch=max(20, 3000 // len(patches)))
        assert fam.contains(n, pos, nor).all()


KERNEL_CASES = [
    ("octahedron-8-hard", "octahedron", "ball", 0.4, "quality"),     # fig. 9: interpolated cells
    ("octahedron-8-hard", "octahedron", "gravity", 0.8, "quality"),  # footnote 3 (the bench)
    ("mug-5-hard", "box", "gravity", 0.5, "any-task"),
]


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra): only the "
                    "numpy path exists, and the other tests cover it")
@pytest.mark.parametrize("example,obj,task,beta,goal", KERNEL_CASES)
def test_compiled_projection_gives_the_numpy_patches_and_only_members(example, obj, task, beta,
                                                                      goal):
    """Issue 14: the compiled clipping, hulls and cell certificates change neither the patches
    (same areas, per contact, as the numpy path) nor soundness (LP margins of patch points)."""
    fam = _family(example, task, beta, goal)
    o = builtin_object(obj)
    with use_kernel(False):
        slow = compute_regions(fam, o, method="project", samples=100)
    with use_kernel(True):
        fast = compute_regions(fam, o, method="project", samples=100)
    np.testing.assert_allclose(fast.extra["hull_areas"], slow.extra["hull_areas"], rtol=AREA_RTOL)
    np.testing.assert_allclose(fast.extra["areas"], slow.extra["areas"], rtol=AREA_RTOL)
    assert [len(p) for p in fast.extra["patches"]] == [len(p) for p in slow.extra["patches"]]
    rng = np.random.default_rng(3)
    checked = 0
    for n, patches in enumerate(fast.extra["patches"]):
        if not patches:
            continue
        pos, nor = _patch_points(patches, rng, per_patch=max(1, 40 // len(patches)))
        margin = fam.margin(n, fam.candidate_wrenches(n, pos, nor))  # one LP per point, group
        assert margin.min() >= -LP_TOL
        checked += len(pos)
    assert checked > 0

"""Issue 9: ``--method project`` outputs only points of the real surface, with its real normals.

The independent judges here: a point-to-triangle test written in this file (is a point on
some mesh triangle, within ``TOL.plane_distance`` of the object's size, with that triangle's
normal within ``TOL.plane_angle``?) and the LP form of the quality
(:func:`exgrasp.quality.quality_lp`) for the guarantee ``Q(C) >= beta Q(G)``.
"""

import numpy as np
import pytest

from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality_lp
from exgrasp.mesh.builtin import builtin_object
from exgrasp.regions import compute_regions
from exgrasp.regions.project import planar_faces_split
from exgrasp.tol import TOL

from .curved import cylinder, family_on, filleted_box, rounded_float32

HARD = ContactModel("hard", 0.5, 6)
FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
LP_RTOL = 1e-6  # HiGHS solves to 1e-9; the guarantee is checked to this relative tolerance


def _size(obj):
    return float(np.linalg.norm(obj.vertices.max(axis=0) - obj.vertices.min(axis=0)))


def _off_surface(obj, points, normals):
    """For each point: (distance to the nearest triangle whose normal matches, m;
    whether such a triangle holds the point within the stated tolerances)."""
    size = _size(obj)
    d_tol = TOL.plane_distance * size
    tri = obj.vertices[obj.faces]  # (T, 3, 3)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)
    keep = area2 > 0
    a, b, c, n, area2 = a[keep], b[keep], c[keep], n[keep], area2[keep]
    n = n / area2[:, None]
    # barycentric slack: the distance tolerance over each triangle's smallest altitude
    longest = np.max([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                      np.linalg.norm(a - c, axis=1)], axis=0)
    b_tol = d_tol * longest / area2
    lo = np.minimum(np.minimum(a, b), c) - d_tol
    hi = np.maximum(np.maximum(a, b), c) + d_tol
    ok = np.zeros(len(points), dtype=bool)
    dist = np.full(len(points), np.inf)
    order = np.lexsort(points.T[::-1])  # chunks of nearby points: the bounding-box filter bites
    for s0 in range(0, len(points), 64):
        idx = order[s0 : s0 + 64]
        p = points[idx]
        f = normals[idx]
        near = np.flatnonzero(np.all(lo <= p.max(axis=0), axis=1)
                              & np.all(hi >= p.min(axis=0), axis=1))
        ta, tb, tc, tn = a[near], b[near], c[near], n[near]
        plane = np.abs(np.einsum("ptk,tk->pt", p[:, None] - ta[None], tn))  # (p, T)
        # barycentric coordinates of the projection
        ab, ac = tb - ta, tc - ta
        ap = p[:, None] - ta[None]
        d00 = (ab * ab).sum(1)
        d01 = (ab * ac).sum(1)
        d11 = (ac * ac).sum(1)
        d20 = np.einsum("ptk,tk->pt", ap, ab)
        d21 = np.einsum("ptk,tk->pt", ap, ac)
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        u = 1 - v - w
        inside = np.minimum(np.minimum(u, v), w) >= -b_tol[near][None]
        angle = np.linalg.norm(np.cross(f[:, None], tn[None]), axis=2)
        same = (angle <= TOL.plane_angle) & ((f @ tn.T) > 0)
        good = inside & same
        ok[idx] = (good & (plane <= d_tol)).any(axis=1)
        dist[idx] = np.where(good, plane, np.inf).min(axis=1, initial=np.inf)
    return dist, ok


def _patch_points(patches, rng, per_patch):
    pos, nor = [], []
    for p in patches:
        poly = np.asarray(p["polygon"])
        w = rng.dirichlet(np.ones(len(poly)), size=per_patch)
        pos.append(w @ poly)
        nor.append(np.repeat(np.asarray(p["normal"])[None], per_patch, axis=0))
    return np.concatenate(pos), np.concatenate(nor)


def _check_on_surface_and_guarantee(fam, obj, grasps=60, seed=0):
    """Every patch vertex, random patch point and drawn point on the mesh with its normal;
    grasps of random patch points meet the guarantee by the LP. Returns the regions."""
    r = compute_regions(fam, obj, method="project", samples=300)
    placed = r.object
    rng = np.random.default_rng(seed)
    per_contact = []
    for n, patches in enumerate(r.extra["patches"]):
        if not patches:
            per_contact.append(None)
            continue
        verts = np.concatenate([np.asarray(p["polygon"]) for p in patches])
        vnor = np.concatenate([np.repeat(np.asarray(p["normal"])[None], len(p["polygon"]), 0)
                               for p in patches])
        pick = rng.permutation(len(verts))[:600]
        verts, vnor = verts[pick], vnor[pick]
        inner, inor = _patch_points(patches, rng, max(2, 600 // len(patches)))
        drawn, dnor = r.points(n)
        for what, pts, nor in (("vertex", verts, vnor), ("patch point", inner, inor),
                               ("drawn point", drawn, dnor)):
            dist, ok = _off_surface(placed, pts, nor)
            assert ok.all(), (f"contact {n}: {(~ok).sum()} of {len(ok)} {what}s off the surface "
                              f"(worst {dist.max():.3g} m)")
        per_contact.append((inner, inor))
    assert any(x is not None for x in per_contact)
    g = fam.example
    task_points = fam.task.points
    guarantee = fam.guaranteed_quality
    worst = np.inf
    for _ in range(grasps):
        pos, nor = [], []
        for n, pc in enumerate(per_contact):
            if pc is None:  # an empty region: keep the example's contact
                pos.append(g.positions[n])
                nor.append(g.normals[n])
            else:
                k = rng.integers(len(pc[0]))
                pos.append(pc[0][k])
                nor.append(pc[1][k])
        grasp = Grasp(np.array(pos), np.array(nor), g.models, g.center_of_mass, g.torque_scale)
        w, _, _ = grasp.extremes()
        worst = min(worst, quality_lp(w, task_points) / guarantee)
    assert worst >= 1 - LP_RTOL, f"a grasp reaches only {worst:.6f} of the guarantee"
    return r


SURFACE_CASES = [
    ("fillet-240", lambda: filleted_box(segments=240), 6, HARD, 0.5),
    ("fillet-60", lambda: filleted_box(segments=60, radius=0.01), 6, HARD, 0.6),
    ("fillet-240-frictionless", lambda: filleted_box(segments=240), 12, FRICTIONLESS, 0.5),
    ("box-frictionless", lambda: builtin_object("box"), 12, FRICTIONLESS, 0.6),
    ("cylinder-500", lambda: cylinder(500), 4, HARD, 0.5),
    ("cylinder-2000", lambda: cylinder(2000), 5, HARD, 0.5),
    ("cylinder-48-float32", lambda: rounded_float32(cylinder(48), seed=3), 5, HARD, 0.5),
    ("mug", lambda: builtin_object("mug"), 5, HARD, 0.5),
]


@pytest.mark.parametrize("name,make,contacts,model,beta", SURFACE_CASES,
                         ids=[c[0] for c in SURFACE_CASES])
def test_every_output_lies_on_the_object(name, make, contacts, model, beta):
    obj = make()
    fam = family_on(obj, contacts, model, beta, seed=11)
    _check_on_surface_and_guarantee(fam, obj)


def test_merged_fillet():
    """trimesh merges the top, the 240-segment fillet and the side into one facet; the
    planar faces split it so that every face is planar by the stated rule."""
    obj = filleted_box(segments=240)
    mesh = obj.to_trimesh()
    spread = max(float(np.degrees(np.arccos(np.clip(
        (obj.face_normals[f] @ obj.face_normals[f].T).min(), -1, 1)))) for f in mesh.facets)
    assert spread > 89.0  # the precondition of the bug: one facet from +z to +x
    faces, split = planar_faces_split(obj)
    assert split >= 1
    size = _size(obj)
    for f in faces:
        corners = obj.vertices[obj.faces[f.triangles]].reshape(-1, 3)
        assert np.abs((corners - f.origin) @ f.normal).max() <= TOL.plane_distance * size
        sin = np.linalg.norm(np.cross(obj.face_normals[f.triangles], f.normal), axis=1)
        assert sin.max() <= TOL.plane_angle
        assert (obj.face_normals[f.triangles] @ f.normal).min() > 0
    assert sorted(len(f.triangles) for f in faces)[-2:] == [244, 244]  # the two convex caps (fans)
    top = [f for f in faces if f.normal[2] > 1 - 1e-12]
    assert len(top) == 1 and len(top[0].triangles) == 2  # the flat top: one quad, alone
    # the contact on the top face: a region on the top, its patches on the object
    fam = family_on(obj, 6, HARD, 0.5, seed=11)
    _check_on_surface_and_guarantee(fam, obj, grasps=200)


@pytest.mark.parametrize("contacts", [4, 8])
def test_fine_cylinder(contacts):
    """A 1024-section cylinder (trimesh merges its side into one facet): every side contact
    gets a region, on the object, meeting the guarantee (the time is in ``make bench``)."""
    obj = cylinder(1024)
    faces, split = planar_faces_split(obj)
    assert split == 1 and len(faces) == 1024 + 2
    fam = family_on(obj, contacts, HARD, 0.5, seed=1)
    r = _check_on_surface_and_guarantee(fam, obj)
    side = np.abs(fam.example.normals[:, 2]) < 0.5
    assert side.any()
    assert all(r.extra["patches"][n] for n in np.flatnonzero(side))


def test_near_coplanar_caps():
    """float32 rounding of a tilted cylinder leaves its caps about 1e-8 of the size off one
    plane; patches lie on the real triangles to rounding, with the triangles' own normals."""
    obj = rounded_float32(cylinder(48), seed=5)
    size = _size(obj)
    cap = obj.to_trimesh().facets[np.argmax([len(f) for f in obj.to_trimesh().facets])]
    corners = obj.vertices[obj.faces[cap]].reshape(-1, 3)
    nrm = obj.face_normals[cap].mean(axis=0)
    nrm /= np.linalg.norm(nrm)
    off = np.ptp(corners @ nrm)
    assert 1e-10 * size < off < TOL.plane_distance * size  # near-coplanar, not coplanar
    fam = family_on(obj, 5, HARD, 0.5, seed=2)
    r = compute_regions(fam, obj, method="project", samples=200)
    rng = np.random.default_rng(4)
    checked = 0
    for patches in r.extra["patches"]:
        if not patches:
            continue
        pts, nor = _patch_points(patches, rng, 50)
        dist, ok = _off_surface(r.object, pts, nor)
        assert ok.all()
        assert dist.max() <= 1e-12 * size  # on the triangles, not on a mean plane
        checked += len(pts)
    assert checked > 0

"""Regions by projecting the constraints of ``W_n`` onto planar faces (section 8.2, eqs. 36-39).

On a planar face with outward normal ``f`` and an in-plane frame ``x = o + u e1
+ v e2``, a wrench sample ``w_j = Y(x) alpha_j`` (a fixed convex combination
``alpha_j`` of the contact's extremes) is affine in ``(u, v)`` (eq. 36):
``w_j = w_j0 + u w_ju + v w_jv``, so each facet constraint of ``rho_{n,l}``
becomes a half-plane (eq. 37). Per face, contact ``n`` and extreme ``l``:

* ``P_jl``: the face clipped by the half-planes of ``rho_{n,l}`` for sample j;
* ``P(W_{n,l}) = ConvexHull(union_j P_jl)`` (eq. 38);
* ``P(W_n) = intersection_l P(W_{n,l})`` (eq. 39).

Soundness. The paper calls ``P(W_n)`` conservative with friction; it is not.
Between two samples the exact wrench at a point of the hull differs from the
convex combination of the samples' wrenches by ``t (1-t) (x_2 - x_1) x (F_1 -
F_2)`` in torque, so the hull can leak (measured on fig. 9's patches: 3 of
16,000 uniform points fail the exact test, margins down to -4.5e-5). Hence two
constructions:

* ``"certified"`` (default): ``P(W_n)`` is fan-triangulated and every
  triangle is certified exactly as a whole by
  :func:`~exgrasp.membership.decide_cells` (``Y`` is affine on a plane: one
  ``alpha`` per extreme that holds at the three corners holds on the triangle,
  and so does the interpolation of the corners' own best ``alpha`` s when a
  quadratic form in the barycentric coordinates has nonnegative coefficients).
  Undecided triangles are split in four, up to ``depth`` times; rejected and
  undecided leaves are dropped. Every point of every patch is then a member;
  the patch is the hull minus what could not be certified;
* ``"hull"``: eqs. 38-39 as printed, for comparison only (not guaranteed).

Half-planes use the family's acceptance bounds plus ``2 TOL.membership`` times
the wrench scale, so the patch corners are strictly inside (the certificate
needs a margin of one such tolerance). Frictionless contacts have one wrench,
no hull and no leak: ``P(W_n)`` is exactly the region on the face.

Faces are the mesh's coplanar adjacent triangles merged (trimesh facets), so a
box has 6 faces. A convex face is clipped as one polygon; a non-convex one
triangle by triangle (its patches then come in pieces).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.contact import ContactModel, contact_forces
from ..core.family import Family, MembershipStats
from ..core.grasp import Grasp
from ..core.membership.blas import single_threaded_blas
from ..core.membership.cells_kernel import rejected_whole
from ..core.membership.decide import decide_cells
from ..core.membership.kernel import kernel_enabled
from ..errors import ArgumentError, InputError
from ..mesh.objects import ObjectMesh
from ..tol import TOL
from .clip_kernel import clip_polygons, convex_hulls
from .faces import planar_groups

CONSTRUCTIONS: tuple[str, ...] = ("certified", "hull")
DEFAULT_DEPTH = 3
_BATCH_BYTES = 64 * 2**20


# --------------------------------------------------------------------------- planar faces


@dataclass(frozen=True, eq=False)
class PlanarFace:
    """One planar face of a mesh: coplanar adjacent triangles merged.

    Attributes
    ----------
    index : int
        Face number (the ``face`` of a patch).
    triangles : ndarray of int, shape (T,)
        Mesh triangles it is made of.
    normal : ndarray, shape (3,)
        Outward unit normal.
    origin, e1, e2 : ndarray, shape (3,)
        In-plane frame: ``x = origin + u e1 + v e2``.
    outlines : list of ndarray, shape (k, 2)
        Convex pieces of the face in ``(u, v)``, counter-clockwise: the face
        itself when convex, else its triangles.
    area : float
    tri_uv : ndarray, shape (T, 3, 2)
        Each triangle's corners projected on the plane, in the mesh's order.
    """

    index: int
    triangles: NDArray[np.int64]
    normal: NDArray[np.float64]
    origin: NDArray[np.float64]
    e1: NDArray[np.float64]
    e2: NDArray[np.float64]
    outlines: list[NDArray[np.float64]]
    area: float
    tri_uv: NDArray[np.float64]

    def to_3d(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points ``(k, 2)`` of the face's plane in 3-D, shape (k, 3)."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        return self.origin + uv[:, :1] * self.e1 + uv[:, 1:] * self.e2


def planar_faces(obj: ObjectMesh) -> list[PlanarFace]:
    """The planar faces of ``obj``: trimesh facets that pass the planarity rule of
    :mod:`exgrasp.regions.faces` (those that fail are split into planar pieces), and
    every other triangle alone."""
    return planar_faces_split(obj)[0]


def planar_faces_split(obj: ObjectMesh) -> tuple[list[PlanarFace], int]:
    """:func:`planar_faces` and how many trimesh facets failed the planarity rule and were split."""
    mesh = obj.to_trimesh()
    areas = obj.face_areas
    groups, split = planar_groups(
        obj.vertices, obj.faces, obj.face_normals, areas,
        [np.asarray(f, dtype=np.int64) for f in mesh.facets],
        np.asarray(mesh.face_adjacency, dtype=np.int64).reshape(-1, 2))
    out = []
    for tris in groups:
        w = areas[tris]
        normal = (obj.face_normals[tris] * w[:, None]).sum(axis=0)
        normal /= np.linalg.norm(normal)
        corners = obj.vertices[obj.faces[tris]]  # (T, 3, 3)
        origin = corners[0, 0]
        e1 = corners[0, 1] - corners[0, 0]
        e1 -= normal * (e1 @ normal)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(normal, e1)
        uv = np.stack([(corners - origin) @ e1, (corners - origin) @ e2], axis=-1)  # (T, 3, 2)
        pieces = [_ccw(t) for t in uv]
        total = float(w.sum())
        if len(tris) > 1:
            hull = _convex_hull(uv.reshape(-1, 2))
            if abs(_area(hull) - total) <= TOL.convex_face * total:
                pieces = [hull]
        out.append(PlanarFace(len(out), tris, normal, origin, e1, e2, pieces, total,
                              uv))
    return out, split


def lift(face: PlanarFace, obj: ObjectMesh, k: int, uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points ``uv`` (m, 2) of the face's plane moved onto its ``k``-th mesh triangle, shape (m, 3).

    The map is the affine one that takes the triangle's projection on the plane
    (``face.tri_uv[k]``) to the triangle itself (barycentric coordinates kept), so
    a point inside the projection lands on the real surface, and a convex polygon
    inside it on a convex polygon of the triangle.
    """
    corners = obj.vertices[obj.faces[face.triangles[k]]]
    return lift_batch(face.tri_uv[k][None], corners[None],
                      np.asarray(uv, dtype=np.float64).reshape(1, -1, 2))[0]


def lift_batch(
    tri_uv: NDArray[np.float64], corners: NDArray[np.float64], uv: NDArray[np.float64]
) -> NDArray[np.float64]:
    """:func:`lift` for C triangles at once.

    ``tri_uv`` (C, 3, 2), ``corners`` (C, 3, 3) m, ``uv`` (C, m, 2) -> (C, m, 3) m.
    """
    a = tri_uv[:, 0]
    m = np.stack([tri_uv[:, 1] - a, tri_uv[:, 2] - a], axis=-1)  # (C, 2, 2), columns
    rhs = np.swapaxes(uv - a[:, None], 1, 2)  # (C, 2, m)
    lam = np.swapaxes(np.linalg.solve(m, rhs), 1, 2)  # (C, m, 2)
    c0 = corners[:, None, 0]
    return (c0 + lam[..., :1] * (corners[:, None, 1] - c0)
            + lam[..., 1:] * (corners[:, None, 2] - c0))


def _area3d(poly: NDArray[np.float64]) -> float:
    """Area of a planar polygon (k, 3) in 3-D."""
    return 0.5 * float(np.linalg.norm(_cross3(poly, np.roll(poly, -1, axis=0)).sum(axis=0)))


# --------------------------------------------------------------------------- 2-D polygons


def _area(poly: NDArray[np.float64]) -> float:
    """Signed area of a polygon (k, 2); positive counter-clockwise."""
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _ccw(poly: NDArray[np.float64]) -> NDArray[np.float64]:
    return poly if _area(poly) >= 0 else poly[::-1]


def _convex_hull(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Counter-clockwise convex hull of 2-D points (monotone chain), shape (k, 2)."""
    pts = sorted(set(map(tuple, np.asarray(points, dtype=np.float64).tolist())))
    if len(pts) <= 2:
        return np.array(pts, dtype=np.float64).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=np.float64)


def _convex_hulls(point_sets: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """:func:`_convex_hull` of each set: compiled in one call when the kernel is on."""
    if kernel_enabled():
        return convex_hulls(point_sets)
    return [_convex_hull(p) for p in point_sets]


def _clip(poly: list, a: float, b: float, c: float) -> list:
    """Part of a convex polygon (list of (u, v)) where ``a u + b v + c >= 0``."""
    out = []
    n = len(poly)
    for i in range(n):
        p = poly[i]
        q = poly[(i + 1) % n]
        fp = a * p[0] + b * p[1] + c
        fq = a * q[0] + b * q[1] + c
        if fp >= 0:
            out.append(p)
        if (fp >= 0) != (fq >= 0):
            t = fp / (fp - fq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _clip_batch(
    pts: NDArray[np.float64], cnt: NDArray[np.int64], coef: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Clip each convex polygon ``pts[b, :cnt[b]]`` by its own half-plane ``coef[b]``.

    ``coef[b] = (a, b, c)`` keeps ``a u + b v + c >= 0``. Returns the clipped
    batch (padded) and the new counts (0 for an empty result).
    """
    nb, v, _ = pts.shape
    idx = np.arange(v)
    valid = idx[None, :] < cnt[:, None]
    f = coef[:, 0:1] * pts[:, :, 0] + coef[:, 1:2] * pts[:, :, 1] + coef[:, 2:3]
    nxt = np.where(idx[None, :] + 1 < cnt[:, None], idx[None, :] + 1, 0)
    q = np.take_along_axis(pts, nxt[:, :, None], axis=1)
    fq = np.take_along_axis(f, nxt, axis=1)
    inside = f >= 0
    keep = valid & inside
    cross = valid & (inside != (fq >= 0))
    denom = np.where(cross, f - fq, 1.0)
    inter = pts + (f / denom)[:, :, None] * (q - pts)
    n_out = keep.astype(np.int64) + cross
    pos = np.cumsum(n_out, axis=1) - n_out
    new_cnt = n_out.sum(axis=1)
    out = np.zeros((nb, max(1, int(new_cnt.max(initial=0))), 2))
    rk, ck = np.nonzero(keep)
    out[rk, pos[rk, ck]] = pts[rk, ck]
    rc, cc = np.nonzero(cross)
    out[rc, pos[rc, cc] + keep[rc, cc]] = inter[rc, cc]
    new_cnt = np.where(new_cnt >= 3, new_cnt, 0)
    # padding repeats the first vertex, so min / max over all slots are those of the polygon
    pad = np.arange(out.shape[1])[None, :] >= new_cnt[:, None]
    out = np.where(pad[:, :, None], out[:, :1], out)
    return out, new_cnt


def _halfplane_polygons(
    outline: NDArray[np.float64], outline_cnt: NDArray[np.int64], coef: NDArray[np.float64],
    per_round: int = 16,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Convex polygons ``outline[b] ∩ {coef[b, r] . (u, v, 1) >= 0 for all r}``, batched.

    Parameters
    ----------
    outline : ndarray, shape (B, V, 2)
        Convex polygons (padded), counter-clockwise.
    outline_cnt : ndarray of int, shape (B,)
    coef : ndarray, shape (B, R, 3)
        Half-planes of each polygon; rows ``(0, 0, 1)`` are padding.

    Each round re-tests the remaining half-planes at the corners of the shrinking
    polygons, drops those that no longer cut (they never will again), and clips
    by the ``per_round`` most violated.
    """
    pts, cnt = outline, outline_cnt.copy()
    while True:
        if not (cnt >= 3).any() or coef.shape[1] == 0:
            break
        # (B, V, R), reduced over the vertices; padded vertices repeat a real one
        val = pts[:, :, 0:1] * coef[:, None, :, 0]
        val += pts[:, :, 1:2] * coef[:, None, :, 1]
        val += coef[:, None, :, 2]
        vmin = val.min(axis=1)
        vmax = val.max(axis=1)
        empty = (vmax < 0).any(axis=1)
        cnt[empty] = 0
        cutting = (vmin < 0) & (cnt >= 3)[:, None]
        ncut = cutting.sum(axis=1)
        if not ncut.any():
            break
        order = np.argsort(np.where(cutting, vmin, np.inf), axis=1, kind="stable")
        width = int(ncut.max())
        coef = np.take_along_axis(coef, order[:, :width, None], axis=1)
        pad = np.arange(width)[None, :] >= ncut[:, None]
        coef = np.where(pad[:, :, None], np.array([0.0, 0.0, 1.0]), coef)
        for k in range(min(per_round, width)):
            use = np.flatnonzero(ncut > k)
            if len(use) == len(cnt):
                pts, cnt = _clip_batch(pts, cnt, coef[:, k])
            else:  # only the polygons that still have a k-th cutting half-plane
                sub, sub_cnt = _clip_batch(pts[use], cnt[use], coef[use, k])
                if sub.shape[1] > pts.shape[1]:
                    pts = np.concatenate([pts, np.repeat(pts[:, :1], sub.shape[1] - pts.shape[1],
                                                         axis=1)], axis=1)
                pts[use, : sub.shape[1]] = sub
                pts[use, sub.shape[1]:] = sub[:, :1]
                cnt[use] = sub_cnt
        coef = coef[:, min(per_round, width):]
    return pts, cnt


def _intersect(polys: list[NDArray[np.float64]]) -> list:
    """Intersection of counter-clockwise convex polygons."""
    out = [tuple(p) for p in polys[0].tolist()]
    for other in polys[1:]:
        q = other.tolist()
        for i in range(len(q)):
            p0, p1 = q[i], q[(i + 1) % len(q)]
            # left of the edge p0 -> p1
            a, b = -(p1[1] - p0[1]), p1[0] - p0[0]
            out = _clip(out, a, b, -(a * p0[0] + b * p0[1]))
            if len(out) < 3:
                return []
    return out


def _edge_halfplanes(polys: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Rows ``(a, b, c)``, ``a u + b v + c >= 0`` left of each edge of counter-clockwise polygons.

    The same half-planes, in the same order, as :func:`_intersect` clips by; shape (E, 3).
    """
    if not polys:
        return np.zeros((0, 3))
    rows = []
    for q in polys:
        p0, p1 = q, np.roll(q, -1, axis=0)
        a = -(p1[:, 1] - p0[:, 1])
        b = p1[:, 0] - p0[:, 0]
        rows.append(np.stack([a, b, -(a * p0[:, 0] + b * p0[:, 1])], axis=1))
    return np.concatenate(rows)


def _cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.cross`` of 3-vectors on the last axis, without its axis bookkeeping (broadcasts)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _fan(poly: NDArray[np.float64]) -> NDArray[np.float64]:
    """Triangles (k-2, 3, 2) of a convex polygon, fanned from its centroid when k > 3."""
    if len(poly) == 3:
        return poly[None]
    c = poly.mean(axis=0)
    nxt = np.roll(poly, -1, axis=0)
    return np.stack([np.broadcast_to(c, poly.shape), poly, nxt], axis=1)


# --------------------------------------------------------------------------- wrench samples


def wrench_samples(model: ContactModel, count: int | None = None) -> NDArray[np.float64]:
    """Convex combinations ``alpha_j`` (J, L) of a contact model's extremes (eq. 36's samples).

    ``count`` samples (default: the number of friction edges, i.e. the extremes
    themselves) evenly spaced along the boundary of the friction pyramid; with
    more than that, also the centre of the pyramid (an interior sample). Soft
    contacts add their two torsional extremes. Frictionless: the one wrench.
    """
    big_l = model.n_extremes
    if model.type == "frictionless":
        return np.ones((1, 1))
    edges = int(model.edges)
    j = edges if count is None else int(count)
    if j < 1:
        raise ArgumentError("count", f"expected an integer >= 1, got {count!r}", option="--wrench-samples")
    rows = []
    for i in range(j):
        s = i * edges / j
        k = int(np.floor(s + TOL.index_rounding))
        t = s - k
        a = np.zeros(big_l)
        a[k % edges] += 1.0 - t
        a[(k + 1) % edges] += t
        rows.append(a)
    if j > edges:
        centre = np.zeros(big_l)
        centre[:edges] = 1.0 / edges
        rows.append(centre)
    for extra in range(edges, big_l):
        a = np.zeros(big_l)
        a[extra] = 1.0
        rows.append(a)
    return np.array(rows)


# --------------------------------------------------------------------------- projection


@dataclass(frozen=True)
class Patch:
    """One convex piece of a region on a planar face (vertices counter-clockwise, 3-D)."""

    face: int
    normal: NDArray[np.float64]
    polygon: NDArray[np.float64]
    area: float

    def to_dict(self) -> dict:
        return {"face": int(self.face), "normal": [float(x) for x in self.normal],
                "polygon": np.asarray(self.polygon, dtype=np.float64).tolist()}


def _hull_patches(
    family: Family, pairs: list[tuple[int, int]], faces: list[PlanarFace],
    alphas: list[NDArray[np.float64]], bounds_h: NDArray[np.float64],
) -> dict[tuple[int, int], list[NDArray[np.float64]]]:
    """``P(W_n)`` (eqs. 37-39) for every (contact, face) pair, per convex outline piece, in (u, v).

    All per-sample polygons ``P_jl`` of all pairs are clipped together in one
    batch (:func:`_halfplane_polygons`); hulls and intersections follow per pair.
    """
    ex = family.example
    normals_h = family.hull.normals
    ts = ex.torque_scale
    meta: list[tuple[int, int, int, int]] = []  # (pair, outline, group, sample)
    outlines: list[NDArray[np.float64]] = []
    coefs: list[NDArray[np.float64]] = []
    for p, (n, fi) in enumerate(pairs):
        face = faces[fi]
        forces, moments = contact_forces(face.normal[None], ex.models[n])
        fj = alphas[n] @ forces[0]  # (J, 3)
        mj = alphas[n] @ moments[0]
        r0 = face.origin - ex.center_of_mass
        w0 = np.hstack([fj, (_cross3(r0, fj) + mj) / ts])  # (J, 6), eq. 36
        wu = np.hstack([np.zeros_like(fj), _cross3(face.e1, fj) / ts])
        wv = np.hstack([np.zeros_like(fj), _cross3(face.e2, fj) / ts])
        groups = [rho for rho in family.rho[n] if len(rho)]
        for g, rho in enumerate(groups):
            nh = normals_h[rho]
            c = np.stack([wu @ nh.T, wv @ nh.T, w0 @ nh.T - bounds_h[rho]], axis=-1)  # (J, R, 3)
            for o, outline in enumerate(face.outlines):
                for j in range(len(fj)):
                    meta.append((p, o, g, j))
                    outlines.append(outline)
                    coefs.append(c[j])
    out: dict[tuple[int, int], list[NDArray[np.float64]]] = {}
    if not meta:
        return out
    nb = len(meta)
    rmax = max(len(c) for c in coefs)
    polys: list[NDArray[np.float64]] = [np.zeros((0, 2))] * nb
    # batches of outlines of similar length: one cap of 2000 corners must not pad the
    # 4-corner sides of a fine cylinder to 2000 each
    order = np.argsort([len(o) for o in outlines], kind="stable")
    start = nb
    if kernel_enabled():  # one compiled loop, no padding (:mod:`.clip_kernel`)
        polys = clip_polygons(outlines, coefs)
    else:
        start = 0
    while start < nb:
        vmax = len(outlines[order[min(nb, start + 1) - 1]])
        step = max(1, _BATCH_BYTES // (8 * 3 * rmax * max(vmax, 8)))
        stop = min(nb, start + step)
        vmax = len(outlines[order[stop - 1]])
        while stop > start + 1 and vmax > 2 * max(len(outlines[order[start]]), 8):
            stop = start + max(1, (stop - start) // 2)
            vmax = len(outlines[order[stop - 1]])
        ids = order[start:stop]
        pts = np.zeros((len(ids), vmax, 2))
        cnt = np.zeros(len(ids), dtype=np.int64)
        coef = np.tile(np.array([0.0, 0.0, 1.0]), (len(ids), rmax, 1))
        for i, b in enumerate(ids.tolist()):
            o, c = outlines[b], coefs[b]
            pts[i, : len(o)] = o
            pts[i, len(o) :] = o[0]
            cnt[i] = len(o)
            coef[i, : len(c)] = c
        pts, cnt = _halfplane_polygons(pts, cnt, coef)
        for i, b in enumerate(ids.tolist()):
            polys[b] = pts[i, : cnt[i]]
        start = stop
    cnt = np.array([len(q) for q in polys])
    # eq. 38: hull of the union over samples j, per (pair, outline, group)
    hulls: dict[tuple[int, int, int], list] = {}
    for b, (p, o, g, _) in enumerate(meta):
        hulls.setdefault((p, o, g), [])
        if cnt[b] >= 3:
            hulls[(p, o, g)].append(polys[b])
    filled = [np.concatenate(polys) for polys in hulls.values() if polys]
    hull_of = iter(_convex_hulls(filled))
    per_piece: dict[tuple[int, int], list[NDArray[np.float64]] | None] = {}
    for (p, o, _g), polys in hulls.items():
        key = (p, o)
        hull = next(hull_of) if polys else None
        if per_piece.get(key, []) is None:
            continue
        if hull is None:
            per_piece[key] = None
            continue
        if len(hull) < 3:
            per_piece[key] = None
            continue
        per_piece.setdefault(key, []).append(hull)
    # eq. 39: intersection over the groups l
    items = [(key, hs) for key, hs in per_piece.items() if hs]
    if kernel_enabled():  # all pairs in one compiled call: the first hull cut by the others' edges
        cut = clip_polygons([hs[0] for _, hs in items],
                            [_edge_halfplanes(hs[1:]) for _, hs in items])
    else:
        cut = [_intersect(hs) for _, hs in items]
    keep = [i for i, poly in enumerate(cut) if len(poly) >= 3]
    for i, poly in zip(keep, _convex_hulls([np.array(cut[i]) for i in keep]), strict=True):
        n, fi = pairs[items[i][0][0]]
        if len(poly) >= 3 and _area(poly) > TOL.patch_area * faces[fi].area:
            out.setdefault((n, fi), []).append(poly)
    return out


def _certify(
    family: Family, obj: ObjectMesh, n: int,
    cells: list[tuple[int, int, int, NDArray[np.float64]]],
    faces: list[PlanarFace], depth: int, margin: float, stats: MembershipStats,
) -> list[tuple[int, int, int, NDArray[np.float64], int]]:
    """Certified pieces of triangles ``(face, triangle k of the face, piece id, (3, 2) uv)``.

    Each uv triangle is lifted onto the mesh triangle ``k`` it lies over
    (:func:`lift`) and certified there with that triangle's own normal: the
    decision is about points of the real surface. Returns ``(face, k, piece id,
    uv triangle, level)`` for every triangle certified whole, ``level`` the
    number of splits it took.
    """
    union, groups = family.constraints(n)
    nrm = family.hull.normals[union]
    bnd = family.acceptance[union]
    kept: list[tuple[int, int, int, NDArray[np.float64], int]] = []
    level = 0
    while cells and level <= depth:
        tri_uv = np.stack([t for _, _, _, t in cells])  # (C, 3, 2)
        mesh_tri = np.array([faces[f].triangles[k] for f, k, _, _ in cells])
        base = np.stack([faces[f].tri_uv[k] for f, k, _, _ in cells])
        pos = lift_batch(base, obj.vertices[obj.faces[mesh_tri]], tri_uv)
        nor = np.repeat(obj.face_normals[mesh_tri], 3, axis=0)
        y = family.candidate_wrenches(n, pos.reshape(-1, 3), nor)
        status = decide_cells(y.reshape(len(cells), 3, *y.shape[1:]), nrm, bnd, groups, 0.0,
                              margin)
        stats.candidates += len(cells)
        stats.by_cells += len(cells)
        stats.accepted_fast += int((status == 1).sum())
        stats.rejected_fast += int((status != 1).sum())
        nxt = []
        for (f, k, pid, t), s in zip(cells, status.tolist(), strict=True):
            if s == 1:
                kept.append((f, k, pid, t, level))
            elif s == 0 and level < depth:
                m01, m12, m20 = (t[0] + t[1]) / 2, (t[1] + t[2]) / 2, (t[2] + t[0]) / 2
                nxt += [(f, k, pid, np.stack(q)) for q in ((t[0], m01, m20), (m01, t[1], m12),
                                                            (m20, m12, t[2]), (m01, m12, m20))]
        cells = nxt
        level += 1
    return kept


def _on_triangles(
    polys: list[tuple[int, NDArray[np.float64]]], faces: list[PlanarFace],
) -> list[tuple[int, int, NDArray[np.float64]]]:
    """Split face polygons (uv) by the face's triangles: ``(face, triangle k, uv polygon)``."""
    out = []
    for fi, poly in polys:
        face = faces[fi]
        if len(face.triangles) == 1:
            out.append((fi, 0, poly))
            continue
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        tlo, thi = face.tri_uv.min(axis=1), face.tri_uv.max(axis=1)
        near = np.flatnonzero(np.all(tlo <= hi, axis=1) & np.all(thi >= lo, axis=1))
        for k in near.tolist():
            q = _intersect([poly, _ccw(face.tri_uv[k])])
            if len(q) < 3:
                continue
            q = _convex_hull(np.array(q))
            if len(q) >= 3 and _area(q) > TOL.patch_area * face.area:
                out.append((fi, k, q))
    return out


def _patch(obj: ObjectMesh, faces: list[PlanarFace], f: int, k: int,
           uv: NDArray[np.float64]) -> Patch:
    """A patch on mesh triangle ``k`` of face ``f``: the uv polygon lifted, the triangle's normal."""
    face = faces[f]
    poly = lift(face, obj, k, uv)
    return Patch(f, obj.face_normals[face.triangles[k]], poly, _area3d(poly))


def project_regions(
    family: Family,
    obj: ObjectMesh,
    wrench_samples_count: int | None = None,
    construction: str = "certified",
    depth: int = DEFAULT_DEPTH,
    points: int = 2000,
    seed: int = 0,
    progress: Any = None,
    connected: bool = False,
) -> dict:
    """Regions of ``family`` on the planar faces of ``obj`` (already in the example's frame).

    Parameters
    ----------
    family : Family
        Its example must be a :class:`~exgrasp.grasp.Grasp` (3-D contacts).
    obj : ObjectMesh
    wrench_samples_count : int, optional
        ``J``, samples on the friction pyramid's boundary (default: its edges).
    construction : {"certified", "hull"}
        See the module docstring; only ``"certified"`` guarantees every point.
    depth : int
        Splits of an undecided triangle before it is dropped (``certified``).
    points : int
        Area-uniform points drawn from each region's patches (for drawing grasps).
    seed : int
        Seed of those points.
    progress : callable, optional
        Called with the number of contacts done.
    connected : bool
        Keep per contact only the touching patches connected to the example's
        contact (:mod:`exgrasp.regions.connected`).

    Returns
    -------
    dict
        Fields of :class:`~exgrasp.regions.Regions`: positions, normals,
        weights, members (the drawn points), params, stats, extra (``patches``,
        ``areas``, ``hull_areas``).
    """
    if not isinstance(family.example, Grasp):
        raise InputError("--method project: needs a 3-D grasp example (contacts with 3-D normals)")
    if construction not in CONSTRUCTIONS:
        raise InputError(f"construction: expected one of {', '.join(CONSTRUCTIONS)}, got "
                         f"{construction!r}")
    if isinstance(depth, bool) or not isinstance(depth, (int, np.integer)) or depth < 0:
        raise InputError(f"depth: expected an integer >= 0, got {depth!r}")
    stats = MembershipStats()
    margin = TOL.membership * family.hull.scale
    with single_threaded_blas():
        faces, split = planar_faces_split(obj)
        bounds_h = family.acceptance + 2.0 * margin
        n_contacts = family.n_contacts
        patches: list[list[Patch]] = [[] for _ in range(n_contacts)]
        hull_areas = np.zeros(n_contacts)
        candidates = _candidate_faces(family, faces, margin)
        alphas = [wrench_samples(m, wrench_samples_count) for m in family.example.models]
        pairs = [(n, fi) for n in range(n_contacts) for fi in candidates[n]]
        found = _hull_patches(family, pairs, faces, alphas, bounds_h)
        for n in range(n_contacts):
            polys = [(fi, poly) for fi in candidates[n] for poly in found.get((n, fi), [])]
            hull_areas[n] = sum(_area(p) for _, p in polys)
            pieces = _on_triangles(polys, faces)
            if construction == "hull":
                patches[n] = [_patch(obj, faces, f, k, p) for f, k, p in pieces]
            else:
                tris = [(f, k, i, t) for i, (f, k, p) in enumerate(pieces) for t in _fan(p)]
                kept = _certify(family, obj, n, tris, faces, int(depth), margin, stats)
                patches[n] = _merge_kept(pieces, kept, faces, obj)
            if progress is not None:
                progress(n + 1)
    reasons: list[str | None] = []
    if connected:
        from .connected import connected_patches, land

        landing = land(family.example.positions, obj)
        for n in range(n_contacts):
            keep, why = connected_patches([p.polygon for p in patches[n]], landing.points[n],
                                          bool(landing.on_object[n]), landing.diagonal)
            patches[n] = [p for p, k in zip(patches[n], keep, strict=True) if k]
            reasons.append(why)
    areas = np.array([sum(p.area for p in ps) for ps in patches])
    positions, normals, owner = _draw_points(patches, int(points), int(seed))
    members = np.zeros((n_contacts, len(positions)), dtype=bool)
    members[owner, np.arange(len(positions))] = True
    weights = np.zeros(len(positions))
    for n in range(n_contacts):
        m = owner == n
        if m.any():
            weights[m] = areas[n] / m.sum()
    for a in (positions, normals, weights, members):
        a.flags.writeable = False
    params = {"samples": int(len(positions)), "seed": int(seed),
              "wrench_samples": int(len(wrench_samples(family.example.models[0],
                                                      wrench_samples_count))),
              "construction": construction, "depth": int(depth), "faces": len(faces),
              "faces_split": int(split), "points_per_region": int(points)}
    if connected:
        params["connected"] = {
            "rule": "touching patches", "landing_distance": [float(d) for d in landing.distance],
            "on_object": [bool(b) for b in landing.on_object], "empty_reasons": reasons}
    if split:
        params["note"] = (f"{split} group(s) of nearly coplanar triangles were curved (beyond "
                          f"the planarity tolerances) and were split into planar faces")
    extra = {"patches": [[p.to_dict() for p in ps] for ps in patches],
             "areas": areas.tolist(), "hull_areas": hull_areas.tolist()}
    return {"positions": positions, "normals": normals, "weights": weights,
            "members": members, "params": params, "stats": stats, "extra": extra}


def _candidate_faces(family: Family, faces: list[PlanarFace], margin: float) -> list[list[int]]:
    """For each contact, the faces not rejected whole by one facet (exact, at the corners)."""
    cells = [(f.index, o) for f in faces for o in f.outlines]
    out: list[list[int]] = []
    if not cells:
        return [[] for _ in range(family.n_contacts)]
    # a facet that fails at every corner of a convex outline fails on all of it. The corners
    # are stacked without padding (a cap of a fine cylinder has an outline of 1000 corners,
    # its sides 4 each), and the maximum over each outline's corners is a reduceat.
    pos = np.concatenate([faces[fi].to_3d(o) for fi, o in cells])
    nor = np.concatenate([np.repeat(faces[fi].normal[None], len(o), axis=0) for fi, o in cells])
    starts = np.cumsum([0] + [len(o) for _, o in cells[:-1]])
    owner = np.array([fi for fi, _ in cells])
    acceptance = family.acceptance
    for n in range(family.n_contacts):
        union, _ = family.constraints(n)
        y = family.candidate_wrenches(n, pos, nor)  # (P, L, D)
        if kernel_enabled():
            status = ~rejected_whole(y, starts, family.hull.normals[union], acceptance[union],
                                     -margin)
        else:
            status = _reject_only(y, starts, family.hull.normals[union], acceptance[union],
                                  margin)
        out.append(sorted(set(owner[status].tolist())))
    return out


def _reject_only(corner_wrenches, starts, normals, bounds, margin) -> NDArray[np.bool_]:
    """Cells (corners ``corner_wrenches[starts[c]:starts[c + 1]]``, shape (P, L, D)) that no
    single facet rejects at all corners (kept = True)."""
    p_all, big_l, _ = corner_wrenches.shape
    best = np.empty((p_all, len(bounds)))
    chunk = max(1, int(2**21 // (8 * big_l * max(1, len(bounds)))))
    for start in range(0, p_all, chunk):
        w = corner_wrenches[start : start + chunk]
        best[start : start + chunk] = np.matmul(w, normals.T).max(axis=1) - bounds  # (p, U)
    per_cell = np.maximum.reduceat(best, starts, axis=0)  # (C, U)
    return ~(per_cell < -margin).any(axis=1)


def _merge_kept(pieces, kept, faces: list[PlanarFace], obj: ObjectMesh) -> list[Patch]:
    """Patches from certified triangles: the whole piece when all its fan triangles passed at once."""
    whole = np.zeros(len(pieces), dtype=np.int64)
    for _, _, pid, _, level in kept:
        if level == 0:
            whole[pid] += 1
    full = [whole[i] == len(_fan(p)) for i, (_, _, p) in enumerate(pieces)]
    out = [_patch(obj, faces, f, k, p) for i, (f, k, p) in enumerate(pieces) if full[i]]
    for f, k, pid, t, _ in kept:
        if not full[pid]:
            out.append(_patch(obj, faces, f, k, _ccw(t)))
    return out


def _draw_points(patches: list[list[Patch]], count: int, seed: int):
    """``count`` area-uniform points from each region's patches (positions, normals, owner)."""
    rng = np.random.default_rng(seed)
    pos, nor, own = [], [], []
    for n, ps in enumerate(patches):
        tris, tn = [], []
        for p in ps:
            poly = p.polygon
            for k in range(1, len(poly) - 1):
                tris.append(np.stack([poly[0], poly[k], poly[k + 1]]))
                tn.append(p.normal)
        if not tris or count <= 0:
            continue
        tri = np.stack(tris)
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        if area.sum() <= 0:
            continue
        pick = rng.choice(len(tri), size=count, p=area / area.sum())
        uv = rng.random((count, 2))
        flip = uv.sum(axis=1) > 1
        uv[flip] = 1 - uv[flip]
        t = tri[pick]
        pos.append(t[:, 0] + uv[:, :1] * (t[:, 1] - t[:, 0]) + uv[:, 1:] * (t[:, 2] - t[:, 0]))
        nor.append(np.asarray(tn)[pick])
        own.append(np.full(count, n))
    if not pos:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    return np.concatenate(pos), np.concatenate(nor), np.concatenate(own)

"""Connected regions: per contact, the part of ``W_n`` a hand can slide in from the example.

The rule (``--connected``), for contact ``n`` with example contact ``c_n``:

1. ``c_n`` *lands* at the closest point ``p_n`` of the object's surface (the
   object placed as for every method: centre of mass on the example's),
   ``d_n = |p_n - c_n|``. With ``D`` the diagonal of the object's bounding
   box: ``d_n > TOL.landing_far * D`` is an input error naming the contact
   and the distance.
2. ``d_n <= TOL.landing_on * D``: the example is on this object. The seed is
   the candidate nearest to ``p_n`` (a vertex or an area sample), or, with
   ``--method project``, every certified patch within ``TOL.touch * D`` of
   ``p_n``. The region is the connected component of ``W_n`` that holds the
   seed; a seed outside ``W_n`` gives an *empty* region, with that reason
   (not an error).
3. Otherwise the example is cross-object: the region is the component of the
   member of ``W_n`` nearest to ``p_n`` (the patch nearest to ``p_n`` with
   ``--method project``): the component nearest to where the contact lands.
   It is empty only when ``W_n`` is.

Connectivity: mesh edges for vertices, a radius graph for area samples
(:mod:`exgrasp.regions.grow`), patches that touch (within ``TOL.touch * D``)
for projection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import connected_components

from ..errors import InputError
from ..mesh.closest import closest_on_triangles
from ..mesh.objects import ObjectMesh
from ..tol import TOL
from .grow import component_of
from .land_kernel import (
    exact_test_compiled,
    face_reach,
    first_corners,
    land_points,
    landing_compiled,
    near_faces,
    nearest_rows,
)

_LAND_BLOCK = 2**20
"""(contact x triangle) and (contact x vertex) pairs bounded at once while landing."""
SEED_OUTSIDE = "seed outside W_n"
EMPTY = "W_n is empty"


@dataclass(frozen=True)
class Landing:
    """Where the example's contacts land on an object.

    Attributes
    ----------
    points : ndarray, shape (N, 3)
        ``p_n``, the closest surface points (m).
    distance : ndarray, shape (N,)
        ``d_n`` (m).
    on_object : ndarray of bool, shape (N,)
        ``d_n <= TOL.landing_on * D``.
    diagonal : float
        ``D`` (m).
    """

    points: NDArray[np.float64]
    distance: NDArray[np.float64]
    on_object: NDArray[np.bool_]
    diagonal: float


def land(contacts: NDArray[np.float64], obj: ObjectMesh) -> Landing:
    """Land the example contacts ``contacts`` (N, 3) on ``obj`` (rule 1 of the module).

    Raises
    ------
    InputError
        A contact farther than ``TOL.landing_far * D`` from the surface.
    """
    contacts = np.asarray(contacts, dtype=np.float64)
    lo, hi = obj.bounds
    diagonal = float(np.linalg.norm(hi - lo))
    points, distance = _closest(obj, contacts)
    far = distance > TOL.landing_far * diagonal
    if np.any(far):
        n = int(np.flatnonzero(far)[0])
        raise InputError(
            f"{obj.source}: --connected: example contact {n} lands {distance[n]:.6g} m from the "
            f"object's surface, more than {TOL.landing_far:g} x its bounding-box diagonal "
            f"({TOL.landing_far * diagonal:.6g} m); place the object or the example so they meet")
    return Landing(points, distance, distance <= TOL.landing_on * diagonal, diagonal)


def _closest(obj: ObjectMesh, contacts: NDArray[np.float64]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`~exgrasp.mesh.closest.closest_points` of ``contacts`` on ``obj``, testing only
    the triangles that can win.

    With ``u`` the distance from a contact to the nearest vertex of any face (a
    point of the surface), a triangle holds a point within ``u`` only if each of
    its corners lies within ``u + e_f`` of the contact, ``e_f`` its longest edge
    (every point of a triangle is within ``e_f`` of each corner). The exact test
    runs only on the triangles that pass, found from the distances to the
    vertices alone: by the compiled loops of :mod:`~exgrasp.regions.land_kernel`
    where they run, else in numpy, first with the longest edge of the mesh (a
    bit per contact and vertex, so a triangle's three corners are one ``&``),
    then with the triangle's own. Same answer, in the same order: every
    triangle of least distance is kept, and the first of them wins. In numpy
    the squared distances come from one product, ``|v|^2 - 2 v.c + |c|^2``,
    widened by a bound on its rounding (``16 eps (|v| + |c|)^2``), and the
    thresholds by ``64 eps`` relative, so the kept triangles include every one
    that can win. The compiled path prunes and runs the exact test in one loop
    (:func:`~exgrasp.regions.land_kernel.land_points`, the same arithmetic as
    :func:`_least`, where :func:`~exgrasp.regions.land_kernel.einsum_agrees`), and
    keeps each face's longest edge on the mesh
    (:meth:`~exgrasp.mesh.objects.ObjectMesh.derived`: the first landing on a mesh
    pays for it).
    """
    v, f = obj.vertices, obj.faces
    if landing_compiled():
        reach = obj.derived("connected.face_reach", lambda: _frozen(face_reach(v, f)))
        if exact_test_compiled():
            corners = obj.derived("connected.first_corners",
                                  lambda: _frozen(first_corners(f, len(v))),
                                  translation_invariant=True)
            return land_points(v, f, reach, contacts, corners)
        who, maybe = near_faces(v, f, reach, contacts)
        return _least(v, f, contacts, who, maybe)
    eps = np.finfo(np.float64).eps
    ft = np.ascontiguousarray(f.T)  # (3, F); np.take on rows is far faster than v[f]
    vt = np.ascontiguousarray(v.T)  # (3, V)
    corner = [np.take(vt, ft[i], axis=1) for i in range(3)]  # (3, F) each
    edge2 = np.zeros(len(f))  # each triangle's longest edge, squared
    for i, j in ((0, 1), (1, 2), (2, 0)):
        e = corner[j] - corner[i]
        e *= e
        np.maximum(edge2, e[0] + e[1] + e[2], out=edge2)
    widen = 1.0 + 64 * eps
    longest_all = float(np.sqrt(edge2.max())) * widen
    used = np.bincount(ft.reshape(-1), minlength=len(v)) > 0  # a vertex of no face is off the surface
    v_sq = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]
    v_max = float(np.sqrt(v_sq.max()))
    points = np.zeros_like(contacts)
    distance = np.zeros(len(contacts))
    step = max(1, min(8, _LAND_BLOCK // max(1, len(f) + len(v))))  # 8 contacts: a byte a vertex
    bit = (1 << np.arange(step)).astype(np.uint8)
    for lo in range(0, len(contacts), step):
        c = contacts[lo : lo + step]  # (k, 3): the bounds of k contacts at once
        k = len(c)
        k_sq = np.einsum("ki,ki->k", c, c)
        sq = v_sq[None, :] - 2.0 * (c @ vt) + k_sq[:, None]  # (k, V)
        err = 16 * eps * (v_max + np.sqrt(k_sq)) ** 2  # (k,): bounds the rounding of sq
        least_sq = (sq.min(axis=1) if used.all() else np.where(used[None, :], sq, np.inf).min(axis=1))
        upper = np.sqrt(least_sq + err)  # >= the distance to the nearest vertex on the surface
        reach = (upper + longest_all) * widen  # (k,)
        code = bit[:k] @ (sq <= (reach**2 + err)[:, None]).astype(np.uint8)  # (V,): a bit a contact
        whole = np.take(code, ft[0]) & np.take(code, ft[1]) & np.take(code, ft[2])  # (F,)
        faces = np.flatnonzero(whole)
        # (contact, triangle) pairs, by contact, faces ascending within each
        who, j = np.nonzero(whole[faces][None, :] & bit[:k, None])
        maybe = faces[j]
        # then each triangle's own longest edge
        corner_sq = np.maximum(np.maximum(sq[who, ft[0, maybe]], sq[who, ft[1, maybe]]),
                               sq[who, ft[2, maybe]])
        far = np.sqrt(np.maximum(corner_sq - err[who], 0.0))  # <= the farthest corner's distance
        keep = far <= (upper[who] + np.sqrt(edge2[maybe]) * widen) * widen
        points[lo : lo + k], distance[lo : lo + k] = _least(v, f, c, who[keep], maybe[keep])
    return points, distance


def _frozen(arrays: tuple) -> tuple:
    """``arrays`` with each of its arrays made read-only (kept on a mesh)."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return arrays


def _least(v: NDArray[np.float64], f: NDArray[np.int64], c: NDArray[np.float64],
           who: NDArray[np.int64], maybe: NDArray[np.int64]
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The exact test on (contact ``who``, triangle ``maybe``) pairs (by contact, faces
    ascending; every contact has one), in one call; per contact the first pair of least
    distance (as :func:`~exgrasp.mesh.closest.closest_points`): points (k, 3), distances (k,)."""
    t = v[f[maybe]]
    q = closest_on_triangles(c[who], t[:, 0], t[:, 1], t[:, 2])
    d = np.linalg.norm(q - c[who], axis=1)
    k = len(c)
    start = np.searchsorted(who, np.arange(k))
    least = np.minimum.reduceat(d, start)
    hit = np.flatnonzero(d == least[who])
    best = hit[np.searchsorted(who[hit], np.arange(k))]
    return q[best], d[best]


def distances(positions: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|positions_s - points_k|`` (m), shape (K, S), for positions (S, d) and points (K, d).

    The arithmetic of ``np.linalg.norm(positions - point, axis=1)`` (the squares
    summed in coordinate order, then the root), so the same numbers, but on
    coordinate rows: several times faster for a few points.
    """
    pt = np.ascontiguousarray(np.asarray(positions, dtype=np.float64).T)  # (d, S)
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))  # (K, d)
    total = None
    for i in range(pt.shape[0]):
        d = pt[i][None, :] - pts[:, i, None]
        d *= d
        total = d if total is None else total + d
    if total is None:
        return np.zeros((len(pts), pt.shape[1]))
    return np.sqrt(total)


def nearest(positions: NDArray[np.float64], point: NDArray[np.float64]) -> int:
    """Index of the candidate nearest to ``point`` (the first of equal distance)."""
    return int(np.argmin(distances(positions, point)[0]))


def nearest_each(positions: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.int64]:
    """:func:`nearest` of each of ``points`` (K, d) at once, shape (K,).

    By the compiled loop :func:`~exgrasp.regions.land_kernel.nearest_rows` where it
    runs (:func:`~exgrasp.regions.land_kernel.landing_compiled`; the same distances,
    so the same indices), else ``argmin`` of :func:`distances`.
    """
    if landing_compiled():
        return nearest_rows(positions, points)
    return np.argmin(distances(positions, points), axis=1).astype(np.int64)


def by_distance(positions: NDArray[np.float64], point: NDArray[np.float64]) -> NDArray[np.int64]:
    """Candidates ordered by distance to ``point`` (stable: equal distances by index)."""
    return np.argsort(distances(positions, point)[0], kind="stable").astype(np.int64)


def connected_members(
    members: NDArray[np.bool_], adjacency: sp.csr_matrix, positions: NDArray[np.float64],
    landing: Landing,
) -> tuple[NDArray[np.bool_], list[int | None], list[str | None]]:
    """The connected regions out of an answer decided for every candidate.

    Parameters
    ----------
    members : ndarray of bool, shape (N, S)
    adjacency : scipy.sparse.csr_matrix, shape (S, S)
    positions : ndarray, shape (S, 3)
    landing : Landing

    Returns
    -------
    members : ndarray of bool, shape (N, S)
        Only each region's seed component.
    seeds : list of int or None
        The seed candidate of each contact (None when ``W_n`` is empty off the object).
    reasons : list of str or None
        Why a region is empty (:data:`SEED_OUTSIDE`, :data:`EMPTY`), else None.
    """
    out = np.zeros_like(members, dtype=bool)
    seeds: list[int | None] = []
    reasons: list[str | None] = []
    closest = nearest_each(positions, landing.points)
    for n in range(members.shape[0]):
        if landing.on_object[n]:
            seed: int | None = int(closest[n])
        else:
            inside = np.flatnonzero(members[n])
            seed = (int(inside[nearest(positions[inside], landing.points[n])])
                    if len(inside) else None)
        seeds.append(seed)
        if seed is None:
            reasons.append(EMPTY)
            continue
        out[n] = component_of(adjacency, members[n], seed)
        reasons.append(None if out[n, seed] else SEED_OUTSIDE)
    return out, seeds, reasons


# --------------------------------------------------------------------------- patches


def polygon_distance(points: NDArray[np.float64], polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance (m) of each point (K, 3) from a planar convex polygon (m, 3), m >= 3."""
    points = np.atleast_2d(points)
    poly = np.asarray(polygon, dtype=np.float64)
    centre = poly.mean(axis=0)
    nrm = np.cross(poly - centre, np.roll(poly, -1, axis=0) - centre).sum(axis=0)
    length = np.linalg.norm(nrm)
    a, b = poly, np.roll(poly, -1, axis=0)
    # to each edge segment
    ab = b - a  # (m, 3)
    ap = points[:, None, :] - a[None]  # (K, m, 3)
    t = np.clip(np.einsum("kmi,mi->km", ap, ab) / np.maximum(np.einsum("mi,mi->m", ab, ab),
                                                             np.finfo(float).tiny), 0.0, 1.0)
    to_edge = np.linalg.norm(ap - t[..., None] * ab[None], axis=2).min(axis=1)
    if length == 0.0:
        return to_edge
    nrm = nrm / length
    # inside the polygon's prism: every edge sees the point on its left (counter-clockwise about nrm)
    side = np.einsum("kmi,mi->km", np.cross(ab[None], ap), np.broadcast_to(nrm, ab.shape))
    inside = np.all(side >= 0.0, axis=1) | np.all(side <= 0.0, axis=1)
    plane = np.abs((points - centre) @ nrm)
    return np.where(inside, plane, to_edge)


def patch_adjacency(polygons: list[NDArray[np.float64]], tol: float) -> sp.csr_matrix:
    """Patches (convex polygons) that touch: a corner of one within ``tol`` (m) of the other."""
    p = len(polygons)
    if p == 0:
        return sp.csr_matrix((0, 0), dtype=np.int8)
    lo = np.array([q.min(axis=0) for q in polygons]) - tol
    hi = np.array([q.max(axis=0) for q in polygons]) + tol
    overlap = np.all((lo[:, None, :] <= hi[None, :, :]) & (lo[None, :, :] <= hi[:, None, :]), axis=2)
    i, j = np.nonzero(np.triu(overlap, k=1))
    keep = [k for k in range(len(i))
            if polygon_distance(polygons[i[k]], polygons[j[k]]).min() <= tol
            or polygon_distance(polygons[j[k]], polygons[i[k]]).min() <= tol]
    ii, jj = i[keep], j[keep]
    data = np.ones(2 * len(ii), dtype=np.int8)
    return sp.csr_matrix((data, (np.concatenate([ii, jj]), np.concatenate([jj, ii]))),
                         shape=(p, p))


def connected_patches(polygons: list[NDArray[np.float64]], point: NDArray[np.float64],
                      on_object: bool, diagonal: float) -> tuple[NDArray[np.bool_], str | None]:
    """Which patches of one region to keep (rules 2 and 3 with patches), and why none.

    Returns
    -------
    keep : ndarray of bool, shape (P,)
    reason : str or None
    """
    keep = np.zeros(len(polygons), dtype=bool)
    if not polygons:
        return keep, (SEED_OUTSIDE if on_object else EMPTY)
    tol = TOL.touch * diagonal
    dist = np.array([float(polygon_distance(point, q)[0]) for q in polygons])
    seeds = np.flatnonzero(dist <= tol) if on_object else np.array([int(np.argmin(dist))])
    if not len(seeds):
        return keep, SEED_OUTSIDE
    _, label = connected_components(patch_adjacency(polygons, tol), directed=False)
    keep = np.isin(label, label[seeds])
    return keep, None


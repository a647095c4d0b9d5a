"""Planar faces of a mesh: groups of triangles that are truly coplanar.

trimesh's ``facets`` merge adjacent triangles whose dihedral angle is below
about 0.4 degrees, transitively, so a finely tessellated curve (a fillet, the
side of a cylinder with 900 sections) comes out as one "facet" whose triangle
normals run through 90 degrees or more. A face here is a group of adjacent
triangles that passes the planarity rule of :func:`is_planar`:

* every vertex of every triangle lies within ``TOL.plane_distance * size`` of
  the face's plane (``size``: the diagonal of the mesh's bounding box), and
* every triangle normal lies within ``TOL.plane_angle`` (radians) of the face
  normal (the area-weighted mean of the triangle normals).

A trimesh facet that fails is split (:func:`split_planar`) by growing regions
of adjacent triangles from the largest one, each within half the tolerances of
its seed triangle's plane; a grown piece that still fails the rule against its
own mean plane falls back to single triangles. A triangle alone is always a
face.

The tolerance decides only where the projection of eqs. 36-39 is computed, not
what is certified: :mod:`exgrasp.regions.project` certifies every patch on the
mesh's own triangles with their own normals (see ``docs/projection.md``).
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from ..tol import TOL


def mesh_size(vertices: NDArray[np.float64]) -> float:
    """Diagonal of the axis-aligned bounding box of ``vertices`` (V, 3), m."""
    v = np.asarray(vertices, dtype=np.float64)
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))


def face_plane(
    normals: NDArray[np.float64], areas: NDArray[np.float64], corners: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """Area-weighted unit normal ``f`` (3,) and offset ``d`` (``f . x = d``) of triangles.

    ``normals`` (T, 3) unit, ``areas`` (T,) m^2, ``corners`` (T, 3, 3) m.
    """
    f = (normals * areas[:, None]).sum(axis=0)
    f = f / np.linalg.norm(f)
    centroid = (corners.mean(axis=1) * areas[:, None]).sum(axis=0) / areas.sum()
    return f, float(f @ centroid)


def plane_deviation(
    normals: NDArray[np.float64], corners: NDArray[np.float64],
    f: NDArray[np.float64], d: float,
) -> tuple[float, float]:
    """Largest vertex distance to the plane ``f . x = d`` (m) and triangle-normal angle to ``f`` (rad)."""
    dist = float(np.abs(corners.reshape(-1, 3) @ f - d).max())
    cosang = np.clip(normals @ f, -1.0, 1.0)
    # the angle from the cross product is accurate for tiny angles, arccos is not
    sinang = np.linalg.norm(np.cross(normals, f), axis=1)
    ang = float(np.where(cosang > 0, np.arcsin(np.clip(sinang, 0.0, 1.0)),
                         np.pi - np.arcsin(np.clip(sinang, 0.0, 1.0))).max())
    return dist, ang


def is_planar(
    normals: NDArray[np.float64], areas: NDArray[np.float64], corners: NDArray[np.float64],
    size: float,
) -> bool:
    """The planarity rule (module docstring).

    ``normals`` (T, 3) unit, ``areas`` (T,) m^2, ``corners`` (T, 3, 3) m, ``size`` m.
    """
    if len(normals) == 1:
        return True
    f, d = face_plane(normals, areas, corners)
    dist, ang = plane_deviation(normals, corners, f, d)
    return dist <= TOL.plane_distance * size and ang <= TOL.plane_angle


def _neighbours(adjacency: NDArray[np.int64], members: NDArray[np.int64]) -> dict[int, list[int]]:
    """Adjacency lists restricted to ``members``, from trimesh's ``face_adjacency`` pairs (E, 2)."""
    inside = set(members.tolist())
    out: dict[int, list[int]] = {int(t): [] for t in members}
    for a, b in adjacency.tolist():
        if a in inside and b in inside:
            out[a].append(b)
            out[b].append(a)
    return out


def split_planar(
    group: NDArray[np.int64], vertices: NDArray[np.float64], faces: NDArray[np.int64],
    normals: NDArray[np.float64], areas: NDArray[np.float64], adjacency: NDArray[np.int64],
    size: float,
) -> list[NDArray[np.int64]]:
    """Split a group of adjacent triangles (indices into ``faces``) into planar pieces.

    Region growing from the largest unassigned triangle: a neighbour joins when
    its normal is within ``TOL.plane_angle / 2`` of the seed's and its vertices
    are within ``TOL.plane_distance * size / 2`` of the seed's plane. A piece that
    then fails :func:`is_planar` becomes single triangles. Returns the pieces.
    """
    group = np.asarray(group, dtype=np.int64)
    nbr = _neighbours(adjacency, group)
    left = set(group.tolist())
    order = group[np.argsort(-areas[group], kind="stable")]
    half_d = 0.5 * TOL.plane_distance * size
    half_a = 0.5 * TOL.plane_angle
    pieces: list[NDArray[np.int64]] = []
    for seed in order.tolist():
        if seed not in left:
            continue
        left.discard(seed)
        fs = normals[seed]
        ds = float(fs @ vertices[faces[seed, 0]])
        piece = [seed]
        queue = deque([seed])
        while queue:
            t = queue.popleft()
            for u in nbr[t]:
                if u not in left:
                    continue
                if np.linalg.norm(np.cross(normals[u], fs)) > half_a or normals[u] @ fs <= 0:
                    continue
                if np.abs(vertices[faces[u]] @ fs - ds).max() > half_d:
                    continue
                left.discard(u)
                piece.append(u)
                queue.append(u)
        tris = np.array(sorted(piece), dtype=np.int64)
        if is_planar(normals[tris], areas[tris], vertices[faces[tris]], size):
            pieces.append(tris)
        else:
            pieces += [np.array([t], dtype=np.int64) for t in tris.tolist()]
    return pieces


def planar_groups(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], normals: NDArray[np.float64],
    areas: NDArray[np.float64], candidates: list[NDArray[np.int64]],
    adjacency: NDArray[np.int64],
) -> tuple[list[NDArray[np.int64]], int]:
    """Planar faces from candidate groups (trimesh facets): every triangle of positive area in one.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
    faces : ndarray of int, shape (F, 3)
    normals : ndarray, shape (F, 3)
        Unit triangle normals.
    areas : ndarray, shape (F,)
    candidates : list of ndarray of int
        Groups of adjacent, nearly coplanar triangles (may be curved).
    adjacency : ndarray of int, shape (E, 2)
        Pairs of triangles sharing an edge.

    Returns
    -------
    groups : list of ndarray of int
        Sorted by their smallest triangle; triangles of zero area are left out.
    split : int
        How many candidate groups failed the planarity rule and were split.
    """
    size = mesh_size(vertices)
    used = np.zeros(len(faces), dtype=bool)
    out: list[NDArray[np.int64]] = []
    split = 0
    for g in candidates:
        g = np.asarray(g, dtype=np.int64)
        used[g] = True
        g = g[areas[g] > 0]
        if not len(g):
            continue
        if is_planar(normals[g], areas[g], vertices[faces[g]], size):
            out.append(np.sort(g))
        else:
            split += 1
            out += split_planar(g, vertices, faces, normals, areas, adjacency, size)
    out += [np.array([i], dtype=np.int64) for i in np.flatnonzero(~used & (areas > 0))]
    out.sort(key=lambda g: int(g.min()))
    return out, split

"""Closest points on a triangle mesh, on plain arrays.

For a few query points (the example's contacts) against every triangle, in
numpy: the classic region test of Ericson, *Real-Time Collision Detection*,
sec. 5.1.5, vectorised over (points x triangles) in chunks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

_CHUNK = 1 << 18
"""(points x triangles) pairs evaluated at once."""


def closest_on_triangles(
    points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64],
    c: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Closest point of each triangle ``(a, b, c)`` to each point, pairwise.

    Parameters
    ----------
    points, a, b, c : ndarray, shape (K, 3)
        Row ``k`` pairs point ``k`` with triangle ``(a_k, b_k, c_k)`` (m).

    Returns
    -------
    ndarray, shape (K, 3)
        The closest point of triangle ``k`` to point ``k`` (m).
    """
    ab, ac, ap = b - a, c - a, points - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = points - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = points - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v_in = np.where(denom != 0, vb / denom, 0.0)
        w_in = np.where(denom != 0, vc / denom, 0.0)
        out = a + v_in[:, None] * ab + w_in[:, None] * ac  # interior
        # edges (checked before vertices, which override them)
        t_ab = np.where(d1 - d3 != 0, d1 / (d1 - d3), 0.0)
        on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out = np.where(on_ab[:, None], a + t_ab[:, None] * ab, out)
        t_ac = np.where(d2 - d6 != 0, d2 / (d2 - d6), 0.0)
        on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out = np.where(on_ac[:, None], a + t_ac[:, None] * ac, out)
        e43, e56 = d4 - d3, d5 - d6
        t_bc = np.where(e43 + e56 != 0, e43 / (e43 + e56), 0.0)
        on_bc = (va <= 0) & (e43 >= 0) & (e56 >= 0)
        out = np.where(on_bc[:, None], b + t_bc[:, None] * (c - b), out)
    out = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, out)
    out = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, out)
    return out


def closest_points(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], points: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """The point of the surface ``(vertices, faces)`` closest to each query point.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
        m.
    faces : ndarray of int, shape (F, 3), F >= 1
    points : ndarray, shape (P, 3)
        m.

    Returns
    -------
    closest : ndarray, shape (P, 3)
        m.
    distance : ndarray, shape (P,)
        ``|closest - point|``, m.
    face : ndarray of int, shape (P,)
        The triangle ``closest`` lies on (the first one of equal distance).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    f = len(faces)
    tri = vertices[faces]  # (F, 3, 3)
    closest = np.zeros_like(points)
    distance = np.full(len(points), np.inf)
    face = np.zeros(len(points), dtype=np.int64)
    step = max(1, _CHUNK // max(1, f))
    for start in range(0, len(points), step):
        p = points[start : start + step]
        k = len(p)
        q = closest_on_triangles(np.repeat(p, f, axis=0), np.tile(tri[:, 0], (k, 1)),
                                 np.tile(tri[:, 1], (k, 1)), np.tile(tri[:, 2], (k, 1)))
        q = q.reshape(k, f, 3)
        d = np.linalg.norm(q - p[:, None, :], axis=2)
        best = np.argmin(d, axis=1)
        rows = np.arange(k)
        closest[start : start + k] = q[rows, best]
        distance[start : start + k] = d[rows, best]
        face[start : start + k] = best
    return closest, distance, face

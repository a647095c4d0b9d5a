"""Array-level mesh geometry on plain ``(V, 3)`` vertices and ``(F, 3)`` faces: normals, areas, centroids."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    pass


# --------------------------------------------------------------------------------------
# Array-level geometry
# --------------------------------------------------------------------------------------


def face_geometry(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit normals and areas of triangles.

    Parameters
    ----------
    vertices : (V, 3) float64 array
        Vertex positions, m.
    faces : (F, 3) int64 array
        Vertex indices of each triangle; the normal follows the right-hand rule.

    Returns
    -------
    normals : (F, 3) float64 array
        Unit normals ``(b - a) x (c - a) / |...|``; zero rows for zero-area faces.
    areas : (F,) float64 array
        Triangle areas, m^2.
    """
    a = vertices[faces[:, 0]]
    cross = np.cross(vertices[faces[:, 1]] - a, vertices[faces[:, 2]] - a)
    norm = np.linalg.norm(cross, axis=1)
    normals = np.zeros_like(cross)
    ok = norm > 0.0
    normals[ok] = cross[ok] / norm[ok, None]
    return normals, 0.5 * norm


def vertex_normals(
    n_vertices: int,
    faces: NDArray[np.int64],
    face_normals: NDArray[np.float64],
    face_areas: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Area-weighted average of the normals of the faces around each vertex.

    Parameters
    ----------
    n_vertices : int
        Number of vertices V.
    faces : (F, 3) int64 array
        Triangles.
    face_normals : (F, 3) float64 array
        Unit face normals.
    face_areas : (F,) float64 array
        Face areas, m^2 (the weights).

    Returns
    -------
    (V, 3) float64 array
        Unit normals; a zero row for a vertex with no face (or whose weighted
        normals cancel exactly).
    """
    weighted = face_normals * face_areas[:, None]
    sums = np.zeros((n_vertices, 3))
    for corner in range(3):
        for axis in range(3):
            sums[:, axis] += np.bincount(
                faces[:, corner], weights=weighted[:, axis], minlength=n_vertices
            )
    norm = np.linalg.norm(sums, axis=1)
    out = np.zeros_like(sums)
    ok = norm > 0.0
    out[ok] = sums[ok] / norm[ok, None]
    return out


def signed_volumes6(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], origin: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Six times the signed volume of each tetrahedron (origin, a, b, c), and a, b, c."""
    a = vertices[faces[:, 0]] - origin
    b = vertices[faces[:, 1]] - origin
    c = vertices[faces[:, 2]] - origin
    return np.einsum("ij,ij->i", a, np.cross(b, c)), a, b, c


def volume_centroid(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[float, NDArray[np.float64]]:
    """Enclosed volume and volume centroid of a closed, consistently wound mesh.

    Uses the divergence theorem with tetrahedra from the mean vertex (which keeps
    rounding small wherever the mesh is). Only meaningful for watertight meshes.

    Parameters
    ----------
    vertices : (V, 3) float64 array
        Vertex positions, m.
    faces : (F, 3) int64 array
        Triangles, wound so that normals point outward.

    Returns
    -------
    volume : float
        Signed volume, m^3 (negative when the normals point inward).
    centroid : (3,) float64 array
        Centroid of the enclosed solid (uniform density), m; NaN when the volume is 0.
    """
    origin = vertices[np.unique(faces)].mean(axis=0)
    v6, a, b, c = signed_volumes6(vertices, faces, origin)
    total6 = float(v6.sum())
    if total6 == 0.0:
        return 0.0, np.full(3, np.nan)
    centroid = origin + (v6[:, None] * (a + b + c)).sum(axis=0) / (4.0 * total6)
    return total6 / 6.0, centroid


def surface_centroid(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Area-weighted centroid of the surface (a uniform thin shell).

    Parameters
    ----------
    vertices : (V, 3) float64 array
        Vertex positions, m.
    faces : (F, 3) int64 array
        Triangles.

    Returns
    -------
    (3,) float64 array
        Centroid, m; NaN when the total area is 0.
    """
    _, areas = face_geometry(vertices, faces)
    total = float(areas.sum())
    if total == 0.0:
        return np.full(3, np.nan)
    centers = vertices[faces].mean(axis=1)
    return (areas[:, None] * centers).sum(axis=0) / total


def readonly(a: NDArray[Any]) -> NDArray[Any]:
    """``a`` made read-only in place, and returned."""
    a.flags.writeable = False
    return a

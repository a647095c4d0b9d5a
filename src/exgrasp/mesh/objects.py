"""Objects to grasp: triangle meshes, their loading, repair and surface sampling.

An object is an :class:`ObjectMesh`: an immutable triangle mesh in metres whose face
winding gives *outward* normals, together with its center of mass. Meshes come from a
file (:func:`load_object`, any format trimesh reads: STL, OBJ, PLY, OFF, GLB/GLTF) or
from the procedurally built library (:func:`builtin_object`, listed in
:data:`BUILTIN_OBJECTS`). Contact candidates are drawn from the surface by
:func:`sample_surface` (area-uniform points) or taken at the vertices
(:func:`vertex_candidates`).

The array-level helpers (:func:`face_geometry`, :func:`vertex_normals`,
:func:`volume_centroid`, :func:`surface_centroid`) work on plain ``(V, 3)`` /
``(F, 3)`` arrays; the dataclass is a thin validated wrapper over them.

Nothing is built at import time; trimesh is imported inside the functions that need it.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ExgraspWarning, InputError

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "BUILTIN_OBJECTS",
    "MAX_FACES",
    "MAX_FILE_BYTES",
    "ObjectMesh",
    "builtin_object",
    "face_geometry",
    "load_object",
    "sample_surface",
    "surface_centroid",
    "vertex_candidates",
    "vertex_normals",
    "volume_centroid",
]

MAX_FILE_BYTES: int = 512 * 2**20
"""Largest mesh file :func:`load_object` accepts, in bytes (512 MiB)."""

MAX_FACES: int = 2_000_000
"""Most triangles :func:`load_object` accepts.

Loading and repairing takes about 1.1 kB of memory per triangle at its peak
(measured: 1.3 million triangles, 1.0-1.6 GB and 11-20 s depending on the
format), so the limit keeps a load under about 2.5 GB. Binary STL, PLY and OFF
files are refused from their header before anything is read; other formats
after parsing."""

BUILTIN_OBJECTS: dict[str, str] = {
    "octahedron": "regular octahedron, vertices 0.1 m from the center on each axis (8 faces)",
    "box": "box 0.10 x 0.08 x 0.06 m (12 faces)",
    "cylinder": "capped cylinder, radius 0.04 m, height 0.12 m, axis z, 48 segments",
    "sphere": "sphere of radius 0.05 m (icosphere, 3 subdivisions)",
    "bowl": "open hemispherical bowl, outer radius 0.1 m, wall 0.006 m, rounded rim, opening +z",
    "mug": "mug, outer radius 0.04 m, height 0.1 m, wall 0.005 m, handle on the +x side",
    "basket": "open rectangular basket 0.30 x 0.20 x 0.15 m, wall and floor 0.008 m",
}
"""Name -> one-line description of every built-in object (metres, z up)."""

_BUILTIN_PREFIX = "builtin:"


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


def _signed_volumes6(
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
    v6, a, b, c = _signed_volumes6(vertices, faces, origin)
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


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a.flags.writeable = False
    return a


# --------------------------------------------------------------------------------------
# The dataclass
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, repr=False)
class ObjectMesh:
    """An immutable triangle mesh of an object, in metres, with outward normals.

    Construction copies and validates the arrays, makes them read-only, and
    precomputes face normals, face areas and vertex normals. Equality is identity
    (``eq=False``): two meshes are not compared array by array.

    Parameters
    ----------
    vertices : (V, 3) array_like of float
        Vertex positions, m. Stored as read-only float64.
    faces : (F, 3) array_like of int
        Vertex indices of each triangle, wound so that ``(b - a) x (c - a)`` points
        out of the object. Stored as read-only int64.
    source : str
        Where the mesh came from: ``"builtin:NAME"`` or the file path as given.
    center_of_mass : (3,) array_like of float
        Center of mass, m: the volume centroid of a watertight mesh, the
        area-weighted surface centroid otherwise.
    watertight : bool
        Every edge is shared by exactly two faces that traverse it in opposite
        directions (the mesh bounds a solid).

    Attributes
    ----------
    face_normals : (F, 3) float64 array
        Unit outward face normals (zero rows for zero-area faces, which loaded and
        built-in meshes never have).
    face_areas : (F,) float64 array
        Face areas, m^2.
    area : float
        Total surface area, m^2.
    vertex_normals : (V, 3) float64 array
        Unit area-weighted vertex normals.
    bounds : (2, 3) float64 array
        Lower and upper corner of the axis-aligned bounding box, m.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    source: str
    center_of_mass: NDArray[np.float64]
    watertight: bool
    _face_normals: NDArray[np.float64] = field(init=False, repr=False)
    _face_areas: NDArray[np.float64] = field(init=False, repr=False)
    _vertex_normals: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        src = str(self.source)
        try:
            v = np.array(self.vertices, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{src}: vertices: not an array of numbers ({exc})") from exc
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
            raise InputError(f"{src}: vertices: expected shape (V>=3, 3), got {v.shape}")
        if not np.isfinite(v).all():
            raise InputError(f"{src}: vertices: contains NaN or inf")
        f_in = np.asarray(self.faces)
        if f_in.ndim != 2 or f_in.shape[1] != 3 or f_in.shape[0] < 1:
            raise InputError(f"{src}: faces: expected shape (F>=1, 3), got {f_in.shape}")
        if not np.issubdtype(f_in.dtype, np.integer):
            raise InputError(f"{src}: faces: expected integer indices, got {f_in.dtype}")
        f = np.array(f_in, dtype=np.int64, copy=True)
        if f.min() < 0 or f.max() >= len(v):
            raise InputError(
                f"{src}: faces: index out of range [0, {len(v)}): min {f.min()}, max {f.max()}"
            )
        com = np.array(self.center_of_mass, dtype=np.float64, copy=True)
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InputError(f"{src}: center_of_mass: expected 3 finite numbers, got {com!r}")
        normals, areas = face_geometry(v, f)
        vnormals = vertex_normals(len(v), f, normals, areas)
        setattr_ = object.__setattr__
        setattr_(self, "vertices", _readonly(v))
        setattr_(self, "faces", _readonly(f))
        setattr_(self, "source", src)
        setattr_(self, "center_of_mass", _readonly(com))
        setattr_(self, "watertight", bool(self.watertight))
        setattr_(self, "_face_normals", _readonly(normals))
        setattr_(self, "_face_areas", _readonly(areas))
        setattr_(self, "_vertex_normals", _readonly(vnormals))

    def __repr__(self) -> str:
        return (
            f"ObjectMesh(source={self.source!r}, vertices={len(self.vertices)}, "
            f"faces={len(self.faces)}, watertight={self.watertight})"
        )

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuild through __init__ so that unpickled arrays are read-only again
        return (
            type(self),
            (self.vertices, self.faces, self.source, self.center_of_mass, self.watertight),
        )

    @property
    def face_normals(self) -> NDArray[np.float64]:
        """(F, 3) unit outward face normals (read-only)."""
        return self._face_normals

    @property
    def face_areas(self) -> NDArray[np.float64]:
        """(F,) face areas, m^2 (read-only)."""
        return self._face_areas

    @property
    def area(self) -> float:
        """Total surface area, m^2."""
        return float(self._face_areas.sum())

    @property
    def vertex_normals(self) -> NDArray[np.float64]:
        """(V, 3) unit area-weighted vertex normals (read-only)."""
        return self._vertex_normals

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) lower and upper corner of the axis-aligned bounding box, m."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def translated(self, offset: ArrayLike) -> ObjectMesh:
        """The same mesh moved by ``offset``.

        Parameters
        ----------
        offset : (3,) array_like of float
            Translation, m.

        Returns
        -------
        ObjectMesh
            Vertices and center of mass moved by ``offset``; faces, source and
            watertightness unchanged.
        """
        off = np.asarray(offset, dtype=np.float64)
        if off.shape != (3,) or not np.isfinite(off).all():
            raise InputError(f"{self.source}: translated: offset must be 3 finite numbers")
        return ObjectMesh(
            vertices=self.vertices + off,
            faces=self.faces,
            source=self.source,
            center_of_mass=self.center_of_mass + off,
            watertight=self.watertight,
        )

    def to_trimesh(self) -> trimesh.Trimesh:
        """A new :class:`trimesh.Trimesh` with copies of the vertices and faces."""
        import trimesh

        return trimesh.Trimesh(
            vertices=np.array(self.vertices), faces=np.array(self.faces), process=False
        )


# --------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------


def sample_surface(
    mesh: ObjectMesh, count: int, seed: int | None = 0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Random points distributed uniformly by area over the surface.

    A face is drawn with probability proportional to its area, then a point
    uniformly inside it (reflected barycentric coordinates). Fully vectorised.

    Parameters
    ----------
    mesh : ObjectMesh
        The object.
    count : int
        Number of samples S >= 0.
    seed : int or None, optional
        Seed of ``numpy.random.default_rng`` (a ``numpy.random.Generator`` is also
        accepted and advanced); the same seed gives the same samples. ``None`` draws
        fresh entropy.

    Returns
    -------
    positions : (S, 3) float64 array
        Points on the surface, m.
    normals : (S, 3) float64 array
        Unit outward normal of the face each point lies on.
    face_index : (S,) int64 array
        Index of that face.
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise InputError(f"sample_surface: count must be a non-negative integer, got {count!r}")
    count = int(count)
    areas = mesh.face_areas
    positive = np.flatnonzero(areas > 0.0)
    if len(positive) == 0:
        raise InputError(f"{mesh.source}: sample_surface: the mesh has zero area")
    rng = np.random.default_rng(seed)
    cdf = np.cumsum(areas)
    face = np.searchsorted(cdf, rng.random(count) * cdf[-1], side="right").astype(np.int64)
    np.minimum(face, positive[-1], out=face)
    uv = rng.random((count, 2))
    outside = uv.sum(axis=1) > 1.0
    uv[outside] = 1.0 - uv[outside]
    tri = mesh.faces[face]
    # a + u (b - a) + v (c - a), in place to keep 1e6 samples fast
    positions = mesh.vertices[tri[:, 0]]
    along_b = mesh.vertices[tri[:, 1]]
    along_b -= positions
    along_b *= uv[:, :1]
    along_c = mesh.vertices[tri[:, 2]]
    along_c -= positions
    along_c *= uv[:, 1:]
    positions += along_b
    positions += along_c
    return positions, mesh.face_normals[face], face


def vertex_candidates(mesh: ObjectMesh) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The mesh vertices as contact candidates.

    Parameters
    ----------
    mesh : ObjectMesh
        The object.

    Returns
    -------
    positions : (V, 3) float64 array
        Vertex positions, m (read-only).
    normals : (V, 3) float64 array
        Unit area-weighted vertex normals (read-only).
    """
    return mesh.vertices, mesh.vertex_normals


# --------------------------------------------------------------------------------------
# Topology: welding, cleaning, orientation
# --------------------------------------------------------------------------------------


def _weld(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Faces re-indexed so that vertices closer than 1e-10 of the mesh size are one."""
    extent = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    step = extent * 1e-10 if extent > 0.0 else 1.0
    keys = np.round((vertices - vertices.min(axis=0)) / step).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    # every vertex is replaced by the first vertex of its group
    return first[inverse.reshape(-1)][faces].astype(np.int64)


def _compact(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Drop unreferenced vertices and renumber the faces."""
    used, inverse = np.unique(faces, return_inverse=True)
    return vertices[used], inverse.reshape(faces.shape).astype(np.int64)


def _edge_table(
    faces: NDArray[np.int64], n_vertices: int
) -> tuple[NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64]]:
    """Undirected key, direction flag (u < v) and use count of each of the 3F directed edges."""
    e = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    key = np.minimum(e[:, 0], e[:, 1]) * n_vertices + np.maximum(e[:, 0], e[:, 1])
    forward = e[:, 0] < e[:, 1]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return key, forward, counts[inverse.reshape(-1)]


def _closed_and_consistent(faces: NDArray[np.int64], n_vertices: int) -> bool:
    """Every edge in exactly two faces, traversed in opposite directions."""
    key, forward, count = _edge_table(faces, n_vertices)
    if not np.all(count == 2):
        return False
    order = np.argsort(key, kind="stable")
    f = forward[order]
    return bool(np.all(f[0::2] != f[1::2]))


def _winding_number(points: NDArray[np.float64], tris: NDArray[np.float64]) -> NDArray[np.float64]:
    """Generalised winding number of a closed triangle soup (T, 3, 3) at points (P, 3)."""
    out = np.empty(len(points))
    for i, p in enumerate(points):
        a, b, c = (tris[:, k] - p for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", a, c) * lb
            + np.einsum("ij,ij->i", b, c) * la
        )
        out[i] = 2.0 * np.arctan2(det, den).sum() / (4.0 * np.pi)
    return out


def _nesting_depth(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    labels: NDArray[np.int64],
    n_comp: int,
    closed_ids: NDArray[np.int64],
) -> NDArray[np.int64]:
    """How many other closed patches enclose each closed patch.

    Patch ``i`` is inside patch ``j`` when its bounding box lies in ``j``'s and the
    winding number of ``j`` is about 1 at (up to 32 of) ``i``'s vertices; patches that
    merely intersect have vertices outside and do not count.
    """
    by_label = np.argsort(labels, kind="stable")
    starts = np.concatenate([[0], np.cumsum(np.bincount(labels, minlength=n_comp))])
    tri = vertices[faces[by_label]]
    lo = np.minimum.reduceat(tri.min(axis=1), starts[:-1])[closed_ids]
    hi = np.maximum.reduceat(tri.max(axis=1), starts[:-1])[closed_ids]
    depth = np.zeros(len(closed_ids), dtype=np.int64)
    for i, ci in enumerate(closed_ids):
        inside_box = np.all(lo[i] >= lo, axis=1) & np.all(hi[i] <= hi, axis=1)
        inside_box[i] = False
        if not inside_box.any():
            continue
        own = np.unique(faces[by_label[starts[ci] : starts[ci + 1]]])
        probe = vertices[own[:: max(1, len(own) // 32)]]
        for j in np.flatnonzero(inside_box):
            cj = closed_ids[j]
            w = _winding_number(probe, tri[starts[cj] : starts[cj + 1]])
            if np.all(np.abs(w) > 0.5):
                depth[i] += 1
    return depth


def _orient(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.int64], int, int]:
    """Consistent, outward winding.

    Faces are grouped into patches connected across manifold edges (edges of
    exactly two faces). Within a patch the winding is propagated from one face by a
    breadth-first traversal. Then each patch is turned as a whole: a closed patch so
    that its signed volume is positive, or negative when it lies inside an odd number
    of other closed patches (a cavity); an open patch so that as little area as
    possible changes orientation from the file (open surfaces have no inside).

    Returns
    -------
    faces : (F, 3) int64 array
        Re-wound faces.
    n_flipped : int
        Number of faces whose orientation changed.
    n_cavities : int
        Number of closed patches oriented as cavities.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    n_faces = len(faces)
    nv = len(vertices)
    key, forward, count = _edge_table(faces, nv)
    face_of = np.repeat(np.arange(n_faces, dtype=np.int64), 3)
    two = np.flatnonzero(count == 2)
    order = two[np.argsort(key[two], kind="stable")]
    ea, eb = order[0::2], order[1::2]
    fa, fb = face_of[ea], face_of[eb]
    same_dir = forward[ea] == forward[eb]  # the two faces disagree: one must flip
    keep = fa != fb
    fa, fb, same_dir = fa[keep], fb[keep], same_dir[keep]
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    pair_key, first = np.unique(lo * n_faces + hi, return_index=True)
    lo, hi, same_dir = lo[first], hi[first], same_dir[first]

    graph = coo_matrix((np.ones(len(lo)), (lo, hi)), shape=(n_faces, n_faces)).tocsr()
    n_comp, labels = connected_components(graph, directed=False)
    roots = np.unique(labels, return_index=True)[1]
    # one traversal from a virtual root joined to the first face of every patch
    virtual = n_faces
    rows = np.concatenate([lo, hi, np.full(len(roots), virtual)])
    cols = np.concatenate([hi, lo, roots])
    full = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_faces + 1, n_faces + 1)).tocsr()
    _, pred = breadth_first_order(full, virtual, directed=True, return_predecessors=True)
    pred = pred.astype(np.int64)
    pred[virtual] = virtual
    parity = np.zeros(n_faces + 1, dtype=bool)
    tree = np.flatnonzero(pred[:n_faces] != virtual)
    if len(tree):
        k = np.minimum(tree, pred[tree]) * n_faces + np.maximum(tree, pred[tree])
        parity[tree] = same_dir[np.searchsorted(pair_key, k)]
    # pointer jumping: parity of the path from each face to the virtual root
    p = pred
    while np.any(p != virtual):
        parity = parity ^ parity[p]
        p = p[p]
    flip = parity[:n_faces]

    wound = faces.copy()
    wound[flip] = wound[flip][:, ::-1]

    # closed patches: all three edges of every face are shared by exactly two faces
    face_closed = (count == 2).reshape(-1, 3).all(axis=1)
    comp_closed = np.bincount(labels, weights=~face_closed, minlength=n_comp) == 0
    _, areas = face_geometry(vertices, faces)
    origin = vertices.mean(axis=0)
    v6 = _signed_volumes6(vertices, wound, origin)[0]
    comp_vol = np.bincount(labels, weights=v6, minlength=n_comp)
    comp_area = np.bincount(labels, weights=areas, minlength=n_comp)
    flipped_area = np.bincount(labels, weights=areas * flip, minlength=n_comp)

    depth = np.zeros(n_comp, dtype=np.int64)
    closed_ids = np.flatnonzero(comp_closed)
    if len(closed_ids) > 1:
        depth[closed_ids] = _nesting_depth(vertices, wound, labels, n_comp, closed_ids)

    turn = np.where(
        comp_closed,
        (comp_vol < 0.0) != (depth % 2 == 1),
        flipped_area > 0.5 * comp_area,
    )
    final = flip ^ turn[labels]
    out = faces.copy()
    out[final] = out[final][:, ::-1]
    n_cavities = int(np.count_nonzero(comp_closed & (depth % 2 == 1)))
    return out, int(np.count_nonzero(final)), n_cavities


def _count_bodies(faces: NDArray[np.int64], n_vertices: int) -> int:
    """Number of vertex-connected components (as trimesh's ``body_count``)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = faces[:, [0, 1, 1, 2]].reshape(-1, 2)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n_vertices, n_vertices))
    return int(connected_components(graph, directed=False)[0])


# --------------------------------------------------------------------------------------
# Loading files
# --------------------------------------------------------------------------------------


def _mesh_formats() -> set[str]:
    try:
        from trimesh.exchange.load import mesh_formats

        # "stl_ascii" is no extension; "xyz" holds points, not triangles
        return {f for f in mesh_formats() if "_" not in f and f != "xyz"}
    except Exception:  # noqa: BLE001 - any trimesh version problem: fall back to the basics
        return {"stl", "obj", "ply", "off", "glb", "gltf"}


def _reason(exc: BaseException, ext: str) -> str:
    """One line describing why trimesh failed."""
    if isinstance(exc, ImportError):
        return (
            f"not a valid {ext.upper()} file (not UTF-8 text; guessing its encoding "
            f"needs the optional module {exc.name!r})"
        )
    text = " ".join(str(exc).split())
    name = type(exc).__name__
    text = f"{name}: {text}" if text else name
    return text if len(text) <= 200 else text[:197] + "..."


def _check_stl(path: Path, size: int, spec: str) -> None:
    """Reject files that are neither binary STL (exact size) nor ASCII STL."""
    with path.open("rb") as fh:
        head = fh.read(1024)
    if size >= 84:
        n_tri = int(np.frombuffer(head[80:84], dtype="<u4")[0])
        if size == 84 + 50 * n_tri:
            return
    if head.lstrip().lower().startswith(b"solid"):
        try:
            head.decode("ascii")
        except UnicodeDecodeError:
            pass
        else:
            return
    raise InputError(
        f"{spec}: cannot read mesh: not a valid STL file (neither binary STL, whose size "
        f"must be 84 + 50 * triangles, nor ASCII STL starting with 'solid')"
    )


def _too_many_faces(spec: str, count: int) -> InputError:
    return InputError(
        f"{spec}: mesh has {count} triangles, over the limit of {MAX_FACES} (about 1.1 kB of "
        f"memory per triangle while loading); simplify it first (for example with a "
        f"quadric-decimation tool)"
    )


def _header_face_count(path: Path, ext: str, size: int) -> int | None:
    """The triangle count a binary STL, PLY or OFF header announces (None if unknown).

    For PLY and OFF the face count is a lower bound on triangles (polygons are
    split into at least one triangle each).
    """
    with path.open("rb") as fh:
        head = fh.read(65536)
    if ext == "stl":
        if size >= 84:
            n_tri = int(np.frombuffer(head[80:84], dtype="<u4")[0])
            if size == 84 + 50 * n_tri:
                return n_tri
        return None
    text = head.decode("latin-1")
    if ext == "ply":
        m = re.search(r"^element\s+face\s+(\d+)\s*$", text, flags=re.MULTILINE)
        return int(m.group(1)) if m else None
    if ext == "off":
        lines = [ln.split("#")[0].strip() for ln in text.splitlines()[:64]]
        lines = [ln for ln in lines if ln]
        if lines and lines[0].split()[0].upper().endswith("OFF"):
            # "OFF" alone, then "V F E"; or "OFF V F E" on one line
            counts = lines[0].split()[1:] or (lines[1].split() if len(lines) > 1 else [])
            if len(counts) >= 2 and counts[1].isdigit():
                return int(counts[1])
    return None


def _read_arrays(path: Path, ext: str, spec: str) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Raw vertices and faces of a file, scenes concatenated; InputError on any failure."""
    try:
        import trimesh

        kwargs: dict[str, Any] = {"skip_materials": True} if ext == "obj" else {}
        with np.errstate(all="ignore"):
            loaded = trimesh.load(str(path), file_type=ext, force="mesh", process=False, **kwargs)
        vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
        faces_raw = getattr(loaded, "faces", None)
        faces = np.asarray(faces_raw if faces_raw is not None else np.zeros((0, 3)))
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - trimesh raises anything on a bad file
        raise InputError(f"{spec}: cannot read mesh: {_reason(exc, ext)}") from exc
    if faces.size == 0 or vertices.size == 0:
        raise InputError(f"{spec}: mesh is empty: the file contains no triangles")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise InputError(
            f"{spec}: cannot read mesh: unexpected array shapes {vertices.shape}, {faces.shape}"
        )
    if not np.issubdtype(faces.dtype, np.integer):
        raise InputError(f"{spec}: cannot read mesh: face indices are not integers")
    return vertices, faces.astype(np.int64)


def _load_file(spec: str) -> tuple[ObjectMesh, list[str]]:
    path = Path(spec)
    if not path.exists():
        raise InputError(f"{spec}: no such mesh file")
    if not path.is_file():
        raise InputError(f"{spec}: not a regular file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise InputError(
            f"{spec}: file is {size / 2**20:.1f} MiB, over the limit of "
            f"{MAX_FILE_BYTES / 2**20:g} MiB for mesh files"
        )
    ext = path.suffix.lower().lstrip(".")
    formats = _mesh_formats()
    if ext not in formats:
        raise InputError(
            f"{spec}: cannot read mesh: unknown file type {path.suffix or '(none)'!r} "
            f"(known: {', '.join(sorted(formats))})"
        )
    if size == 0:
        raise InputError(f"{spec}: cannot read mesh: the file is empty")
    if ext == "stl":
        _check_stl(path, size, spec)
    announced = _header_face_count(path, ext, size)
    if announced is not None and announced > MAX_FACES:
        raise _too_many_faces(spec, announced)

    vertices, faces = _read_arrays(path, ext, spec)
    if len(faces) > MAX_FACES:
        raise _too_many_faces(spec, len(faces))
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise InputError(
            f"{spec}: {int(bad.sum())} of {len(vertices)} vertices are not finite "
            f"(NaN or inf), the first is vertex {int(np.flatnonzero(bad)[0])}"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(
            f"{spec}: face indices out of range [0, {len(vertices)}): "
            f"min {faces.min()}, max {faces.max()}"
        )
    messages: list[str] = []

    # weld, then drop zero-area and duplicate faces
    n_read = len(faces)
    faces = _weld(vertices, faces)
    _, areas = face_geometry(vertices, faces)
    extent = float(np.ptp(vertices[np.unique(faces)], axis=0).max())
    repeated = (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    )
    degenerate = repeated | (areas <= 1e-14 * extent**2)
    faces = faces[~degenerate]
    n_degenerate = int(degenerate.sum())
    if len(faces) == 0:
        raise InputError(f"{spec}: mesh is empty: all {n_read} triangles have zero area")
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    n_duplicate = len(faces) - len(first)
    faces = faces[np.sort(first)]
    vertices, faces = _compact(vertices, faces)
    if n_degenerate or n_duplicate:
        messages.append(
            f"{spec}: removed {n_degenerate} zero-area and {n_duplicate} duplicate "
            f"of {n_read} triangles"
        )

    faces, n_flipped, n_cavities = _orient(vertices, faces)
    if n_flipped:
        messages.append(
            f"{spec}: {n_flipped} of {len(faces)} faces had inverted or inconsistent "
            "normals; re-wound them outward"
        )
    watertight = _closed_and_consistent(faces, len(vertices))
    com = None
    if watertight:
        volume, centroid = volume_centroid(vertices, faces)
        if volume > 0.0 and np.isfinite(centroid).all():
            com = centroid
        else:
            watertight = False
    if com is None:
        com = surface_centroid(vertices, faces)
        messages.append(
            f"{spec}: mesh is not watertight; using the area-weighted surface centroid "
            "as center of mass"
        )
    bodies = _count_bodies(faces, len(vertices))
    if bodies > 1:
        text = f"{spec}: mesh has {bodies} separate bodies; keeping all of them"
        if n_cavities:
            text += f" ({n_cavities} closed shells inside others are treated as cavities)"
        if watertight:
            text += "; volume where bodies overlap counts twice in the center of mass"
        messages.append(text)
    mesh = ObjectMesh(
        vertices=vertices, faces=faces, source=spec, center_of_mass=com, watertight=watertight
    )
    return mesh, messages


def load_object(spec: str | os.PathLike[str]) -> ObjectMesh:
    """Load an object from a mesh file or the built-in library.

    Parameters
    ----------
    spec : str or path-like
        ``"builtin:NAME"`` (see :data:`BUILTIN_OBJECTS`) or the path of a mesh file
        in any format trimesh reads as a mesh: STL (binary or ASCII), OBJ (materials
        and textures are ignored, so a missing ``.mtl`` or image is harmless), PLY,
        OFF, GLB/GLTF (the scene graph is flattened and all its meshes are
        concatenated). Coordinates are taken to be metres.

    Returns
    -------
    ObjectMesh
        ``source`` is ``spec`` as given.

    Raises
    ------
    InputError
        One line naming the file: missing file, file over :data:`MAX_FILE_BYTES`,
        more than :data:`MAX_FACES` triangles, unknown extension, empty or unparseable
        file, no triangles, NaN or inf vertex coordinates, face indices out of range,
        unknown built-in.

    Warns
    -----
    ExgraspWarning
        For each repair or assumption: zero-area or duplicate triangles removed,
        faces re-wound (inverted or inconsistent normals), not watertight (center of
        mass is then the area-weighted surface centroid), several bodies.

    Notes
    -----
    Repairs, in order: vertices closer than 1e-10 of the mesh size are welded
    (which also joins STL triangle soups and vertices split at texture seams);
    zero-area and duplicate triangles and unreferenced vertices are removed; the
    winding is made consistent across every manifold edge and each connected patch
    is turned outward (closed patches by the sign of their volume, open patches to
    agree with most of their area as read).

    Several bodies (vertex-connected components) are all kept, as one object, with a
    warning. A closed body that lies entirely inside another closed body is oriented
    as a cavity (normals inward), so a hollow shell gets the right volume and center
    of mass. Bodies that overlap are not merged: their common volume counts twice in
    the center of mass, and their surfaces inside one another remain part of the mesh.

    The mesh is watertight when every edge belongs to exactly two faces that traverse
    it in opposite directions; then the center of mass is the volume centroid
    (uniform density), otherwise the area-weighted surface centroid.
    """
    if not isinstance(spec, (str, os.PathLike)):
        raise InputError(f"{spec!r}: expected a file path or 'builtin:NAME'")
    text = os.fspath(spec)
    if text.startswith(_BUILTIN_PREFIX):
        return builtin_object(text[len(_BUILTIN_PREFIX) :])
    mesh, messages = _load_file(text)
    for message in messages:
        warnings.warn(message, ExgraspWarning, stacklevel=2)
    return mesh


# --------------------------------------------------------------------------------------
# Built-in objects
# --------------------------------------------------------------------------------------


def _revolve(
    rx: NDArray[np.float64],
    ry: NDArray[np.float64],
    z: NDArray[np.float64],
    cos_t: NDArray[np.float64],
    sin_t: NDArray[np.float64],
    skip: frozenset[tuple[int, int]] = frozenset(),
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed surface swept by a profile around the z axis.

    The profile is a polyline ``(r_i, z_i)`` whose first and last points lie on the
    axis (``r == 0``) and that keeps the solid on its left (counter-clockwise in the
    ``(r, z)`` half-plane); ring ``i`` (profile point ``i + 1``) is the loop of
    vertices ``(rx_i cos t, ry_i sin t, z_i)`` over the increasing angles ``t``.

    Parameters
    ----------
    rx, ry, z : (P,) float64 arrays
        Profile, m; ``rx`` and ``ry`` scale cosine and sine (equal for a circle).
    cos_t, sin_t : (N,) float64 arrays
        Cosine and sine of the ring angles, counter-clockwise seen from +z.
    skip : set of (ring, segment)
        Quads to leave out (ring ``i`` to ``i + 1``, angular segment ``a`` to ``a + 1``).

    Returns
    -------
    vertices : (2 + (P - 2) N, 3) float64 array
        Bottom pole, rings, top pole; ring ``i`` vertex ``a`` is ``1 + i N + a``.
    faces : (F, 3) int64 array
        Outward-wound triangles.
    """
    n = len(cos_t)
    k = len(z) - 2
    rings = np.stack(
        [
            rx[1:-1, None] * cos_t[None, :],
            ry[1:-1, None] * sin_t[None, :],
            np.broadcast_to(z[1:-1, None], (k, n)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.vstack([[0.0, 0.0, z[0]], rings, [0.0, 0.0, z[-1]]])
    top = 1 + k * n
    a = np.arange(n)
    b = (a + 1) % n
    faces = [np.stack([np.zeros(n, np.int64), 1 + b, 1 + a], axis=1)]
    for i in range(k - 1):
        keep = np.array([(i, s) not in skip for s in range(n)])
        ri, rj = 1 + i * n, 1 + (i + 1) * n
        faces.append(np.stack([ri + a, ri + b, rj + b], axis=1)[keep])
        faces.append(np.stack([ri + a, rj + b, rj + a], axis=1)[keep])
    last = 1 + (k - 1) * n
    faces.append(np.stack([last + a, last + b, np.full(n, top)], axis=1))
    return vertices, np.vstack(faces).astype(np.int64)


def _circle_profile(
    profile: list[tuple[float, float]],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    p = np.asarray(profile, dtype=np.float64)
    return p[:, 0], p[:, 0], p[:, 1]


def _uniform_angles(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t = 2.0 * np.pi * np.arange(n) / n
    return np.cos(t), np.sin(t)


def _orient_convex(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Wind each face of a convex mesh around its centroid so that normals point away."""
    normals, _ = face_geometry(vertices, faces)
    centers = vertices[faces].mean(axis=1) - vertices.mean(axis=0)
    inward = np.einsum("ij,ij->i", normals, centers) < 0.0
    out = faces.copy()
    out[inward] = out[inward][:, ::-1]
    return out


def _build_octahedron() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    s = 0.1
    v = np.array(
        [[s, 0, 0], [-s, 0, 0], [0, s, 0], [0, -s, 0], [0, 0, s], [0, 0, -s]], dtype=np.float64
    )
    f = np.array([[x, y, z] for x in (0, 1) for y in (2, 3) for z in (4, 5)], dtype=np.int64)
    return v, _orient_convex(v, f)


def _build_box() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    half = np.array([0.10, 0.08, 0.06]) / 2.0
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    v = corners * half
    # vertex index = 4 i + 2 j + k with i, j, k in {0, 1}
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))])
    return v, _orient_convex(v, f.astype(np.int64))


def _build_cylinder() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    r, h = 0.04, 0.12
    rx, ry, z = _circle_profile([(0.0, -h / 2), (r, -h / 2), (r, h / 2), (0.0, h / 2)])
    return _revolve(rx, ry, z, *_uniform_angles(48))


def _build_sphere() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    v = np.array(ico.vertices, dtype=np.float64)
    return v, _orient_convex(v, np.array(ico.faces, dtype=np.int64))


def _arc(
    cr: float, cz: float, radius: float, start: float, stop: float, count: int
) -> list[tuple[float, float]]:
    """``count`` points after ``start`` up to and including ``stop`` (angles in degrees)."""
    t = np.radians(np.linspace(start, stop, count + 1)[1:])
    return [(cr + radius * math.cos(x), cz + radius * math.sin(x)) for x in t]


def _build_bowl() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    outer, wall = 0.1, 0.006
    inner = outer - wall
    profile = [(0.0, -outer)]
    profile += _arc(0.0, 0.0, outer, -90.0, 0.0, 6)  # outer wall, up to the rim
    profile += _arc(outer - wall / 2, 0.0, wall / 2, 0.0, 180.0, 6)  # lip, ends on the inner wall
    profile += _arc(0.0, 0.0, inner, 0.0, -90.0, 6)[:-1]  # inner wall, down to the pole
    profile += [(0.0, -inner)]
    rx, ry, z = _circle_profile(profile)
    return _revolve(rx, ry, z, *_uniform_angles(24))


def _build_basket() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    hx, hy, height, wall = 0.15, 0.10, 0.15, 0.008
    rx = np.array([0.0, hx, hx, hx - wall, hx - wall, 0.0])
    ry = np.array([0.0, hy, hy, hy - wall, hy - wall, 0.0])
    z = np.array([0.0, 0.0, height, height, wall, wall])
    cos_t = np.array([1.0, -1.0, -1.0, 1.0])
    sin_t = np.array([1.0, 1.0, -1.0, -1.0])
    return _revolve(rx, ry, z, cos_t, sin_t)


def _zip_loops(
    outer: NDArray[np.int64], inner: NDArray[np.int64], points: NDArray[np.float64]
) -> NDArray[np.int64]:
    """Triangulate the planar ring between a convex outer loop and an inner loop (2-D).

    Both loops surround the origin of ``points``. Walking both by angle, an outer edge
    takes its triangle when the walk on the inner loop passes the edge's middle angle,
    so each outer vertex fans over the inner vertices that face it.
    """
    ang = np.arctan2(points[:, 1], points[:, 0])
    outer = outer[np.argsort(ang[outer])]
    inner = inner[np.argsort(ang[inner])]
    ao = np.append(ang[outer], ang[outer[0]] + 2 * np.pi)
    ai = np.append(ang[inner], ang[inner[0]] + 2 * np.pi)
    no, ni = len(outer), len(inner)
    i = j = 0
    tris = []
    while i < no or j < ni:
        if j == ni or (i < no and 0.5 * (ao[i] + ao[i + 1]) <= ai[j + 1]):
            tris.append((outer[i], outer[(i + 1) % no], inner[j % ni]))
            i += 1
        else:
            tris.append((outer[i % no], inner[(j + 1) % ni], inner[j]))
            j += 1
    return np.array(tris, dtype=np.int64)


def _build_mug() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Cup (surface of revolution) and half-torus handle, one watertight body.

    The cup's rings leave one wide flat facet strip facing +x (angles -phi..phi).
    The handle is half a torus whose centre circle is centred on that plane, so both
    tube ends are circles lying exactly in it; the two wall quads around them are
    replaced by triangulated rings joining the quad corners to the tube ends.
    """
    r_out, height, wall = 0.04, 0.1, 0.005
    r_in = r_out - wall
    tube, bend, z_mid = 0.006, 0.0175, 0.055  # tube radius, centre-circle radius, its height
    n_around, n_tube, n_sweep = 40, 16, 16
    phi = math.radians(15.0)

    t = np.concatenate(
        [[-phi], phi + (2 * np.pi - 2 * phi) * np.arange(n_around - 1) / (n_around - 1)]
    )
    cos_t, sin_t = np.cos(t), np.sin(t)
    cos_t[0], sin_t[0] = cos_t[1], -sin_t[1]  # the +x strip is exactly planar
    half_w = r_out * sin_t[1]
    z_lo, z_hi = z_mid - bend, z_mid + bend  # tube ends
    lip_z = height - wall / 2
    profile = [
        (0.0, 0.0),
        (r_out, 0.0),
        (r_out, z_lo - half_w),
        (r_out, z_lo + half_w),
        (r_out, z_hi - half_w),
        (r_out, z_hi + half_w),
        (r_out, lip_z),
    ]
    profile += _arc(r_out - wall / 2, lip_z, wall / 2, 0.0, 180.0, 6)
    profile += [(r_in, wall), (0.0, wall)]
    rx, ry, z = _circle_profile(profile)
    # ring i is profile point i + 1: the attachment quads are rings 1-2 and 3-4, segment 0
    cup_v, cup_f = _revolve(rx, ry, z, cos_t, sin_t, skip=frozenset({(1, 0), (3, 0)}))

    x_wall = r_out * cos_t[1]
    psi = -np.pi / 2 + np.pi * np.arange(n_sweep + 1) / n_sweep
    beta = 2 * np.pi * (np.arange(n_tube) + 0.5) / n_tube
    cp, sp = np.cos(psi)[:, None], np.sin(psi)[:, None]
    cb, sb = np.cos(beta)[None, :], np.sin(beta)[None, :]
    spread = bend + tube * cb  # distance from the centre circle's centre, (1, n_tube)
    tube_x = x_wall + spread * cp
    tube_v = np.stack(
        [tube_x, np.broadcast_to(tube * sb, tube_x.shape), z_mid + spread * sp], axis=-1
    )
    tube_v[0, :, 0] = x_wall  # both ends lie exactly in the wall plane
    tube_v[-1, :, 0] = x_wall
    base = len(cup_v)
    vertices = np.vstack([cup_v, tube_v.reshape(-1, 3)])

    a = np.arange(n_tube)
    b = (a + 1) % n_tube
    tube_f = []
    for q in range(n_sweep):
        ri, rj = base + q * n_tube, base + (q + 1) * n_tube
        tube_f.append(np.stack([ri + a, ri + b, rj + b], axis=1))
        tube_f.append(np.stack([ri + a, rj + b, rj + a], axis=1))

    def ring(i: int, s: int) -> int:
        return 1 + i * n_around + s

    patches = []
    for lower_ring, tube_ring, z_c in ((1, 0, z_lo), (3, n_sweep, z_hi)):
        corners = np.array(
            [
                ring(lower_ring, 0),
                ring(lower_ring, 1),
                ring(lower_ring + 1, 1),
                ring(lower_ring + 1, 0),
            ]
        )
        end = base + tube_ring * n_tube + a
        loop = np.concatenate([corners, end])
        local = np.zeros((len(vertices), 2))
        local[loop] = vertices[loop][:, 1:] - [0.0, z_c]
        tris = _zip_loops(corners, end, local)
        normals, _ = face_geometry(vertices, tris)
        back = normals[:, 0] < 0.0
        tris[back] = tris[back][:, ::-1]
        patches.append(tris)
    faces = np.vstack([cup_f, *tube_f, *patches]).astype(np.int64)
    return vertices, faces


_BUILDERS: dict[str, Callable[[], tuple[NDArray[np.float64], NDArray[np.int64]]]] = {
    "octahedron": _build_octahedron,
    "box": _build_box,
    "cylinder": _build_cylinder,
    "sphere": _build_sphere,
    "bowl": _build_bowl,
    "mug": _build_mug,
    "basket": _build_basket,
}


@cache
def _builtin_cached(name: str) -> ObjectMesh:
    vertices, faces = _BUILDERS[name]()
    volume, centroid = volume_centroid(vertices, faces)
    if not (volume > 0.0 and _closed_and_consistent(faces, len(vertices))):
        raise AssertionError(f"builtin:{name}: construction is not a watertight outward mesh")
    return ObjectMesh(
        vertices=vertices - centroid,
        faces=faces,
        source=_BUILTIN_PREFIX + name,
        center_of_mass=np.zeros(3),
        watertight=True,
    )


def builtin_object(name: str) -> ObjectMesh:
    """A procedurally built object from :data:`BUILTIN_OBJECTS`.

    Every built-in is in metres, z up, watertight, wound outward and translated so
    that its volume centroid (center of mass at uniform density) is the origin.
    The result is cached; it is immutable, so sharing it is safe.

    Parameters
    ----------
    name : str
        A key of :data:`BUILTIN_OBJECTS` (a leading ``"builtin:"`` is accepted).

    Returns
    -------
    ObjectMesh
        With ``source == "builtin:" + name`` and ``center_of_mass == 0``.

    Raises
    ------
    InputError
        Unknown name (the message lists the known ones).
    """
    if not isinstance(name, str):
        raise InputError(f"builtin:{name!r}: object name must be a string")
    if name.startswith(_BUILTIN_PREFIX):
        name = name[len(_BUILTIN_PREFIX) :]
    if name not in _BUILDERS:
        raise InputError(
            f"{_BUILTIN_PREFIX}{name}: unknown object; known: {', '.join(BUILTIN_OBJECTS)}"
        )
    return _builtin_cached(name)

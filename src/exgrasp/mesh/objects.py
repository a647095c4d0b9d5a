"""Objects to grasp: the :class:`ObjectMesh` type and surface sampling.

An object is an :class:`ObjectMesh`: an immutable triangle mesh in metres whose face
winding gives *outward* normals, together with its center of mass. Meshes come from a
file (:func:`exgrasp.mesh.load.load_object`, any format trimesh reads) or from the
procedurally built library (:func:`exgrasp.mesh.builtin.builtin_object`). Contact
candidates are drawn from the surface by :func:`sample_surface` (area-uniform points) or
taken at the vertices (:func:`vertex_candidates`).

The array-level helpers (:mod:`exgrasp.mesh.geometry`) work on plain ``(V, 3)`` /
``(F, 3)`` arrays; the dataclass is a thin validated wrapper over them.

Nothing is built at import time; trimesh is imported inside the functions that need it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .geometry import face_geometry, readonly, vertex_normals

if TYPE_CHECKING:
    import trimesh

T = TypeVar("T")


# --------------------------------------------------------------------------------------
# The dataclass
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, repr=False)
class ObjectMesh:
    """An immutable triangle mesh of an object, in metres, with outward normals.

    Construction copies and validates the arrays, makes them read-only, and
    precomputes face normals, face areas and vertex normals (:meth:`translated`
    keeps its original's, which a translation leaves unchanged). Equality is identity
    (``eq=False``): two meshes are not compared array by array.

    What the algorithms derive from the mesh alone (its bounds, vertex areas, edge
    graph, landing's per-face reach) is computed on first use and kept on the
    object (:meth:`derived`), as trimesh caches on its meshes: the first call on a
    mesh pays for it, later calls on the same mesh do not. :meth:`translated` shares
    what a translation leaves unchanged, and remembers the last translation it made
    (``translated(offset)`` twice with the same offset gives the same object), so a
    mesh placed the same way again (every ``compute_regions`` call with the same
    family) finds its placed copy warm.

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
    _own: dict = field(init=False, repr=False)  # derived from this mesh's vertices
    _kept: dict = field(init=False, repr=False)  # translation-invariant: shared by translated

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
        setattr_(self, "vertices", readonly(v))
        setattr_(self, "faces", readonly(f))
        setattr_(self, "source", src)
        setattr_(self, "center_of_mass", readonly(com))
        setattr_(self, "watertight", bool(self.watertight))
        setattr_(self, "_face_normals", readonly(normals))
        setattr_(self, "_face_areas", readonly(areas))
        setattr_(self, "_vertex_normals", readonly(vnormals))
        setattr_(self, "_own", {})
        setattr_(self, "_kept", {})

    def __repr__(self) -> str:
        return (
            f"ObjectMesh(source={self.source!r}, vertices={len(self.vertices)}, "
            f"faces={len(self.faces)}, watertight={self.watertight})"
        )

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuilt read-only, with the normals and areas it holds (a translated mesh keeps
        # its original's, which recomputing from the moved vertices would round differently)
        return (
            _unpickle,
            (self.vertices, self.faces, self.source, self.center_of_mass, self.watertight,
             self._face_normals, self._face_areas, self._vertex_normals),
        )

    @classmethod
    def _assemble(
        cls, vertices: NDArray[np.float64], faces: NDArray[np.int64], source: str,
        center_of_mass: NDArray[np.float64], watertight: bool,
        face_normals: NDArray[np.float64], face_areas: NDArray[np.float64],
        vertex_normals: NDArray[np.float64], kept: dict | None = None,
    ) -> ObjectMesh:
        """A mesh from parts that are valid already (float64 / int64, right shapes), made
        read-only in place; no copy, no check, nothing recomputed. ``kept``: the
        translation-invariant derived data to share (a translated mesh's original's)."""
        out = object.__new__(cls)
        setattr_ = object.__setattr__
        setattr_(out, "vertices", readonly(vertices))
        setattr_(out, "faces", readonly(faces))
        setattr_(out, "source", source)
        setattr_(out, "center_of_mass", readonly(center_of_mass))
        setattr_(out, "watertight", watertight)
        setattr_(out, "_face_normals", readonly(face_normals))
        setattr_(out, "_face_areas", readonly(face_areas))
        setattr_(out, "_vertex_normals", readonly(vertex_normals))
        setattr_(out, "_own", {})
        setattr_(out, "_kept", {} if kept is None else kept)
        return out

    def derived(self, key: str, compute: Callable[[], T], translation_invariant: bool = False
                ) -> T:
        """``compute()``, computed once for this mesh and kept on it.

        Parameters
        ----------
        key : str
            Names what is computed; one key, one computation, everywhere (the callers
            use their module's name in it).
        compute : callable
            A function of this mesh alone (its arrays are immutable), returning
            read-only arrays or immutable values: every caller gets the same object.
        translation_invariant : bool
            The value is the same for every translated copy of the mesh (it depends on
            the faces, the face areas or the normals, never on the vertices'
            coordinates): it is shared with them (:meth:`translated`).

        Two threads asking at once may both compute it (the same value); one is kept.
        """
        store = self._kept if translation_invariant else self._own
        try:
            return store[key]
        except KeyError:
            value = compute()
            return store.setdefault(key, value)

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
        """(2, 3) lower and upper corner of the axis-aligned bounding box, m (read-only;
        computed once per mesh)."""
        return self.derived("objects.bounds", self._bounds)

    def _bounds(self) -> NDArray[np.float64]:
        vt = np.ascontiguousarray(self.vertices.T)  # (3, V): ~10 x faster than along axis 0
        return readonly(np.stack([vt.min(axis=1), vt.max(axis=1)]))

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
            watertightness unchanged. The face normals, face areas and vertex
            normals are this mesh's (a translation leaves them unchanged; they
            are not recomputed from the moved vertices, which would change only
            their rounding), so placing a mesh costs one addition, and so is the
            translation-invariant data of :meth:`derived`. The last mesh made is
            remembered: the same offset (bit for bit) again returns that object.
        """
        off = np.asarray(offset, dtype=np.float64)
        if off.shape != (3,) or not np.isfinite(off).all():
            raise InputError(f"{self.source}: translated: offset must be 3 finite numbers")
        key = off.tobytes()
        last = self._own.get("objects.translated")
        if last is not None and last[0] == key:
            return last[1]
        with np.errstate(over="ignore"):  # an overflow is the error below
            vertices = self.vertices + off
            com = self.center_of_mass + off
        if not (np.isfinite(vertices).all() and np.isfinite(com).all()):
            raise InputError(f"{self.source}: translated: offset {off.tolist()} moves the "
                             "vertices out of the floating-point range")
        # a translation changes no normal and no area: the read-only arrays are shared
        moved = ObjectMesh._assemble(vertices, self.faces, self.source, com, self.watertight,
                                     self._face_normals, self._face_areas,
                                     self._vertex_normals, self._kept)
        self._own["objects.translated"] = (key, moved)  # one assignment: thread-safe enough
        return moved

    def to_trimesh(self) -> trimesh.Trimesh:
        """A new :class:`trimesh.Trimesh` with copies of the vertices and faces."""
        import trimesh

        return trimesh.Trimesh(
            vertices=np.array(self.vertices), faces=np.array(self.faces), process=False
        )


def _unpickle(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], source: str,
    center_of_mass: NDArray[np.float64], watertight: bool, face_normals: NDArray[np.float64],
    face_areas: NDArray[np.float64], vertex_normals: NDArray[np.float64],
) -> ObjectMesh:
    """An :class:`ObjectMesh` back from :meth:`ObjectMesh.__reduce__`: validated as any new
    mesh, then given the normals and areas it was pickled with."""
    mesh = ObjectMesh(vertices, faces, source, center_of_mass, watertight)
    geometry = [np.array(a, dtype=np.float64, copy=True)
                for a in (face_normals, face_areas, vertex_normals)]
    if [a.shape for a in geometry] != [mesh.face_normals.shape, mesh.face_areas.shape,
                                       mesh.vertex_normals.shape]:
        raise InputError(f"{source}: pickled normals and areas do not fit the mesh")
    return ObjectMesh._assemble(mesh.vertices, mesh.faces, mesh.source, mesh.center_of_mass,
                                mesh.watertight, *geometry)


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

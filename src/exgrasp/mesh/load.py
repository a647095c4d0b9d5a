"""Loading mesh files (any format trimesh reads: STL, OBJ, PLY, OFF, GLB/GLTF) with limits and repair.

Every failure is one :class:`~exgrasp.errors.InputError` line naming the file.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ExgraspWarning, InputError
from ..tol import LIMITS, TOL
from .builtin import BUILTIN_PREFIX, builtin_object
from .geometry import face_geometry, surface_centroid, volume_centroid
from .objects import ObjectMesh
from .repair import closed_and_consistent, compact, count_bodies, orient, weld

if TYPE_CHECKING:
    pass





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
        f"{spec}: mesh has {count} triangles, over the limit of {LIMITS.faces} (about 1.1 kB of "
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
    if size > LIMITS.mesh_bytes:
        raise InputError(
            f"{spec}: file is {size / 2**20:.1f} MiB, over the limit of "
            f"{LIMITS.mesh_bytes / 2**20:g} MiB for mesh files"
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
    if announced is not None and announced > LIMITS.faces:
        raise _too_many_faces(spec, announced)

    vertices, faces = _read_arrays(path, ext, spec)
    if len(faces) > LIMITS.faces:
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
    faces = weld(vertices, faces)
    _, areas = face_geometry(vertices, faces)
    extent = float(np.ptp(vertices[np.unique(faces)], axis=0).max())
    repeated = (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    )
    degenerate = repeated | (areas <= TOL.degenerate_area * extent**2)
    faces = faces[~degenerate]
    n_degenerate = int(degenerate.sum())
    if len(faces) == 0:
        raise InputError(f"{spec}: mesh is empty: all {n_read} triangles have zero area")
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    n_duplicate = len(faces) - len(first)
    faces = faces[np.sort(first)]
    vertices, faces = compact(vertices, faces)
    if n_degenerate or n_duplicate:
        messages.append(
            f"{spec}: removed {n_degenerate} zero-area and {n_duplicate} duplicate "
            f"of {n_read} triangles"
        )

    faces, n_flipped, n_cavities = orient(vertices, faces)
    if n_flipped:
        messages.append(
            f"{spec}: {n_flipped} of {len(faces)} faces had inverted or inconsistent "
            "normals; re-wound them outward"
        )
    watertight = closed_and_consistent(faces, len(vertices))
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
    bodies = count_bodies(faces, len(vertices))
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
        One line naming the file: missing file, file over ``LIMITS.mesh_bytes``,
        more than ``LIMITS.faces`` triangles, unknown extension, empty or unparseable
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
    if text.startswith(BUILTIN_PREFIX):
        return builtin_object(text[len(BUILTIN_PREFIX) :])
    mesh, messages = _load_file(text)
    for message in messages:
        warnings.warn(message, ExgraspWarning, stacklevel=2)
    return mesh

"""The object in a MuJoCo scene: convex pieces, mass and inertia, a free body.

MuJoCo collides a mesh geom by its convex hull. For a concave object (a mug, a
bowl, a basket) the hull is wrong near the fingers: a finger inside the bowl
would touch the hull's lid. So the object is given as a set of convex pieces
whose union follows the mesh:

* a convex mesh is its own hull (one piece, method ``"convex"``);
* a concave mesh is decomposed by CoACD (method ``"coacd"``); the pieces are
  cached on disk, keyed by the SHA-256 of the mesh arrays and the CoACD
  parameters, in :func:`default_cache_dir`;
* where CoACD is missing or fails (or ``method="hull"``), the convex hull is
  used (method ``"hull"``) with an :class:`~exgrasp.errors.ExgraspWarning`
  that names the risk: the collision surface then bridges every concavity.

Where the collision surface is more than ``PHYSICS.deviation`` from the mesh at
a point that matters (a finger contact), :func:`add_object` warns. The distance
at a point ``p`` of the mesh surface (:func:`surface_deviation`) is its depth
inside the union of the pieces when it lies inside one (the collision surface
is further out), else its distance to the nearest piece.

Public API (functions on arrays, one frozen dataclass)::

    convex_pieces(obj, *, method="auto", cache_dir=None, threshold=COACD_THRESHOLD)
        -> tuple[(k_i, 3) float64 arrays]       # metres, object frame
    decompose(obj, ...) -> Decomposition         # the pieces and the method used
    surface_deviation(pieces, points, normals=None) -> (P,) float64, metres
    finger_clearance(obj, positions, normals, radius) -> (N,) float64, metres
    mesh_inertia(obj, mass) -> (com (3,), inertia (3, 3) about com, "solid" | "surface")
    add_object(spec, obj, *, mass=DEFAULT_MASS, friction=(mu, 0.02, 0.0001),
               pieces=None, name="object", free=True, condim=3,
               check_points=None, check_normals=None, method="auto",
               cache_dir=None) -> ObjectInfo

``obj`` is an :class:`exgrasp.mesh.objects.ObjectMesh` (metres, outward normals).
The body's frame is the object's frame (body at the world origin, identity
orientation), so contacts given in the object frame are world points at the
start of a simulation. ``mujoco`` and ``coacd`` are imported only inside the
functions that use them.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.tol import PHYSICS, TOL

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "COACD_THRESHOLD",
    "DEFAULT_MASS",
    "Decomposition",
    "ObjectInfo",
    "add_object",
    "convex_pieces",
    "decompose",
    "default_cache_dir",
    "finger_clearance",
    "hull_halfspaces",
    "mesh_inertia",
    "surface_deviation",
]

DEFAULT_MASS: float = 0.1
"""Mass of the object when none is given, kg."""


COACD_THRESHOLD: float = 0.03
"""CoACD's concavity threshold (a fraction of the mesh's size; CoACD's default is 0.05)."""

COACD_SEED: int = 0
"""Seed of CoACD's tree search, so that a decomposition is reproducible."""




def default_cache_dir() -> Path:
    """Where CoACD decompositions are cached.

    ``$EXGRASP_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/exgrasp``, else
    ``~/.cache/exgrasp``; the files go in its ``coacd/`` subdirectory.
    """
    env = os.environ.get("EXGRASP_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "exgrasp"


@dataclass(frozen=True)
class Decomposition:
    """Convex pieces of an object and how they were obtained.

    Attributes
    ----------
    pieces : tuple of (k_i, 3) float64 arrays
        Vertices of each convex piece, m, object frame.
    method : {"convex", "coacd", "hull"}
        ``convex``: the mesh is convex, its own hull; ``coacd``: CoACD pieces;
        ``hull``: the convex hull of a mesh that may be concave.
    cached : bool
        The CoACD pieces were read from the cache.
    """

    pieces: tuple[NDArray[np.float64], ...]
    method: str
    cached: bool = False


@dataclass(frozen=True)
class ObjectInfo:
    """What :func:`add_object` built.

    Attributes
    ----------
    body : str
        Name of the MuJoCo body.
    n_pieces : int
        Number of convex collision geoms.
    method : {"convex", "coacd", "hull", "given"}
        How the pieces were obtained (``given``: passed in by the caller).
    mass : float
        kg.
    center_of_mass : (3,) float64 array
        m, object frame.
    inertia : (3, 3) float64 array
        Inertia tensor about the centre of mass, kg m^2, object frame.
    inertia_from : {"solid", "surface"}
        Uniform solid (watertight mesh) or uniform thin shell (otherwise).
    max_deviation : float or None
        Largest distance from the collision surface to the mesh at
        ``check_points`` (m), None when no points were given.
    deviations : tuple of float
        That distance at each check point, m.
    geoms : tuple of str
        Names of the collision geoms.
    """

    body: str
    n_pieces: int
    method: str
    mass: float
    center_of_mass: NDArray[np.float64]
    inertia: NDArray[np.float64]
    inertia_from: str
    max_deviation: float | None
    deviations: tuple[float, ...]
    geoms: tuple[str, ...]


# --------------------------------------------------------------------------- pieces


def hull_halfspaces(points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Convex hull of 3-D points as half-spaces ``n_h . x <= d_h`` (normals outward, unit).

    Returns
    -------
    normals : (H, 3) float64 array
    offsets : (H,) float64 array, m
    simplices : (H, 3) int64 array
        Triangles of the hull, wound so that their normal points outward.
    """
    from scipy.spatial import ConvexHull

    p = np.ascontiguousarray(points, dtype=np.float64)
    hull = ConvexHull(p)
    normals = hull.equations[:, :3]
    offsets = -hull.equations[:, 3]
    tris = np.array(hull.simplices, dtype=np.int64)
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), normals) < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return normals, offsets, tris


def _hull_volume(points: NDArray[np.float64]) -> float:
    from scipy.spatial import ConvexHull

    try:
        return float(ConvexHull(points).volume)
    except Exception:  # noqa: BLE001 - qhull refuses flat point sets: no volume
        return 0.0


def _is_convex(obj: ObjectMesh) -> bool:
    if not obj.watertight:
        return False
    from exgrasp.mesh.geometry import volume_centroid

    volume, _ = volume_centroid(obj.vertices, obj.faces)
    hull = _hull_volume(obj.vertices)
    return hull > 0 and abs(hull - volume) <= TOL.convex_volume * hull


def _mesh_key(obj: ObjectMesh, params: dict[str, Any]) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(obj.vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(obj.faces, dtype="<i8").tobytes())
    h.update(json.dumps(params, sort_keys=True).encode())
    return h.hexdigest()


def _hull_fallback(obj: ObjectMesh, why: str) -> Decomposition:
    warnings.warn(
        f"{obj.source}: {why}; colliding with the convex hull instead: the collision surface "
        "bridges every concavity, so fingers in a hollow or a handle touch the hull, not the mesh",
        ExgraspWarning, stacklevel=3)
    return Decomposition((np.array(obj.vertices, dtype=np.float64),), "hull")


def _run_coacd(obj: ObjectMesh, params: dict[str, Any]) -> list[NDArray[np.float64]]:
    import coacd

    coacd.set_log_level("error")
    mesh = coacd.Mesh(np.array(obj.vertices, dtype=np.float64), np.array(obj.faces, dtype=np.int64))
    parts = coacd.run_coacd(mesh, threshold=params["threshold"], seed=params["seed"])
    return [np.asarray(v, dtype=np.float64) for v, _ in parts]


def decompose(
    obj: ObjectMesh, *, method: str = "auto", cache_dir: str | os.PathLike[str] | None = None,
    threshold: float = COACD_THRESHOLD,
) -> Decomposition:
    """Convex pieces of ``obj`` (see the module docstring for the methods).

    Parameters
    ----------
    obj : ObjectMesh
    method : {"auto", "coacd", "hull"}
        ``auto`` and ``coacd``: a convex mesh is its own hull, others go to
        CoACD (falling back to the hull with a warning); ``hull``: the convex
        hull, no warning.
    cache_dir : path, optional
        Cache directory (default :func:`default_cache_dir`).
    threshold : float
        CoACD's concavity threshold.
    """
    if method not in ("auto", "coacd", "hull"):
        raise InputError(f"method: expected one of auto, coacd, hull, got {method!r}")
    if method == "hull":
        return Decomposition((np.array(obj.vertices, dtype=np.float64),), "hull")
    if _is_convex(obj):
        return Decomposition((np.array(obj.vertices, dtype=np.float64),), "convex")
    params = {"threshold": float(threshold), "seed": COACD_SEED, "tool": "coacd"}
    try:
        import coacd  # noqa: F401
    except ImportError:
        return _hull_fallback(obj, "CoACD is not installed (pip install -e '.[sim]' in the exgrasp checkout)")
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = cache / "coacd" / f"{_mesh_key(obj, params)}.npz"
    if path.is_file():
        try:
            with np.load(path) as data:
                pieces = tuple(np.array(data[f"piece_{i}"]) for i in range(len(data.files)))
            if pieces:
                return Decomposition(pieces, "coacd", cached=True)
        except (OSError, ValueError, KeyError):  # a damaged cache file is recomputed
            pass
    try:
        raw = _run_coacd(obj, params)
    except Exception as exc:  # noqa: BLE001 - CoACD raises bare RuntimeErrors and worse
        return _hull_fallback(obj, f"CoACD could not decompose the mesh ({type(exc).__name__}: {exc})")
    total = _hull_volume(np.asarray(obj.vertices, dtype=np.float64))
    pieces = tuple(p for p in raw if len(p) >= 4 and _hull_volume(p) > TOL.piece_volume * total)
    if not pieces:
        return _hull_fallback(obj, "CoACD returned no solid piece")
    buf = io.BytesIO()
    np.savez(buf, **{f"piece_{i}": p for i, p in enumerate(pieces)})
    try:
        from ..formats.atomic import write_atomic

        write_atomic(path, buf.getvalue())
    except OSError as exc:
        warnings.warn(f"{path}: could not cache the CoACD pieces ({exc})", ExgraspWarning, stacklevel=2)
    return Decomposition(pieces, "coacd")


def convex_pieces(
    obj: ObjectMesh, *, method: str = "auto", cache_dir: str | os.PathLike[str] | None = None,
    threshold: float = COACD_THRESHOLD,
) -> tuple[NDArray[np.float64], ...]:
    """Vertex arrays ``(k_i, 3)`` (m, object frame) of convex pieces covering ``obj``.

    See :func:`decompose` (this is its ``pieces``).
    """
    return decompose(obj, method=method, cache_dir=cache_dir, threshold=threshold).pieces


def _along_normal(lo: NDArray[np.float64], hi: NDArray[np.float64], eps: float) -> float:
    """Distance along the line from ``t = 0`` to the collision surface, given the
    intervals ``[lo_i, hi_i]`` of the line inside each piece (empty: ``lo > hi``).

    Inside: the outer end of the run of overlapping intervals that holds 0.
    Outside: the gap to the nearest interval. ``inf`` when the line misses all.
    """
    ok = lo <= hi
    lo, hi = lo[ok], hi[ok]
    if not len(lo):
        return float("inf")
    holds = (lo <= eps) & (hi >= -eps)
    if not holds.any():
        return float(np.minimum(np.abs(lo), np.abs(hi)).min())
    top = float(hi[holds].max())
    while True:  # follow overlapping pieces outward
        more = (lo <= top + eps) & (hi > top + eps)
        if not more.any():
            return abs(top)
        top = float(hi[more].max())


def surface_deviation(
    pieces: tuple[NDArray[np.float64], ...] | list, points: ArrayLike, normals: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Distance from the collision surface (union of ``pieces``) to mesh points.

    Parameters
    ----------
    pieces : sequence of (k_i, 3) float64 arrays
        Convex pieces, m.
    points : (P, 3) array_like
        Points on the mesh surface, m, same frame.
    normals : (P, 3) array_like, optional
        Outward unit normals there. With them, the distance is measured along
        the normal, the way a finger comes in: from ``p`` to where the line
        ``p + t n`` leaves the run of overlapping pieces that holds ``p``
        (``p`` inside the union), or to the nearest piece the line enters
        (``p`` outside). A line that misses every piece falls back to the
        distance below.

    Returns
    -------
    (P,) float64 array, m
        Without normals: for a point inside a piece, its largest depth inside
        any piece (the collision surface is at least that far out); otherwise
        its distance to the nearest piece. Zero where the collision surface
        passes through the point.
    """
    import trimesh

    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    u = None if normals is None else np.atleast_2d(np.asarray(normals, dtype=np.float64))
    depth = np.zeros(len(p))
    los, his = [], []
    verts, faces, offset = [], [], 0
    for piece in pieces:
        hn, hd, tris = hull_halfspaces(piece)
        slack = hd[None, :] - p @ hn.T  # (P, H): >= 0 inside the half-space
        depth = np.maximum(depth, slack.min(axis=1))
        if u is not None:
            rate = u @ hn.T  # d/dt of n_h . (p + t u)
            with np.errstate(divide="ignore", invalid="ignore"):
                bound = slack / rate
            hi = np.where(rate > 0, bound, np.inf).min(axis=1)
            lo = np.where(rate < 0, bound, -np.inf).max(axis=1)
            blocked = ((rate == 0) & (slack < 0)).any(axis=1)
            los.append(np.where(blocked, np.inf, lo))
            his.append(np.where(blocked, -np.inf, hi))
        verts.append(piece)
        faces.append(tris + offset)
        offset += len(piece)
    surface = trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)
    _, gap, _ = trimesh.proximity.closest_point(surface, p)
    euclid = np.where(depth > 0, depth, np.asarray(gap, dtype=np.float64))
    if u is None:
        return euclid
    size = float(np.ptp(np.concatenate(verts), axis=0).max())
    lo_all, hi_all = np.array(los).T, np.array(his).T  # (P, pieces)
    along = np.array([_along_normal(lo_all[i], hi_all[i], TOL.ray_interval * size) for i in range(len(p))])
    return np.where(np.isfinite(along), along, euclid)


def finger_clearance(obj: ObjectMesh, positions: ArrayLike, normals: ArrayLike, radius: float,
                     mesh: Any = None) -> NDArray[np.float64]:
    """How well a sphere finger of ``radius`` touching each contact fits there, m.

    The sphere touching the surface at ``p`` has its centre at ``p + radius n``;
    the return value is the distance from that centre to the mesh, less
    ``radius``. Zero (to rounding) when the sphere touches the mesh only at
    ``p``; negative when it overlaps another part of the object (an inner
    corner, the gap under a handle), where the finger is no point contact.

    Parameters
    ----------
    obj : ObjectMesh
    positions, normals : (N, 3) array_like
        Contacts (m) and outward unit normals.
    radius : float
        m.
    mesh : trimesh.Trimesh, optional
        ``obj`` as a trimesh, to reuse its spatial index across calls.
    """
    import trimesh

    tm = mesh if mesh is not None else obj.to_trimesh()
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    n = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    _, dist, _ = trimesh.proximity.closest_point(tm, p + radius * n)
    return np.asarray(dist, dtype=np.float64) - radius


# --------------------------------------------------------------------------- inertia


def _shell_inertia(vertices: NDArray[np.float64], faces: NDArray[np.int64], mass: float
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centre of mass and inertia (about it) of a uniform thin shell of total ``mass``."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    total = float(area.sum())
    com = (area[:, None] * (a + b + c) / 3.0).sum(axis=0) / total
    a, b, c = a - com, b - com, c - com
    s = a + b + c
    # second moment of a triangle: A/12 (sum v_i v_i^T + s s^T)
    second = (np.einsum("f,fi,fj->ij", area, a, a) + np.einsum("f,fi,fj->ij", area, b, b)
              + np.einsum("f,fi,fj->ij", area, c, c) + np.einsum("f,fi,fj->ij", area, s, s)) / 12.0
    second *= mass / total
    return com, np.trace(second) * np.eye(3) - second


def mesh_inertia(obj: ObjectMesh, mass: float = DEFAULT_MASS
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    """Centre of mass (m), inertia tensor about it (kg m^2) and which model gave them.

    A watertight mesh is a uniform solid; any other mesh a uniform thin shell,
    with an :class:`~exgrasp.errors.ExgraspWarning` (its volume is undefined).
    """
    if not np.isfinite(mass) or mass <= 0:
        raise InputError(f"mass: expected a number > 0 (kg), got {mass!r}")
    v = np.asarray(obj.vertices, dtype=np.float64)
    f = np.asarray(obj.faces, dtype=np.int64)
    if obj.watertight:
        import trimesh

        mesh = trimesh.Trimesh(v, f, process=False)
        volume = float(mesh.volume)
        if volume > 0:
            mesh.density = mass / volume
            return (np.array(mesh.center_mass, dtype=np.float64),
                    np.array(mesh.moment_inertia, dtype=np.float64), "solid")
    warnings.warn(
        f"{obj.source}: the mesh is not watertight, so it has no volume: mass and inertia are "
        "those of a uniform thin shell over its surface", ExgraspWarning, stacklevel=2)
    com, inertia = _shell_inertia(v, f, float(mass))
    return com, inertia, "surface"


# --------------------------------------------------------------------------- MuJoCo


def add_object(
    spec: mujoco.MjSpec,
    obj: ObjectMesh,
    *,
    mass: float = DEFAULT_MASS,
    friction: tuple[float, float, float] = (1.0, 0.02, 0.0001),
    pieces: tuple[NDArray[np.float64], ...] | list | None = None,
    name: str = "object",
    free: bool = True,
    condim: int = 3,
    check_points: ArrayLike | None = None,
    check_normals: ArrayLike | None = None,
    method: str = "auto",
    cache_dir: str | os.PathLike[str] | None = None,
    deviation_tol: float = PHYSICS.deviation,
) -> ObjectInfo:
    """Add ``obj`` to ``spec`` as a body whose collision geoms are convex pieces.

    Parameters
    ----------
    spec : mujoco.MjSpec
    obj : ObjectMesh
        The object, m; the body frame is its frame.
    mass : float
        kg; inertia from the mesh (:func:`mesh_inertia`).
    friction : (3,) floats
        MuJoCo's geom friction (sliding, torsional, rolling).
    pieces : sequence of (k_i, 3) arrays, optional
        Convex pieces to use (else :func:`decompose` with ``method``/``cache_dir``).
    name : str
        Body name; geoms are ``{name}_piece{i}``.
    free : bool
        Give the body a free joint.
    condim : int
        MuJoCo contact dimension of the geoms (1 frictionless, 3 sliding friction).
    check_points : (P, 3) array_like, optional
        Mesh points (finger contacts) where the collision surface is checked;
        a warning names those further than ``deviation_tol`` (m).
    check_normals : (P, 3) array_like, optional
        Their outward normals: the distance is then measured along them
        (:func:`surface_deviation`).
    """
    if pieces is None:
        dec = decompose(obj, method=method, cache_dir=cache_dir)
        pieces_t, used = dec.pieces, dec.method
    else:
        pieces_t, used = tuple(np.asarray(p, dtype=np.float64) for p in pieces), "given"
    com, inertia, inertia_from = mesh_inertia(obj, mass)
    body = spec.worldbody.add_body()
    body.name = name
    if free:
        body.add_freejoint()
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = com.tolist()
    body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
                        inertia[1, 2]]
    geoms = []
    for i, piece in enumerate(pieces_t):
        mesh = spec.add_mesh()
        mesh.name = f"{name}_mesh{i}"
        # vertices only: MuJoCo's compiler makes the mesh their convex hull (which its
        # collision uses anyway); giving scipy's hull faces as well cost 0.4 ms a piece
        mesh.uservert = piece.reshape(-1).tolist()
        geom = body.add_geom()
        geom.name = f"{name}_piece{i}"
        geom.type = _mj().mjtGeom.mjGEOM_MESH
        geom.meshname = mesh.name
        geom.friction = list(friction)
        geom.condim = int(condim)
        geom.density = 0.0
        geom.rgba = [0.8, 0.6, 0.4, 1.0]
        geoms.append(geom.name)
    deviations: tuple[float, ...] = ()
    max_dev = None
    if check_points is not None:
        pts = np.atleast_2d(np.asarray(check_points, dtype=np.float64))
        if len(pts):
            dev = surface_deviation(pieces_t, pts, check_normals)
            deviations = tuple(float(x) for x in dev)
            max_dev = float(dev.max())
            far = np.flatnonzero(dev > deviation_tol)
            if len(far):
                warnings.warn(
                    f"{obj.source}: the collision surface ({used}, {len(pieces_t)} pieces) is more than "
                    f"{deviation_tol * 1e3:g} mm from the mesh at {len(far)} of {len(pts)} contacts "
                    f"(largest {max_dev * 1e3:.3g} mm, contact {int(np.argmax(dev))})",
                    ExgraspWarning, stacklevel=2)
    return ObjectInfo(name, len(pieces_t), used, float(mass), com, inertia, inertia_from, max_dev,
                      deviations, tuple(geoms))


def _mj() -> Any:
    from exgrasp.sim import require_mujoco

    return require_mujoco()

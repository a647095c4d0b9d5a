"""Headless pictures: a depth-buffered software rasteriser in numpy.

No GL context, no display, no GPU: triangles are scan-converted into a z-buffer
(so the mug's handle hides what is behind it), shaded per pixel (Lambert plus
Blinn-Phong, two-sided) and anti-aliased by supersampling.

:func:`render_scene` (object triangles with per-face colours, spheres, surface
splats, overlay polygons) -> an ``(H, W, 3)`` uint8 image per view. Colours are in
:mod:`exgrasp.pictures.palette`, text and panels in :mod:`exgrasp.pictures.compose`,
result files in :mod:`exgrasp.pictures.scene`.

Conventions: world z is up in the pictures; a view is named by where the camera
sits (azimuth about z from +x, elevation above the xy-plane, degrees); the
projection is orthographic with one scale for all views of a picture.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ArgumentError, InputError
from ..tol import TOL
from .palette import BACKGROUND, OBJECT_COLOR

# --------------------------------------------------------------------------- views


@dataclass(frozen=True)
class View:
    """Where the camera sits: ``azimuth`` about +z from +x, ``elevation`` above the xy-plane (deg)."""

    name: str
    azimuth: float
    elevation: float

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit vector from the scene centre towards the camera, shape (3,)."""
        a, e = math.radians(self.azimuth), math.radians(self.elevation)
        return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])

    def basis(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Camera ``right``, ``up`` and ``toward`` (the viewer) unit vectors, each (3,)."""
        toward = self.direction
        world_up = np.array([0.0, 0.0, 1.0])
        if abs(toward[2]) > 0.999:  # looking straight down or up: image up is +y
            world_up = np.array([0.0, 1.0, 0.0])
        right = np.cross(world_up, toward)
        right /= np.linalg.norm(right)
        up = np.cross(toward, right)
        return right, up, toward


#: Named views. ``front``/``back`` are the default pair: oblique, antipodal (every
#: point of a convex object is seen in one of them), ``front`` from -y, a little
#: to the +x side and above, ``back`` from +y, the -x side and below.
NAMED_VIEWS: dict[str, tuple[float, float]] = {
    "front": (-60.0, 25.0),
    "back": (120.0, -25.0),
    "side": (30.0, 25.0),
    "other-side": (-150.0, -25.0),
    "-y": (-90.0, 0.0),
    "+y": (90.0, 0.0),
    "+x": (0.0, 0.0),
    "-x": (180.0, 0.0),
    "top": (-90.0, 90.0),
    "bottom": (-90.0, -90.0),
    "+z": (-90.0, 90.0),
    "-z": (-90.0, -90.0),
}
DEFAULT_VIEWS: tuple[str, ...] = ("front", "back")


def parse_views(spec: str | Sequence[str | View]) -> tuple[View, ...]:
    """Views from ``"front,back"`` or a list of names, ``"AZ:EL"`` degrees or :class:`View` objects."""
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    out: list[View] = []
    for item in items:
        if isinstance(item, View):
            out.append(item)
            continue
        name = str(item).strip()
        if not name:
            continue
        if name in NAMED_VIEWS:
            out.append(View(name, *NAMED_VIEWS[name]))
            continue
        parts = name.split(":")
        try:
            az, el = (float(p) for p in parts)
            if not (math.isfinite(az) and math.isfinite(el)) or abs(el) > 90:
                raise ValueError
        except ValueError:
            raise ArgumentError(
                "views", f"expected names from {', '.join(NAMED_VIEWS)} or AZ:EL in degrees "
                f"(|EL| <= 90), got {name!r}"
            ) from None
        out.append(View(name, az, el))
    if not out:
        raise ArgumentError("views", f"expected at least one view, got {spec!r}")
    return tuple(out)


def parse_size(spec: str | Sequence[int]) -> tuple[int, int]:
    """``(width, height)`` in pixels from ``"WxH"`` or a pair; each within [16, 8192]."""
    try:
        if isinstance(spec, str):
            w, h = (int(p) for p in spec.lower().split("x"))
        else:
            w, h = (int(p) for p in spec)
    except (ValueError, TypeError):
        raise ArgumentError("size", f"expected WxH in pixels (for example 512x512), got {spec!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise ArgumentError("size", f"expected each side within [16, 8192] pixels, got {spec!r}")
    return w, h


# --------------------------------------------------------------------------- geometry helpers


def crease_normals(vertices: ArrayLike, faces: ArrayLike, angle: float = 35.0) -> NDArray[np.float64]:
    """Per-corner shading normals, smooth across edges flatter than ``angle`` degrees.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like of int, shape (F, 3)
    angle : float
        Crease angle, degrees: faces meeting at a vertex contribute to each
        other's corner normal only if their normals differ by less.

    Returns
    -------
    ndarray, shape (F, 3, 3)
        Unit normals at the three corners of each face (the face normal where
        nothing else qualifies).
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area2 = np.linalg.norm(cross, axis=1)
    fn = cross / np.maximum(area2, 1e-300)[:, None]
    nf = len(f)
    corner_face = np.repeat(np.arange(nf), 3)
    corner_vert = f.ravel()
    order = np.argsort(corner_vert, kind="stable")
    cv = corner_vert[order]
    cf = corner_face[order]
    starts = np.flatnonzero(np.r_[True, cv[1:] != cv[:-1]])
    sizes = np.diff(np.r_[starts, len(cv)])
    group = np.repeat(np.arange(len(starts)), sizes)
    rep = sizes[group]                                     # partners of each sorted corner
    i_idx = np.repeat(np.arange(len(cv)), rep)
    offs = np.arange(rep.sum()) - np.repeat(np.cumsum(rep) - rep, rep)
    j_idx = starts[group][i_idx] + offs
    fi, fj = cf[i_idx], cf[j_idx]
    ok = np.einsum("ij,ij->i", fn[fi], fn[fj]) >= math.cos(math.radians(angle))
    contrib = fn[fj] * (area2[fj] * ok)[:, None]
    acc = np.zeros((len(cv), 3))
    np.add.at(acc, i_idx, contrib)
    norm = np.linalg.norm(acc, axis=1)
    sorted_normals = np.where(norm[:, None] > 0, acc / np.maximum(norm, 1e-300)[:, None], fn[cf])
    out = np.empty((len(cv), 3))
    out[order] = sorted_normals
    return out.reshape(nf, 3, 3)


_SPHERE_CACHE: dict[int, tuple[NDArray[np.float64], NDArray[np.int64]]] = {}


def unit_sphere(subdivisions: int = 2) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Icosphere of radius 1: vertices (V, 3), faces (F, 3), outward winding."""
    if subdivisions not in _SPHERE_CACHE:
        t = (1.0 + 5 ** 0.5) / 2.0
        v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                      [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                     dtype=np.float64)
        f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                      [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                      [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                      [8, 6, 7], [9, 8, 1]], dtype=np.int64)
        v /= np.linalg.norm(v, axis=1)[:, None]
        for _ in range(subdivisions):
            edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
            uniq, inv = np.unique(edges, axis=0, return_inverse=True)
            mid = v[uniq].mean(axis=1)
            mid /= np.linalg.norm(mid, axis=1)[:, None]
            m = inv.reshape(3, -1).T + len(v)              # midpoints of edges 01, 12, 20
            v = np.vstack([v, mid])
            a, b, c = f[:, 0], f[:, 1], f[:, 2]
            m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
            f = np.concatenate([np.stack([a, m01, m20], 1), np.stack([b, m12, m01], 1),
                                np.stack([c, m20, m12], 1), np.stack([m01, m12, m20], 1)])
        _SPHERE_CACHE[subdivisions] = (v, f)
    v, f = _SPHERE_CACHE[subdivisions]
    return v.copy(), f.copy()


def disc_triangles(
    centers: ArrayLike, normals: ArrayLike, radii: ArrayLike, segments: int = 8
) -> NDArray[np.float64]:
    """Flat discs as triangle fans: ``(K * segments, 3, 3)`` corners, wound to face ``normals``."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(c),))
    n = n / np.linalg.norm(n, axis=1)[:, None]
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u, axis=1)[:, None]
    w = np.cross(n, u)
    ang = np.linspace(0.0, 2 * np.pi, segments + 1)
    ring = (c[:, None, :] + r[:, None, None] * (np.cos(ang)[None, :, None] * u[:, None, :]
                                                + np.sin(ang)[None, :, None] * w[:, None, :]))
    tris = np.stack([np.repeat(c[:, None, :], segments, 1), ring[:, :-1], ring[:, 1:]], axis=2)
    return tris.reshape(-1, 3, 3)


def polygon_triangles(polygon: ArrayLike) -> NDArray[np.float64]:
    """Fan triangulation of a planar convex polygon (P, 3) -> (P - 2, 3, 3)."""
    p = np.asarray(polygon, dtype=np.float64).reshape(-1, 3)
    if len(p) < 3:
        return np.zeros((0, 3, 3))
    idx = np.arange(1, len(p) - 1)
    return np.stack([np.repeat(p[:1], len(idx), 0), p[idx], p[idx + 1]], axis=1)


# --------------------------------------------------------------------------- scene arrays


@dataclass(frozen=True)
class Splats:
    """Coloured round marks painted onto the object's surface (sample-method regions).

    A pixel of the object takes the colour of the nearest splat centre within
    that splat's radius whose normal agrees with the surface's (so marks do not
    leak across sharp edges or thin walls). Where a splat belongs to several
    classes (overlapping regions) the pixel shows diagonal stripes of their colours.

    Attributes
    ----------
    positions, normals : ndarray, shape (K, 3)
    radii : ndarray, shape (K,)
        In scene units.
    membership : ndarray of bool, shape (K, N)
    colors : ndarray, shape (N, 3)
        RGB in [0, 1], one per class.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    radii: NDArray[np.float64]
    membership: NDArray[np.bool_]
    colors: NDArray[np.float64]

    @classmethod
    def of(cls, positions: ArrayLike, normals: ArrayLike, radii: ArrayLike, membership: ArrayLike,
           colors: ArrayLike) -> Splats:
        p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        n = n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
        r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(p),)).copy()
        m = np.asarray(membership, dtype=bool)
        col = np.asarray(colors, dtype=np.float64).reshape(-1, 3)
        if m.ndim == 1:  # class index per splat
            idx = m.astype(np.int64) if m.dtype != bool else np.zeros(len(p), np.int64)
            m = np.zeros((len(p), len(col)), dtype=bool)
            m[np.arange(len(p)), idx] = True
        if m.shape != (len(p), len(col)):
            raise InputError(f"splats: membership shape {m.shape} != ({len(p)}, {len(col)})")
        return cls(p, n, r, m, col)


@dataclass(frozen=True)
class Spheres:
    """Shaded balls (the example's contacts): centres (M, 3), radii (M,), colours (M, 3), labels."""

    centers: NDArray[np.float64]
    radii: NDArray[np.float64]
    colors: NDArray[np.float64]
    labels: tuple[str, ...] = ()


@dataclass(frozen=True)
class Overlay:
    """Polygons drawn over the surface (projection patches): triangles (T, 3, 3), colours (T, 3).

    Offset them along their normal before passing them (see :func:`offset_triangles`).
    """

    triangles: NDArray[np.float64]
    colors: NDArray[np.float64]


def offset_triangles(triangles: ArrayLike, normals: ArrayLike, distance: float) -> NDArray[np.float64]:
    """Triangles (T, 3, 3) moved by ``distance`` along their normals (T, 3) or one normal (3,)."""
    t = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    n = np.broadcast_to(np.asarray(normals, dtype=np.float64), (len(t), 3))
    n = n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    return t + distance * n[:, None, :]


@dataclass(frozen=True)
class _Soup:
    tris: NDArray[np.float64]      # (T, 3, 3) world corners
    normals: NDArray[np.float64]   # (T, 3, 3) corner shading normals
    geo: NDArray[np.float64]       # (T, 3) geometric unit normals (winding)
    colors: NDArray[np.float64]    # (T, 3)
    kind: NDArray[np.int8]         # 0 object, 1 overlay, 2 sphere
    group: NDArray[np.int32]       # outline groups: 0 object and overlays, 1 + m sphere m


KIND_OBJECT, KIND_OVERLAY, KIND_SPHERE = 0, 1, 2


def _soup(vertices: NDArray[np.float64], faces: NDArray[np.int64], face_colors: NDArray[np.float64],
          spheres: Spheres | None, overlays: Sequence[Overlay]) -> _Soup:
    tris = [vertices[faces]]
    normals = [crease_normals(vertices, faces)]
    colors = [face_colors]
    kind = [np.zeros(len(faces), np.int8)]
    group = [np.zeros(len(faces), np.int32)]
    for ov in overlays:
        t = np.asarray(ov.triangles, dtype=np.float64).reshape(-1, 3, 3)
        if not len(t):
            continue
        g = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        g /= np.maximum(np.linalg.norm(g, axis=1), 1e-300)[:, None]
        tris.append(t)
        normals.append(np.repeat(g[:, None, :], 3, 1))
        colors.append(np.broadcast_to(np.asarray(ov.colors, dtype=np.float64), (len(t), 3)))
        kind.append(np.full(len(t), KIND_OVERLAY, np.int8))
        group.append(np.zeros(len(t), np.int32))
    if spheres is not None and len(spheres.centers):
        sv, sf = unit_sphere(2)
        for m, (c, r) in enumerate(zip(spheres.centers, spheres.radii, strict=True)):
            tris.append(c + r * sv[sf])
            normals.append(sv[sf])
            colors.append(np.broadcast_to(spheres.colors[m], (len(sf), 3)))
            kind.append(np.full(len(sf), KIND_SPHERE, np.int8))
            group.append(np.full(len(sf), 1 + m, np.int32))
    T = np.concatenate(tris)
    g = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    g /= np.maximum(np.linalg.norm(g, axis=1), 1e-300)[:, None]
    return _Soup(T, np.concatenate(normals), g, np.concatenate(colors), np.concatenate(kind),
                 np.concatenate(group))


# --------------------------------------------------------------------------- rasteriser


_SMALL_BOX = 40
"""Triangles whose pixel bounding box is at most this many pixels a side are rasterised in
vectorised passes; larger ones one at a time."""
_CANDIDATES = 1 << 21
"""Candidate pixels tested per vectorised pass (bounds the temporaries, about 50 MB)."""


def rasterize(screen: NDArray[np.float64], depth: NDArray[np.float64], width: int,
              height: int) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.float64]]:
    """Scan-convert triangles into a depth buffer (smaller depth is nearer).

    Parameters
    ----------
    screen : ndarray, shape (T, 3, 2)
        Corner positions in pixels (x right, y down; pixel ``(i, j)`` has its
        centre at ``(i + 0.5, j + 0.5)``).
    depth : ndarray, shape (T, 3)
        Corner depths, any units, increasing away from the viewer.
    width, height : int

    Returns
    -------
    zbuf : ndarray, shape (height, width)
        Nearest depth, ``inf`` where no triangle covers the pixel centre.
    ids : ndarray of int32, shape (height, width)
        Index of the nearest triangle, -1 for background.
    coef : ndarray, shape (T, 3, 3)
        ``coef[t, k] = (a, b, c)``: barycentric ``k`` of triangle ``t`` is
        ``a x + b y + c`` at pixel position ``(x, y)`` (zero for degenerate triangles).
    """
    s = np.asarray(screen, dtype=np.float64)
    z = np.asarray(depth, dtype=np.float64)
    x0, y0 = s[:, 0, 0], s[:, 0, 1]
    x1, y1 = s[:, 1, 0], s[:, 1, 1]
    x2, y2 = s[:, 2, 0], s[:, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    ok = np.abs(area) > TOL.raster_area
    inv = np.where(ok, 1.0 / np.where(ok, area, 1.0), 0.0)
    coef = np.empty((len(s), 3, 3))
    # lambda_0 from edge (1, 2), lambda_1 from edge (2, 0), lambda_2 from edge (0, 1)
    for k, (xa, ya, xb, yb) in enumerate(((x1, y1, x2, y2), (x2, y2, x0, y0), (x0, y0, x1, y1))):
        coef[:, k, 0] = (ya - yb) * inv
        coef[:, k, 1] = (xb - xa) * inv
        coef[:, k, 2] = (xa * yb - xb * ya) * inv
    zc = np.einsum("tk,tkj->tj", z, coef)                 # depth = a x + b y + c
    lo_x = np.clip(np.ceil(s[:, :, 0].min(1) - 0.5), 0, width).astype(np.int64)
    hi_x = np.clip(np.floor(s[:, :, 0].max(1) - 0.5), -1, width - 1).astype(np.int64)
    lo_y = np.clip(np.ceil(s[:, :, 1].min(1) - 0.5), 0, height).astype(np.int64)
    hi_y = np.clip(np.floor(s[:, :, 1].max(1) - 0.5), -1, height - 1).astype(np.int64)
    todo = np.flatnonzero(ok & (hi_x >= lo_x) & (hi_y >= lo_y))
    zbuf = np.full((height, width), np.inf, dtype=np.float32)
    ids = np.full((height, width), -1, dtype=np.int32)
    tol = -TOL.raster_inside
    # Small triangles are the bulk of a fine mesh (82k faces: 9 s one box at a time, issue
    # 11): those whose bounding box is at most _SMALL_BOX pixels a side go in vectorised
    # passes, one per box size, every covered pixel a candidate; the nearest candidate of
    # each pixel wins. The few larger ones are scanned one bounding box at a time after.
    bw = hi_x - lo_x + 1
    bh = hi_y - lo_y + 1
    small = todo[(bw[todo] <= _SMALL_BOX) & (bh[todo] <= _SMALL_BOX)]
    pix_c, z_c, t_c = [], [], []
    key = bw[small] * (_SMALL_BOX + 1) + bh[small]
    for k in np.unique(key).tolist():
        group = small[key == k]
        w_k, h_k = divmod(k, _SMALL_BOX + 1)
        step = max(1, _CANDIDATES // (w_k * h_k))
        for start in range(0, len(group), step):
            tri = group[start:start + step]
            px = (lo_x[tri][:, None] + np.arange(w_k)[None, :] + 0.5)[:, None, :]   # (t, 1, w)
            py = (lo_y[tri][:, None] + np.arange(h_k)[None, :] + 0.5)[:, :, None]   # (t, h, 1)
            c = coef[tri]
            inside = np.ones((len(tri), h_k, w_k), dtype=bool)
            for j in range(3):
                inside &= (c[:, j, 0, None, None] * px + c[:, j, 1, None, None] * py
                           + c[:, j, 2, None, None]) >= tol
            ti, yi, xi = np.nonzero(inside)
            if not len(ti):
                continue
            t = tri[ti]
            x = px[ti, 0, xi]
            y = py[ti, yi, 0]
            z_c.append(zc[t, 0] * x + zc[t, 1] * y + zc[t, 2])
            pix_c.append(lo_y[t] * width + lo_x[t] + yi * width + xi)
            t_c.append(t)
    if pix_c:
        pix = np.concatenate(pix_c)
        zz = np.concatenate(z_c)
        t1 = np.concatenate(t_c)
        # the nearest candidate of each pixel; of equally near ones, the lowest index
        zmin = np.full(width * height, np.inf)
        np.minimum.at(zmin, pix, zz)
        win = zz == zmin[pix]
        idmin = np.full(width * height, np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(idmin, pix[win], t1[win])
        hit = np.flatnonzero(np.isfinite(zmin))
        zbuf.ravel()[hit] = zmin[hit]
        ids.ravel()[hit] = idmin[hit]
    multi = np.setdiff1d(todo, small, assume_unique=True)
    lx, hx, ly, hy = lo_x.tolist(), hi_x.tolist(), lo_y.tolist(), hi_y.tolist()
    for t in multi.tolist():
        xs = np.arange(lx[t], hx[t] + 1) + 0.5
        ys = (np.arange(ly[t], hy[t] + 1) + 0.5)[:, None]
        c = coef[t]
        inside = ((c[0, 0] * xs + c[0, 1] * ys + c[0, 2] >= tol)
                  & (c[1, 0] * xs + c[1, 1] * ys + c[1, 2] >= tol)
                  & (c[2, 0] * xs + c[2, 1] * ys + c[2, 2] >= tol))
        if not inside.any():
            continue
        zz = zc[t, 0] * xs + zc[t, 1] * ys + zc[t, 2]
        zsub = zbuf[ly[t]:hy[t] + 1, lx[t]:hx[t] + 1]
        upd = inside & (zz < zsub)
        zsub[upd] = zz[upd]
        ids[ly[t]:hy[t] + 1, lx[t]:hx[t] + 1][upd] = t
    return zbuf, ids, coef


@dataclass(frozen=True)
class Frame:
    """Orthographic framing shared by every view of a picture: ``center`` (3,), ``radius`` (scene units)."""

    center: NDArray[np.float64]
    radius: float

    @classmethod
    def around(cls, points: ArrayLike, margin: float = 1.06) -> Frame:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        lo, hi = p.min(0), p.max(0)
        c = (lo + hi) / 2.0
        r = float(np.linalg.norm(p - c, axis=1).max()) * margin
        return cls(c, r if r > 0 else 1.0)


@dataclass(frozen=True)
class Rendered:
    """One view: ``image`` (H, W, 3) uint8 and where each sphere landed (for labels)."""

    image: NDArray[np.uint8]
    sphere_xy: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    sphere_visible: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))
    sphere_radius_px: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


_LIGHTS_CAM = np.array([[-0.35, 0.45, 0.82], [0.55, -0.20, 0.81], [0.0, -0.9, 0.45]])
_LIGHT_POWER = np.array([0.55, 0.22, 0.12])
_AMBIENT = 0.30
_CHUNK = 1 << 15  # pixels shaded per batch: small temporaries stay in the allocator's cache


def _dot3(a: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise ``a @ v`` for (P, 3) rows and a (3,) vector, without a slow 3-wide matmul."""
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def _interp(lam: tuple[NDArray[np.float64], ...], corners: NDArray[np.float64]) -> NDArray[np.float64]:
    """Barycentric interpolation: corners (P, 3, 3) -> (P, 3)."""
    return (lam[0][:, None] * corners[:, 0] + lam[1][:, None] * corners[:, 1]
            + lam[2][:, None] * corners[:, 2])


def _shade_pixels(soup: _Soup, splats: Splats | None, tree: Any, may_splat: NDArray[np.bool_],
                  t: NDArray[np.int64], px: NDArray[np.float64], py: NDArray[np.float64],
                  zval: NDArray[np.float64], coef: NDArray[np.float64],
                  basis: tuple[NDArray[np.float64], ...], unproject: Any,
                  stripe_px: float) -> NDArray[np.float64]:
    """Colours (P, 3) of triangle ``t`` (P,) at pixel positions ``px, py``; ``zval`` (T, 3) corner depths."""
    right, up, toward = basis
    c = coef[t]
    lam = [c[:, k, 0] * px + c[:, k, 1] * py + c[:, k, 2] for k in range(3)]
    lam = [np.maximum(v, 0.0) for v in lam]
    tot = np.maximum(lam[0] + lam[1] + lam[2], 1e-12)
    lam = tuple(v / tot for v in lam)
    nrm = _interp(lam, soup.normals[t])
    albedo = soup.colors[t].copy()
    kind = soup.kind[t]
    if splats is not None and tree is not None:
        on_obj = np.flatnonzero(may_splat[t])
        if len(on_obj):
            to = t[on_obj]
            lo = tuple(v[on_obj] for v in lam)
            zd = zval[to]
            pos = unproject(px[on_obj], py[on_obj], lo[0] * zd[:, 0] + lo[1] * zd[:, 1] + lo[2] * zd[:, 2])
            dist, near = tree.query(pos, k=1, distance_upper_bound=float(splats.radii.max()))
            hit = np.isfinite(dist)
            near_c = np.where(hit, near, 0)
            hit &= dist <= splats.radii[near_c]
            sn = splats.normals[near_c]
            g = soup.geo[to]
            hit &= (sn[:, 0] * g[:, 0] + sn[:, 1] * g[:, 1] + sn[:, 2] * g[:, 2]) > 0.7
            sel = on_obj[hit]
            mem = splats.membership[near_c[hit]]                 # (P', N)
            count = mem.sum(1)
            # overlapping regions: diagonal stripes, the j-th member's colour on stripe j
            stripe = ((px[sel] + py[sel]) // stripe_px).astype(np.int64) % np.maximum(count, 1)
            rank = np.cumsum(mem, axis=1) - 1
            pick = np.argmax(mem & (rank == stripe[:, None]), axis=1)
            albedo[sel] = splats.colors[pick]
    nx, ny, nz = _dot3(nrm, right), _dot3(nrm, up), _dot3(nrm, toward)
    inv = 1.0 / np.maximum(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-12)
    inv = np.where(nz < 0, -inv, inv)                          # two-sided: face the viewer
    nx, ny, nz = nx * inv, ny * inv, nz * inv
    lights = _LIGHTS_CAM / np.linalg.norm(_LIGHTS_CAM, axis=1)[:, None]
    half = lights + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half, axis=1)[:, None]
    sphere = kind == KIND_SPHERE
    shin = np.where(sphere, 60.0, 24.0)
    spec_k = np.where(sphere, 0.45, 0.10)
    diffuse = np.full(len(t), _AMBIENT)
    spec = np.zeros(len(t))
    for L, H_, power in zip(lights, half, _LIGHT_POWER, strict=True):
        diffuse += power * np.maximum(nx * L[0] + ny * L[1] + nz * L[2], 0.0)
        spec += power * np.maximum(nx * H_[0] + ny * H_[1] + nz * H_[2], 0.0) ** shin
    out = albedo * diffuse[:, None] + (spec_k * spec)[:, None]
    return np.minimum(out, 1.0)


def _shade_view(soup: _Soup, splats: Splats | None, view: View, frame: Frame, width: int,
                height: int, ss: int, outline: bool) -> Rendered:
    W, H = width * ss, height * ss
    basis = view.basis()
    right, up, toward = basis
    scale = 0.5 * min(W, H) / frame.radius                    # pixels per scene unit
    rel = soup.tris - frame.center
    sx = W / 2.0 + (rel @ right) * scale
    sy = H / 2.0 - (rel @ up) * scale
    depth = -(rel @ toward)                                   # larger is farther
    zbuf, ids, coef = rasterize(np.stack([sx, sy], -1), depth, W, H)
    flat = np.flatnonzero(ids.ravel() >= 0)
    tree = None
    may_splat = np.zeros(len(soup.tris), dtype=bool)
    if splats is not None and len(splats.positions):
        from scipy.spatial import cKDTree

        tree = cKDTree(splats.positions)
        obj = np.flatnonzero(soup.kind == KIND_OBJECT)
        cen = soup.tris[obj].mean(axis=1)
        reach = np.linalg.norm(soup.tris[obj] - cen[:, None, :], axis=2).max(1) + splats.radii.max()
        d, _ = tree.query(cen, k=1)
        may_splat[obj[d <= reach]] = True

    def unproject(px: NDArray[np.float64], py: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray:
        return (frame.center + ((px - W / 2.0) / scale)[:, None] * right
                + ((H / 2.0 - py) / scale)[:, None] * up - z[:, None] * toward)

    # Shade once per (output pixel, triangle) at the output pixel's centre, like
    # multisampling: coverage and depth are resolved per sub-sample, colour is not.
    tids = ids.ravel()[flat].astype(np.int64)
    out_pix = (flat // W // ss) * width + (flat % W) // ss
    key, inv = np.unique(out_pix * len(soup.tris) + tids, return_inverse=True)
    inv = inv.reshape(-1)
    ut = key % len(soup.tris)
    uo = key // len(soup.tris)
    ucol = np.empty((len(key), 3), dtype=np.float32)
    for i in range(0, len(key), _CHUNK):
        t = ut[i:i + _CHUNK]
        o = uo[i:i + _CHUNK]
        px = ((o % width) + 0.5) * ss
        py = ((o // width) + 0.5) * ss
        ucol[i:i + _CHUNK] = _shade_pixels(soup, splats, tree, may_splat, t, px, py, depth, coef, basis,
                                           unproject, 6.0 * ss)
    # resolve: each output pixel averages its ss x ss sub-samples (background where none)
    bg = np.asarray(BACKGROUND, dtype=np.float64)
    n_out = width * height
    acc = np.empty((n_out, 3))
    sub_col = ucol[inv]                                       # (P, 3) colour of each covered sub-sample
    for ch in range(3):
        acc[:, ch] = bg[ch] * ss * ss + np.bincount(out_pix, weights=sub_col[:, ch] - bg[ch],
                                                    minlength=n_out)
    if outline:
        grp = np.where(ids >= 0, soup.group[np.maximum(ids, 0)], -1)
        edge = np.zeros((H, W), dtype=bool)
        jump = 0.04 * frame.radius                            # depth jump marking an occluding edge
        for a, b, sl_a, sl_b in (
            (grp[:, :-1], grp[:, 1:], (slice(None), slice(None, -1)), (slice(None), slice(1, None))),
            (grp[:-1, :], grp[1:, :], (slice(None, -1), slice(None)), (slice(1, None), slice(None))),
        ):
            za, zb = zbuf[sl_a], zbuf[sl_b]
            with np.errstate(invalid="ignore"):
                diff = (a != b) | (np.abs(za - zb) > jump)
            edge[sl_a] |= diff
            edge[sl_b] |= diff
        e = np.flatnonzero(edge.ravel())
        val = np.broadcast_to(bg, (len(e), 3)).copy()
        pos = np.searchsorted(flat, e)
        covered = (pos < len(flat)) & (flat[np.minimum(pos, len(flat) - 1)] == e)
        val[covered] = sub_col[pos[covered]]
        eo = (e // W // ss) * width + (e % W) // ss
        for ch in range(3):                                   # an edge sub-sample becomes v * 0.25 + 0.05
            acc[:, ch] += np.bincount(eo, weights=val[:, ch] * -0.75 + 0.05, minlength=n_out)
    out = acc.reshape(height, width, 3) / (ss * ss)
    image = np.clip(np.round(out * 255.0), 0, 255).astype(np.uint8)
    return Rendered(image)


def render_scene(
    vertices: ArrayLike,
    faces: ArrayLike,
    face_colors: ArrayLike | None = None,
    *,
    spheres: Spheres | None = None,
    splats: Splats | None = None,
    overlays: Sequence[Overlay] = (),
    views: str | Sequence[str | View] = DEFAULT_VIEWS,
    size: tuple[int, int] = (512, 512),
    supersample: int = 3,
    outline: bool = True,
    frame: Frame | None = None,
) -> list[Rendered]:
    """Render a triangle mesh with coloured faces, spheres, splats and overlays.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like of int, shape (F, 3)
    face_colors : array_like, shape (F, 3) or (3,), optional
        RGB in [0, 1]; light grey by default.
    spheres, splats, overlays : optional
        See :class:`Spheres`, :class:`Splats`, :class:`Overlay`.
    views : str or sequence
        See :func:`parse_views`.
    size : (int, int)
        Width and height of each view, pixels.
    supersample : int
        Samples per pixel along each axis (anti-aliasing); 1 turns it off.
    outline : bool
        Dark lines at silhouettes and occluding edges.
    frame : Frame, optional
        Centre and radius to frame; by default the bounding sphere of everything.

    Returns
    -------
    list of Rendered
        One per view; ``.image`` is (H, W, 3) uint8.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    fc = np.broadcast_to(
        np.asarray(OBJECT_COLOR if face_colors is None else face_colors, dtype=np.float64), (len(f), 3)
    )
    width, height = parse_size(size)
    ss = int(supersample)
    if ss < 1 or ss > 8:
        raise InputError(f"supersample: expected an integer in [1, 8], got {supersample!r}")
    soup = _soup(v, f, fc, spheres, overlays)
    if frame is None:
        pts = [v]
        if spheres is not None and len(spheres.centers):
            pts.append((spheres.centers[:, None, :] + spheres.radii[:, None, None]
                        * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1],
                                    [0, 0, -1]])).reshape(-1, 3))
        frame = Frame.around(np.concatenate(pts))
    out = []
    for view in parse_views(views):
        r = _shade_view(soup, splats, view, frame, width, height, ss, outline)
        if spheres is not None and len(spheres.centers):
            r = _locate_spheres(r, spheres, view, frame, width, height, soup, ss)
        out.append(r)
    return out


def _locate_spheres(r: Rendered, spheres: Spheres, view: View, frame: Frame, width: int, height: int,
                    soup: _Soup, ss: int) -> Rendered:
    """Screen position of each sphere's centre and whether its front point is visible."""
    right, up, toward = view.basis()
    scale = 0.5 * min(width, height) / frame.radius
    rel = spheres.centers - frame.center
    x = width / 2.0 + (rel @ right) * scale
    y = height / 2.0 - (rel @ up) * scale
    # visible if no object triangle is nearer at the centre pixel than the sphere's front
    front = spheres.centers + spheres.radii[:, None] * toward
    obj = soup.tris[soup.kind != KIND_SPHERE]
    visible = np.ones(len(x), dtype=bool)
    if len(obj):
        origin = front + toward * (4 * frame.radius)
        visible = ~_segments_hit(origin, front + toward * TOL.ray_offset * frame.radius, obj)
    return Rendered(r.image, np.stack([x, y], -1), visible, spheres.radii * scale)


def _segments_hit(a: NDArray[np.float64], b: NDArray[np.float64],
                  tris: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each segment a[i] -> b[i] crosses any triangle (Moller-Trumbore), shape (M,)."""
    d = b - a
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    out = np.zeros(len(a), dtype=bool)
    for i in range(len(a)):
        p = np.cross(d[i], e2)
        det = np.einsum("ij,ij->i", e1, p)
        good = np.abs(det) > TOL.ray_det
        inv = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
        s = a[i] - tris[:, 0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d[i]) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        out[i] = bool(np.any(good & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < 1)))
    return out

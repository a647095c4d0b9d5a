"""Headless pictures of contact regions: a depth-buffered software rasteriser in numpy.

No GL context, no display, no GPU: triangles are scan-converted into a z-buffer
(so the mug's handle hides what is behind it), shaded per pixel (Lambert plus
Blinn-Phong, two-sided) and anti-aliased by supersampling. Text (title, legend,
labels) is drawn with Pillow.

Two levels:

- arrays: :func:`render_scene` (object triangles with per-face colours, spheres,
  surface splats, overlay polygons) -> an ``(H, W, 3)`` uint8 image per view;
  :func:`palette`, :func:`parse_views`, :func:`compose` for the figures code;
- ``regions.json``: :func:`region_scene` reads a result file into a
  :class:`RegionScene` (the placed mesh, colours, splats, patches, title, legend)
  that :func:`render_regions` draws and :mod:`exgrasp.export` and
  :mod:`exgrasp.viewer` reuse; :func:`render_regions_file` writes the PNG.

Conventions: world z is up in the pictures; a view is named by where the camera
sits (azimuth about z from +x, elevation above the xy-plane, degrees); the
projection is orthographic with one scale for all views of a picture.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

# --------------------------------------------------------------------------- palette

#: Okabe & Ito (2008) without black: 7 colours distinct for the common colour-vision deficiencies.
OKABE_ITO: tuple[str, ...] = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00",
                              "#CC79A7")
#: Paul Tol's 'muted' qualitative scheme (9 colours, without its pale grey for bad data).
TOL_MUTED: tuple[str, ...] = ("#CC6677", "#332288", "#DDCC77", "#117733", "#88CCEE", "#882255",
                              "#44AA99", "#999933", "#AA4499")
#: Past 9: colours from Paul Tol's 'vibrant' and 'light' schemes chosen to stay apart from
#: the muted ones (orange, pear, blue, magenta, pink, brown, red, grey-blue).
TOL_EXTRA: tuple[str, ...] = ("#EE7733", "#BBCC33", "#0077BB", "#EE3377", "#FFAABB", "#663300",
                              "#CC3311", "#77AADD")

OBJECT_COLOR = (0.80, 0.80, 0.80)
BACKGROUND = (1.0, 1.0, 1.0)


def _hex(c: str) -> tuple[float, float, float]:
    return tuple(int(c[i:i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]


def palette(n: int) -> NDArray[np.float64]:
    """``n`` colour-blind-safe region colours, RGB in [0, 1], shape (n, 3).

    Up to 7: Okabe-Ito (without black); 8 to 9: Paul Tol's 'muted' scheme; 10 to
    17: muted followed by :data:`TOL_EXTRA`; beyond: golden-angle hues with
    alternating lightness (distinct, but no scheme stays colour-blind safe with
    that many classes: the pictures also label every contact with its index).
    """
    if n < 0:
        raise InputError(f"palette: expected a count >= 0, got {n}")
    if n <= len(OKABE_ITO):
        return np.array([_hex(c) for c in OKABE_ITO[:n]], dtype=np.float64).reshape(n, 3)
    base = [_hex(c) for c in TOL_MUTED + TOL_EXTRA]
    import colorsys

    k = 0
    while len(base) < n:
        hue = (k * 0.381966) % 1.0
        light = (0.42, 0.62, 0.52)[k % 3]
        base.append(colorsys.hls_to_rgb(hue, light, 0.65))
        k += 1
    return np.array(base[:n], dtype=np.float64)


def to_hex(color: ArrayLike) -> str:
    """``#RRGGBB`` for an RGB colour in [0, 1]."""
    c = np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0)
    return "#" + "".join(f"{int(round(v * 255)):02X}" for v in c[:3])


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
            raise InputError(
                f"--views: expected names from {', '.join(NAMED_VIEWS)} or AZ:EL in degrees "
                f"(|EL| <= 90), got {name!r}"
            ) from None
        out.append(View(name, az, el))
    if not out:
        raise InputError(f"--views: expected at least one view, got {spec!r}")
    return tuple(out)


def parse_size(spec: str | Sequence[int]) -> tuple[int, int]:
    """``(width, height)`` in pixels from ``"WxH"`` or a pair; each within [16, 8192]."""
    try:
        if isinstance(spec, str):
            w, h = (int(p) for p in spec.lower().split("x"))
        else:
            w, h = (int(p) for p in spec)
    except (ValueError, TypeError):
        raise InputError(f"--size: expected WxH in pixels (for example 512x512), got {spec!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise InputError(f"--size: expected each side within [16, 8192] pixels, got {spec!r}")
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
    ok = np.abs(area) > 1e-12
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
    tol = -1e-9
    # One pixel triangles are the bulk of a fine mesh: do those in one vectorised
    # pass (nearest first), the rest one bounding box at a time.
    single = todo[(hi_x[todo] == lo_x[todo]) & (hi_y[todo] == lo_y[todo])]
    px = lo_x[single] + 0.5
    py = lo_y[single] + 0.5
    lam = coef[single, :, 0] * px[:, None] + coef[single, :, 1] * py[:, None] + coef[single, :, 2]
    inside = (lam >= tol).all(1)
    t1 = single[inside]
    if len(t1):
        zz = zc[t1, 0] * px[inside] + zc[t1, 1] * py[inside] + zc[t1, 2]
        pix = lo_y[t1] * width + lo_x[t1]
        order = np.lexsort((zz, pix))                      # by pixel, nearest first
        pix, zz, t1 = pix[order], zz[order], t1[order]
        first = np.r_[True, pix[1:] != pix[:-1]]
        zbuf.ravel()[pix[first]] = zz[first]
        ids.ravel()[pix[first]] = t1[first]
    multi = np.setdiff1d(todo, single, assume_unique=True)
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
        visible = ~_segments_hit(origin, front + toward * 1e-9 * frame.radius, obj)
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
        good = np.abs(det) > 1e-18
        inv = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
        s = a[i] - tris[:, 0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d[i]) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        out[i] = bool(np.any(good & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < 1)))
    return out


# --------------------------------------------------------------------------- text and composition


def _font(size: int) -> Any:
    from PIL import ImageFont

    for path in ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",):
        if os.path.exists(path):
            try:
                return ImageFont.truetype(path, size)
            except OSError:
                pass
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: bitmap font only
        return ImageFont.load_default()


@dataclass(frozen=True)
class LegendEntry:
    """One legend line: a swatch ``color`` (3,) and its ``text``."""

    color: tuple[float, float, float]
    text: str


def compose(
    panels: Sequence[Rendered | NDArray[np.uint8]],
    *,
    title: str = "",
    captions: Sequence[str] = (),
    legend: Sequence[LegendEntry] = (),
    labels: bool = True,
    label_texts: Sequence[str] = (),
    font_size: int = 15,
) -> NDArray[np.uint8]:
    """Panels side by side under a title, with captions, sphere labels and a legend below.

    Returns an (H, W, 3) uint8 image.
    """
    from PIL import Image, ImageDraw

    imgs = [p.image if isinstance(p, Rendered) else np.asarray(p, dtype=np.uint8) for p in panels]
    pw = sum(i.shape[1] for i in imgs)
    ph = max(i.shape[0] for i in imgs)
    font = _font(font_size)
    small = _font(max(10, font_size - 3))
    measure = ImageDraw.Draw(Image.new("RGB", (8, 8)))

    def text_w(s: str, f: Any) -> int:
        return int(math.ceil(measure.textlength(s, font=f)))

    line_h = int(font_size * 1.45)
    title_lines = _wrap(title, lambda s: text_w(s, font), pw - 20) if title else []
    top = 8 + line_h * len(title_lines) + (4 if title_lines else 0)
    # legend layout: as many columns as fit
    entries = list(legend)
    sw = font_size
    rows: list[list[LegendEntry]] = []
    if entries:
        col_w = max(text_w(e.text, small) for e in entries) + sw + 24
        ncol = max(1, min(len(entries), (pw - 20) // max(col_w, 1)))
        rows = [entries[i:i + ncol] for i in range(0, len(entries), ncol)]
    leg_h = (len(rows) * line_h + 12) if rows else 0
    canvas = Image.new("RGB", (pw, top + ph + leg_h), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for i, line in enumerate(title_lines):
        draw.text((10, 6 + i * line_h), line, fill=(20, 20, 20), font=font)
    x = 0
    for k, img in enumerate(imgs):
        canvas.paste(Image.fromarray(img), (x, top))
        if k < len(captions) and captions[k]:
            draw.text((x + 8, top + 4), captions[k], fill=(90, 90, 90), font=small)
        p = panels[k]
        if labels and isinstance(p, Rendered) and len(p.sphere_xy):
            for m, ((sx, sy), vis, rad) in enumerate(zip(p.sphere_xy, p.sphere_visible,
                                                         p.sphere_radius_px, strict=True)):
                if not vis:
                    continue
                text = label_texts[m] if m < len(label_texts) else str(m)
                tx, ty = x + sx + rad * 0.8 + 2, top + sy - rad * 0.8 - font_size
                for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)):
                    draw.text((tx + dx, ty + dy), text, fill=(255, 255, 255), font=small)
                draw.text((tx, ty), text, fill=(0, 0, 0), font=small)
        x += img.shape[1]
    if rows:
        y = top + ph + 6
        ncol = len(rows[0])
        col_w = (pw - 20) // ncol
        for row in rows:
            for j, e in enumerate(row):
                ex = 10 + j * col_w
                c = tuple(int(round(v * 255)) for v in e.color)
                draw.rectangle([ex, y + 2, ex + sw, y + 2 + sw], fill=c, outline=(40, 40, 40))
                draw.text((ex + sw + 6, y + 2), e.text, fill=(20, 20, 20), font=small)
            y += line_h
    return np.asarray(canvas, dtype=np.uint8)


def trim_rows(panels: Sequence[Rendered], margin: int = 22) -> list[Rendered]:
    """Cut the rows that are background in every panel (keeping ``margin`` pixels of them)."""
    bg = np.round(np.asarray(BACKGROUND) * 255).astype(np.uint8)
    used = np.zeros(panels[0].image.shape[0], dtype=bool) if panels else np.zeros(0, bool)
    for p in panels:
        if p.image.shape[0] != len(used):
            return list(panels)
        used |= (p.image != bg).any(axis=(1, 2))
    if not used.any():
        return list(panels)
    rows = np.flatnonzero(used)
    top = max(int(rows[0]) - margin, 0)
    bottom = min(int(rows[-1]) + margin + 1, len(used))
    return [Rendered(p.image[top:bottom], p.sphere_xy - np.array([0.0, top]), p.sphere_visible,
                     p.sphere_radius_px) for p in panels]


def _wrap(text: str, width_of: Any, limit: int) -> list[str]:
    parts = text.split(" · ")
    lines: list[str] = []
    cur = ""
    for p in parts:
        cand = p if not cur else cur + " · " + p
        if cur and width_of(cand) > limit:
            lines.append(cur)
            cur = p
        else:
            cur = cand
    if cur:
        lines.append(cur)
    return lines


def save_png(image: NDArray[np.uint8], path: str | os.PathLike[str]) -> None:
    """Write an (H, W, 3) uint8 image as PNG, atomically."""
    import io

    from PIL import Image

    from ..formats.atomic import write_atomic

    buf = io.BytesIO()
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(buf, format="PNG", optimize=True)
    write_atomic(path, buf.getvalue())


# --------------------------------------------------------------------------- regions.json -> scene


@dataclass(frozen=True)
class RegionScene:
    """Everything a picture, a glTF file or the viewer needs from one ``regions.json``.

    Attributes
    ----------
    mesh : ObjectMesh
        Placed in the result's frame (centre of mass where ``regions.json`` says).
    colors : ndarray, shape (N, 3)
        Region colours, RGB in [0, 1].
    contacts : ndarray, shape (N, 3)
        Example contact positions; ``contact_normals`` (N, 3) outward.
    splats : Splats or None
        Sample-method regions: one splat per distinct sample, with membership.
    patches : tuple of ndarray
        Per contact, projection patch triangles (T_n, 3, 3) already offset off
        the surface, with ``patch_normals`` (T_n, 3).
    areas, fractions : ndarray, shape (N,)
    title : str
    data : dict
        The parsed ``regions.json``.
    """

    mesh: Any
    colors: NDArray[np.float64]
    contacts: NDArray[np.float64]
    contact_normals: NDArray[np.float64]
    splats: Splats | None
    patches: tuple[NDArray[np.float64], ...]
    patch_normals: tuple[NDArray[np.float64], ...]
    areas: NDArray[np.float64]
    fractions: NDArray[np.float64]
    title: str
    data: dict

    @property
    def n_contacts(self) -> int:
        return len(self.contacts)

    @property
    def diagonal(self) -> float:
        """Length of the object's bounding-box diagonal (scene units)."""
        b = self.mesh.bounds
        return float(np.linalg.norm(b[1] - b[0]))

    @property
    def sphere_radius(self) -> float:
        """Radius of the example-contact spheres (scene units)."""
        return 0.022 * self.diagonal

    def spheres(self) -> Spheres:
        r = self.sphere_radius
        centers = self.contacts + 0.45 * r * self.contact_normals
        return Spheres(centers, np.full(len(centers), r), self.colors,
                       tuple(str(i) for i in range(len(centers))))

    def overlays(self) -> list[Overlay]:
        return [Overlay(t, self.colors[n]) for n, t in enumerate(self.patches) if len(t)]

    def legend(self) -> list[LegendEntry]:
        out = []
        for n in range(self.n_contacts):
            a, f = float(self.areas[n]), float(self.fractions[n])
            text = (f"contact {n}: area {fmt_area(a)} ({fmt_pct(f)} of surface)" if a > 0
                    else f"contact {n}: empty region")
            out.append(LegendEntry(tuple(float(v) for v in self.colors[n]), text))  # type: ignore[arg-type]
        return out


def fmt_area(a: float) -> str:
    """Areas in m^2 shown as cm^2 or mm^2 when that reads better (input units are metres)."""
    if a >= 1e-2:
        return f"{a:.3g} m²"
    if a >= 1e-6:
        return f"{a * 1e4:.3g} cm²"
    return f"{a * 1e6:.3g} mm²"


def fmt_pct(f: float) -> str:
    """A fraction shown as a percentage with the digits that matter."""
    p = 100.0 * f
    return f"{p:.0f}%" if p >= 10 else f"{p:.1f}%" if p >= 0.1 else f"{p:.2g}%"


def _fmt_q(q: Any) -> str:
    if q is None:
        return "inf"
    return f"{float(q):.4g}"


def region_title(data: dict) -> str:
    """The title line: object, task, goal, beta, Q(G) and the guarantee."""
    obj = data.get("object", {}).get("source", "?")
    prov = data.get("provenance", {}) or {}
    task = data.get("task", {}) or {}
    task_name = prov.get("task") or task.get("type", "?")
    if task_name and os.sep in str(task_name):
        task_name = os.path.basename(str(task_name))
    if task_name != task.get("type") and task.get("type"):
        task_name = f"{task_name} ({task.get('type')})"
    goal = data.get("goal", "?")
    beta = data.get("beta")
    qg = data.get("example_quality")
    gq = data.get("guaranteed_quality")
    example = prov.get("example") or ""
    if example and os.sep in example:
        example = os.path.basename(example)
    parts = [str(obj)]
    if example:
        parts.append(f"example {example}")
    parts += [f"task {task_name}", f"goal {goal}"]
    if goal != "closure" and beta is not None:
        parts.append(f"β = {float(beta):.3g}")
    parts.append(f"Q(G) = {_fmt_q(qg)}")
    fc = data.get("force_closure")
    if goal == "quality":
        parts.append(f"guarantee Q(C) ≥ {_fmt_q(gq)} (β·Q(G))")
    elif goal == "any-task":
        parts.append(f"guarantee Q(C) ≥ β·Q(G) for every task (here ≥ {_fmt_q(gq)})")
    else:
        parts.append("guarantee: force-closure" if fc else "guarantee: partial closure")
    return " · ".join(parts)


def _load_mesh(data: dict, source: str, object_spec: str | None) -> Any:
    from ..mesh.load import load_object

    spec = object_spec
    if spec is None:
        spec = (data.get("object") or {}).get("source")
        if not isinstance(spec, str) or not spec:
            raise InputError(f"{source}: object.source: expected a mesh path or builtin:NAME, got {spec!r}")
        if not spec.startswith("builtin:") and not os.path.isabs(spec) and not os.path.exists(spec):
            beside = os.path.join(os.path.dirname(os.path.abspath(source)), spec)
            if os.path.exists(beside):
                spec = beside
            else:
                raise InputError(
                    f"{source}: object.source: mesh file {spec!r} not found (relative to the current "
                    "directory or to the regions file); pass --object PATH"
                )
    mesh = load_object(spec)
    com = (data.get("object") or {}).get("center_of_mass")
    if com is not None:
        try:
            target = np.asarray(com, dtype=np.float64).reshape(3)
        except (TypeError, ValueError):
            raise InputError(f"{source}: object.center_of_mass: expected 3 numbers, got {com!r}") from None
        mesh = mesh.translated(target - mesh.center_of_mass)
    return mesh


SPLAT_SCALE = 1.3  # splat radius over sqrt(area per sample): holes in a random sample are rare


def region_scene(regions: str | os.PathLike[str] | dict, *, object_spec: str | None = None,
                 mesh: Any = None) -> RegionScene:
    """Read ``regions.json`` (a path, a directory holding one, or the parsed dict) into a scene.

    Parameters
    ----------
    regions : str, PathLike or dict
    object_spec : str, optional
        Mesh to use instead of ``object.source`` (still moved to ``object.center_of_mass``).
    mesh : ObjectMesh, optional
        An already loaded mesh in the result's frame (used as is).
    """
    from ..regions.file import regions_from_dict

    if isinstance(regions, dict):
        data, source = regions, "<regions>"
    else:
        from ..formats.jsonfile import read_json

        source = os.fspath(regions)
        if os.path.isdir(source):
            source = os.path.join(source, "regions.json")
        data = read_json(source)
    rf = regions_from_dict(data, source)
    if mesh is None:
        mesh = _load_mesh(data, source, object_spec)
    n = rf.example.n_contacts
    colors = palette(n)
    contacts = rf.data["contacts"]
    total = int(data.get("samples") or 0)
    area_per = mesh.area / total if total > 0 else None
    pos_all, nor_all, rad_all, owner = [], [], [], []
    patches, patch_normals = [], []
    diag = float(np.linalg.norm(mesh.bounds[1] - mesh.bounds[0]))
    for k, (rp, c) in enumerate(zip(rf.regions, contacts, strict=True)):
        if len(rp.positions):
            if rp.weights is not None:
                w = np.asarray(rp.weights, dtype=np.float64)
            elif area_per is not None:
                w = np.full(len(rp.positions), area_per)
            else:
                w = np.full(len(rp.positions), float(c.get("area", 0.0)) / len(rp.positions))
            pos_all.append(rp.positions)
            nor_all.append(rp.normals)
            rad_all.append(SPLAT_SCALE * np.sqrt(np.maximum(w, 0.0)))
            owner.append(np.full(len(rp.positions), k))
        tri, tnorm = _patch_triangles(c.get("patches"), f"{source}: contacts[{k}].patches",
                                      (1.5e-3 + 2.5e-4 * k) * diag)
        patches.append(tri)
        patch_normals.append(tnorm)
    splats = None
    if pos_all:
        P = np.concatenate(pos_all)
        Nn = np.concatenate(nor_all)
        R = np.concatenate(rad_all)
        O = np.concatenate(owner)
        key = np.round(P / max(diag, 1e-300) * 1e9).astype(np.int64)
        uniq, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
        mem = np.zeros((len(uniq), n), dtype=bool)
        mem[inv, O] = True
        rad = np.zeros(len(uniq))
        np.maximum.at(rad, inv, R)
        splats = Splats(P[first], Nn[first] / np.linalg.norm(Nn[first], axis=1)[:, None], rad, mem,
                        colors)
    areas = np.array([float(c.get("area", 0.0)) for c in contacts])
    fractions = np.array([float(c.get("fraction", 0.0)) for c in contacts])
    return RegionScene(mesh, colors, rf.example.positions, rf.example.normals, splats, tuple(patches),
                       tuple(patch_normals), areas, fractions, region_title(data), data)


def _patch_triangles(patches: Any, where: str,
                     offset: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Projection patches ``[{"face", "normal", "polygon"}]`` -> triangles (T, 3, 3), normals (T, 3).

    Triangles are wound to face the patch normal and moved ``offset`` along it.
    """
    if patches is None:
        return np.zeros((0, 3, 3)), np.zeros((0, 3))
    if not isinstance(patches, list):
        raise InputError(
            f"{where}: expected a list of {{face, normal, polygon}}, got {type(patches).__name__}"
        )
    tris, norms = [], []
    for i, p in enumerate(patches):
        try:
            poly = np.asarray(p["polygon"], dtype=np.float64).reshape(-1, 3)
            nrm = np.asarray(p.get("normal"), dtype=np.float64).reshape(3) if p.get("normal") is not None \
                else None
        except (TypeError, ValueError, KeyError, AttributeError):
            raise InputError(f"{where}[{i}]: expected {{\"polygon\": [[x, y, z], ...], \"normal\": "
                             f"[nx, ny, nz]}}, got {str(p)[:60]}") from None
        if len(poly) < 3 or not np.isfinite(poly).all():
            continue
        if nrm is None or not np.isfinite(nrm).all() or np.linalg.norm(nrm) == 0:
            nrm = np.cross(poly[1] - poly[0], poly[2] - poly[0])
            if np.linalg.norm(nrm) == 0:
                continue
        nrm = nrm / np.linalg.norm(nrm)
        t = polygon_triangles(poly)
        # wind each triangle to face the normal
        g = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        flip = g @ nrm < 0
        t[flip] = t[flip][:, [0, 2, 1]]
        tris.append(offset_triangles(t, nrm, offset))
        norms.append(np.repeat(nrm[None], len(t), 0))
    if not tris:
        return np.zeros((0, 3, 3)), np.zeros((0, 3))
    return np.concatenate(tris), np.concatenate(norms)


def render_regions(
    regions: str | os.PathLike[str] | dict | RegionScene,
    *,
    views: str | Sequence[str | View] = DEFAULT_VIEWS,
    size: tuple[int, int] | str = (512, 512),
    supersample: int = 3,
    object_spec: str | None = None,
    title: bool = True,
    legend: bool = True,
) -> NDArray[np.uint8]:
    """The picture of a ``regions.json``: views side by side, title line and legend.

    Returns an (H, W, 3) uint8 image (see :func:`save_png`).
    """
    scene = regions if isinstance(regions, RegionScene) else region_scene(regions, object_spec=object_spec)
    vs = parse_views(views)
    panels = render_scene(
        scene.mesh.vertices, scene.mesh.faces, None, spheres=scene.spheres(), splats=scene.splats,
        overlays=scene.overlays(), views=vs, size=parse_size(size), supersample=supersample,
    )
    panels = trim_rows(panels)
    captions = [f"{v.name} (az {v.azimuth:g}°, el {v.elevation:g}°)" if v.name in NAMED_VIEWS else
                f"az {v.azimuth:g}°, el {v.elevation:g}°" for v in vs]
    return compose(panels, title=scene.title if title else "", captions=captions,
                   legend=scene.legend() if legend else ())


def render_regions_file(
    regions: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    views: str | Sequence[str | View] = DEFAULT_VIEWS,
    size: tuple[int, int] | str = (512, 512),
    supersample: int = 3,
    object_spec: str | None = None,
) -> str:
    """Render ``regions.json`` to a PNG (default: ``regions.png`` beside it); returns the path."""
    src = os.fspath(regions)
    if os.path.isdir(src):
        src = os.path.join(src, "regions.json")
    if out is None:
        out = os.path.join(os.path.dirname(os.path.abspath(src)), "regions.png")
    img = render_regions(src, views=views, size=size, supersample=supersample, object_spec=object_spec)
    save_png(img, out)
    return os.fspath(out)


__all__ = [
    "DEFAULT_VIEWS", "Frame", "LegendEntry", "NAMED_VIEWS", "Overlay", "RegionScene", "Rendered",
    "Spheres", "Splats", "View", "compose", "crease_normals", "disc_triangles", "offset_triangles",
    "palette", "parse_size", "parse_views", "polygon_triangles", "rasterize", "region_scene",
    "region_title", "render_regions", "render_regions_file", "render_scene", "save_png", "to_hex",
    "trim_rows", "unit_sphere",
]

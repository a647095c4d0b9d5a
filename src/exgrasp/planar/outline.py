"""Planar objects: simple polygons in the xy-plane and outline sampling.

Files are read by :mod:`exgrasp.formats.polygon`.

An :class:`Outline` is a closed simple polygon, counter-clockwise, without the
closing vertex repeated. Candidate contacts are points on its boundary with the
OUTWARD normal of the edge they lie on; a point on the boundary is addressed by
its arc length ``s`` in ``[0, perimeter)``, measured counter-clockwise from
vertex 0. Regions on an outline are sets of arcs.

Sources (:func:`exgrasp.formats.polygon.load_outline`):

* ``builtin:disk`` (radius 0.05 m, a 3600-sided regular polygon),
  ``builtin:square`` (0.1 m side), ``builtin:rectangle``, ``builtin:triangle``;
  ``builtin:disk-N`` is a disk with N sides;
* a JSON file ``{"format": "exgrasp.polygon/1", "vertices": [[x, y], ...]}``
  (optional ``center_of_mass`` [x, y], ``name``, ``description``, ``units``);
* an SVG file: the ``d`` attribute of its first ``<path>`` (commands M, L, H,
  V, Z, and the curves C, S, Q, T flattened into 16 segments each; arcs ``A``
  are refused), or the ``points`` of its first ``<polygon>``/``<polyline>``.
  SVG's y axis points down; it is flipped so the shape appears as drawn.
  Coordinates stay in SVG user units times ``scale`` (1 by default).

The centre of mass is the area centroid of the polygon (a uniform lamina)
unless the JSON gives one.
"""

from __future__ import annotations

import re
from dataclasses import InitVar, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ArgumentError, InputError
from ..tol import TOL

POLYGON_FORMAT = "exgrasp.polygon/1"

BUILTIN_OUTLINES: dict[str, str] = {
    "disk": "disk of radius 0.05 m (regular 3600-gon, 0.1 degree edges); disk-N for N sides",
    "square": "square of side 0.1 m centred on the origin",
    "rectangle": "rectangle 0.16 x 0.08 m centred on the origin",
    "triangle": "equilateral triangle, circumradius 0.06 m, one vertex up",
}


# --------------------------------------------------------------------------- array level


def signed_area(vertices: ArrayLike) -> float:
    """Shoelace area of a closed polygon, (V, 2); positive when counter-clockwise."""
    v = np.asarray(vertices, dtype=np.float64)
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def area_centroid(vertices: ArrayLike) -> NDArray[np.float64]:
    """Centroid of the polygon's area (uniform lamina), shape (2,)."""
    v = np.asarray(vertices, dtype=np.float64)
    origin = v.mean(axis=0)
    p = v - origin
    q = np.roll(p, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    a = cross.sum() / 2.0
    c = ((p + q) * cross[:, None]).sum(axis=0) / (6.0 * a)
    return c + origin


def _segments_cross(a0, a1, b0, b1) -> NDArray[np.bool_]:
    """Proper or touching intersections of segment pairs a and b (broadcast, (..., 2))."""
    def orient(p, q, r):
        return ((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    d1 = orient(b0, b1, a0)
    d2 = orient(b0, b1, a1)
    d3 = orient(a0, a1, b0)
    d4 = orient(a0, a1, b1)
    return (d1 * d2 <= 0) & (d3 * d4 <= 0)


def self_intersection(vertices: ArrayLike) -> tuple[int, int] | None:
    """A pair of non-adjacent edges ``(i, j)`` that meet, or None for a simple polygon.

    Uses shapely's ``is_simple`` to skip the search when shapely is installed
    and says the ring is simple; otherwise tests all edge pairs (O(V^2)).
    """
    v = np.asarray(vertices, dtype=np.float64)
    n = len(v)
    try:
        import shapely

        if bool(shapely.is_simple(shapely.linearrings(v))):
            return None
    except ImportError:  # pragma: no cover - shapely is optional
        pass
    a0, a1 = v, np.roll(v, -1, axis=0)
    idx = np.arange(n)
    chunk = max(1, 2_000_000 // max(n, 1))
    for start in range(0, n, chunk):
        i = idx[start : start + chunk]
        hit = _segments_cross(a0[i, None], a1[i, None], a0[None, :], a1[None, :])
        gap = (idx[None, :] - i[:, None]) % n
        hit &= (gap > 1) & (gap < n - 1)
        if np.any(hit):
            r, c = np.argwhere(hit)[0]
            return int(i[r]), int(c)
    return None


def clean_vertices(vertices: ArrayLike, source: str = "polygon") -> NDArray[np.float64]:
    """Validated CCW vertices (V, 2): duplicates and the repeated closing vertex dropped.

    Raises
    ------
    InputError
        Fewer than 3 distinct vertices, non-finite values, zero area or a
        self-intersecting boundary.
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2:
        raise InputError(f"{source}: vertices: expected a list of [x, y] pairs, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{source}: vertices: expected finite numbers, got a NaN or infinity")
    scale = float(np.abs(v).max()) if v.size else 0.0
    keep = np.ones(len(v), dtype=bool)
    if len(v) > 1:
        step = np.linalg.norm(v - np.roll(v, 1, axis=0), axis=1)
        keep = step > TOL.outline_zero * max(scale, 1e-300)
    v = v[keep]
    if len(v) < 3:
        raise InputError(f"{source}: vertices: expected at least 3 distinct points, got {len(v)}")
    a = signed_area(v)
    if abs(a) <= TOL.outline_zero * max(scale, 1e-300) ** 2:
        raise InputError(f"{source}: vertices: the polygon has zero area")
    if a < 0:  # clockwise: reverse, keeping the first vertex first
        v = np.roll(v[::-1], 1, axis=0)
    bad = self_intersection(v)
    if bad is not None:
        raise InputError(
            f"{source}: vertices: the boundary crosses itself (edges {bad[0]} and {bad[1]}); "
            "expected a simple polygon"
        )
    return v


# --------------------------------------------------------------------------- outline


def _ro(a: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(a, dtype=np.float64)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Outline:
    """A planar object: a simple counter-clockwise polygon.

    Attributes
    ----------
    vertices : ndarray, shape (V, 2)
        Counter-clockwise, closing vertex not repeated (length units).
    source : str
    center_of_mass : ndarray, shape (2,)
        Defaults to the area centroid.
    checked : bool, init only
        The vertices are already clean, simple and counter-clockwise: skip the
        validation (translations, regular polygons).
    """

    vertices: NDArray[np.float64]
    source: str = "polygon"
    center_of_mass: NDArray[np.float64] | None = None
    checked: InitVar[bool] = False

    def __post_init__(self, checked: bool) -> None:
        if checked:
            v = np.array(self.vertices, dtype=np.float64)
        else:
            v = clean_vertices(self.vertices, self.source)
        object.__setattr__(self, "vertices", _ro(v))
        com = area_centroid(v) if self.center_of_mass is None else np.asarray(self.center_of_mass, float)
        if com.shape != (2,) or not np.all(np.isfinite(com)):
            raise InputError(f"{self.source}: center_of_mass: expected 2 finite numbers, got {com!r}")
        object.__setattr__(self, "center_of_mass", _ro(com))
        ends = np.roll(v, -1, axis=0)
        seg = ends - v
        lengths = np.linalg.norm(seg, axis=1)
        tangents = seg / lengths[:, None]
        object.__setattr__(self, "_lengths", _ro(lengths))
        object.__setattr__(self, "_tangents", _ro(tangents))
        # outward normal of a CCW polygon: the tangent turned -90 degrees
        object.__setattr__(self, "_normals", _ro(np.stack([tangents[:, 1], -tangents[:, 0]], axis=1)))
        object.__setattr__(self, "_cum", _ro(np.concatenate([[0.0], np.cumsum(lengths)])))

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def edge_lengths(self) -> NDArray[np.float64]:
        """Length of edge i (vertex i to i+1), shape (V,)."""
        return self._lengths  # type: ignore[attr-defined]

    @property
    def edge_normals(self) -> NDArray[np.float64]:
        """Outward unit normal of every edge, shape (V, 2)."""
        return self._normals  # type: ignore[attr-defined]

    @property
    def perimeter(self) -> float:
        return float(self._cum[-1])  # type: ignore[attr-defined]

    @property
    def area(self) -> float:
        return signed_area(self.vertices)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """``[[xmin, ymin], [xmax, ymax]]``."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    @property
    def size(self) -> float:
        """Diagonal of the bounding box (length units)."""
        b = self.bounds
        return float(np.linalg.norm(b[1] - b[0]))

    def edge_at(self, s: ArrayLike) -> NDArray[np.int64]:
        """Index of the edge holding arc length ``s`` (taken modulo the perimeter)."""
        s = np.mod(np.asarray(s, dtype=np.float64), self.perimeter)
        cum = self._cum  # type: ignore[attr-defined]
        return np.clip(np.searchsorted(cum, s, side="right") - 1, 0, self.n_vertices - 1)

    def point_at(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Boundary points at arc lengths ``s`` (S,) and the outward normals of their edges.

        Returns
        -------
        positions, normals : ndarray, shape (S, 2)
        """
        s = np.mod(np.asarray(s, dtype=np.float64).reshape(-1), self.perimeter)
        e = self.edge_at(s)
        along = s - self._cum[e]  # type: ignore[attr-defined]
        pos = self.vertices[e] + along[:, None] * self._tangents[e]  # type: ignore[attr-defined]
        return pos, self.edge_normals[e]

    def arclength_of(self, points: ArrayLike) -> NDArray[np.float64]:
        """Arc length of the boundary point nearest to each of ``points`` (P, 2)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        v = self.vertices
        t = self._tangents  # type: ignore[attr-defined]
        rel = p[:, None, :] - v[None, :, :]
        along = np.clip(np.einsum("pvk,vk->pv", rel, t), 0.0, self.edge_lengths[None, :])
        foot = v[None, :, :] + along[..., None] * t[None, :, :]
        dist = np.linalg.norm(p[:, None, :] - foot, axis=2)
        e = np.argmin(dist, axis=1)
        return self._cum[e] + along[np.arange(len(p)), e]  # type: ignore[attr-defined]

    def translated(self, offset: ArrayLike) -> Outline:
        off = np.asarray(offset, dtype=np.float64).reshape(2)
        return Outline(self.vertices + off, self.source, self.center_of_mass + off, checked=True)

    def to_dict(self) -> dict:
        """The ``exgrasp.polygon/1`` JSON form."""
        return {"format": POLYGON_FORMAT, "vertices": self.vertices.tolist(),
                "center_of_mass": self.center_of_mass.tolist()}


def sample_outline(
    outline: Outline, count: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``count`` candidate contacts evenly spaced along the boundary.

    Sample ``i`` sits at arc length ``(i + 1/2) P / count`` (``P`` the perimeter),
    so every sample stands for the same length ``P / count``.

    Returns
    -------
    positions : ndarray, shape (count, 2)
    normals : ndarray, shape (count, 2)
        Outward normal of the edge each sample lies on.
    s : ndarray, shape (count,)
        Arc lengths.
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ArgumentError("count", f"expected an integer >= 1, got {count!r}", option="--samples")
    s = (np.arange(count) + 0.5) * (outline.perimeter / count)
    pos, nor = outline.point_at(s)
    return pos, nor, s


# --------------------------------------------------------------------------- built-ins


def regular_polygon(sides: int, radius: float, start_deg: float = 0.0) -> NDArray[np.float64]:
    """Vertices of a regular polygon of circumradius ``radius``, shape (sides, 2), CCW."""
    a = np.radians(start_deg) + 2 * np.pi * np.arange(sides) / sides
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def disk_outline(radius: float = 0.05, sides: int = 3600) -> Outline:
    """A disk as a regular ``sides``-gon of circumradius ``radius``.

    The vertices sit at angles ``(k + 1/2) 360 / sides`` degrees, so the edge
    normals point at ``k 360 / sides`` degrees: exactly along the axes and along
    the contacts of the evenly spread built-in disk examples when ``sides`` is
    a multiple of 60.
    """
    return Outline(regular_polygon(int(sides), radius, 180.0 / sides), f"builtin:disk-{int(sides)}",
                   np.zeros(2), checked=True)


def builtin_outline(name: str) -> Outline:
    """The built-in outline ``name`` (see :data:`BUILTIN_OUTLINES`)."""
    if name == "disk":
        out = disk_outline()
        return Outline(out.vertices, "builtin:disk", np.zeros(2), checked=True)
    m = re.fullmatch(r"disk-(\d+)", name)
    if m:
        sides = int(m.group(1))
        if not 3 <= sides <= 100_000:
            raise InputError(f"builtin:{name}: expected a number of sides in [3, 100000]")
        return disk_outline(0.05, sides)
    if name == "square":
        h = 0.05
        return Outline(np.array([[-h, -h], [h, -h], [h, h], [-h, h]]), "builtin:square")
    if name == "rectangle":
        return Outline(np.array([[-0.08, -0.04], [0.08, -0.04], [0.08, 0.04], [-0.08, 0.04]]),
                       "builtin:rectangle")
    if name == "triangle":
        return Outline(regular_polygon(3, 0.06, 90.0), "builtin:triangle", np.zeros(2))
    raise InputError(
        f"builtin:{name}: unknown planar object; known: {', '.join(sorted(BUILTIN_OUTLINES))}, disk-N"
    )


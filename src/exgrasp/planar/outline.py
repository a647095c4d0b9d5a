"""Planar objects: simple polygons in the xy-plane, their loading and outline sampling.

An :class:`Outline` is a closed simple polygon, counter-clockwise, without the
closing vertex repeated. Candidate contacts are points on its boundary with the
OUTWARD normal of the edge they lie on; a point on the boundary is addressed by
its arc length ``s`` in ``[0, perimeter)``, measured counter-clockwise from
vertex 0. Regions on an outline are sets of arcs.

Sources (:func:`load_outline`):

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

import math
import re
import warnings
from dataclasses import InitVar, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ExgraspWarning, InputError

POLYGON_FORMAT = "exgrasp.polygon/1"
MAX_OUTLINE_BYTES = 16 * 2**20
CURVE_SEGMENTS = 16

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
        keep = step > 1e-12 * max(scale, 1e-300)
    v = v[keep]
    if len(v) < 3:
        raise InputError(f"{source}: vertices: expected at least 3 distinct points, got {len(v)}")
    a = signed_area(v)
    if abs(a) <= 1e-12 * max(scale, 1e-300) ** 2:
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
        raise InputError(f"--samples: expected an integer >= 1, got {count!r}")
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


# --------------------------------------------------------------------------- files


def outline_from_dict(data: Any, source: str = "<polygon>") -> Outline:
    """An outline from its ``exgrasp.polygon/1`` JSON form."""
    from ..formats.fields import _check_keys, _Ctx, _object, _vector

    ctx = _Ctx(source)
    obj = _object(ctx, data)
    if obj.get("format") != POLYGON_FORMAT:
        raise ctx.at("format").fail(f'"{POLYGON_FORMAT}"', obj.get("format"))
    _check_keys(ctx, obj, {"format", "vertices", "center_of_mass", "name", "description", "units"})
    verts = obj.get("vertices")
    vctx = ctx.at("vertices")
    if not isinstance(verts, list) or len(verts) < 3:
        raise vctx.fail("a list of at least 3 [x, y] pairs", verts)
    v = np.array([_vector(vctx.at(i), p, 2) for i, p in enumerate(verts)])
    com = None
    if "center_of_mass" in obj:
        com = _vector(ctx.at("center_of_mass"), obj["center_of_mass"], 2)
    return Outline(v, source, com)


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_TOKEN = re.compile(r"([MmLlHhVvZzCcSsQqTtAa])|([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
_ARITY = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


def _bezier(points: NDArray[np.float64], segments: int = CURVE_SEGMENTS) -> NDArray[np.float64]:
    """Points of a Bezier curve with control ``points`` (k, 2) at t = 1/segments .. 1."""
    t = np.linspace(0.0, 1.0, segments + 1)[1:, None]
    k = len(points) - 1
    out = np.zeros((segments, 2))
    for i, p in enumerate(points):
        out += math.comb(k, i) * (1 - t) ** (k - i) * t**i * p
    return out


def parse_svg_path(d: str, source: str = "svg") -> list[NDArray[np.float64]]:
    """Subpaths of an SVG path ``d`` attribute as vertex arrays (k, 2), in SVG coordinates.

    Supports M, L, H, V, Z, C, S, Q, T (absolute and relative, implicit
    repetition); curves are flattened into :data:`CURVE_SEGMENTS` segments.
    """
    tokens = []
    pos = 0
    for m in _TOKEN.finditer(d):
        gap = d[pos : m.start()]
        if gap.strip(" \t\r\n,"):
            raise InputError(f"{source}: path d: unexpected text {gap.strip()[:20]!r}")
        pos = m.end()
        tokens.append(m.group(1) if m.group(1) else float(m.group(2)))
    if d[pos:].strip(" \t\r\n,"):
        raise InputError(f"{source}: path d: unexpected text {d[pos:].strip()[:20]!r}")
    subpaths: list[list[NDArray[np.float64]]] = []
    current: list[NDArray[np.float64]] = []
    cur = np.zeros(2)
    start = np.zeros(2)
    last_ctrl: NDArray[np.float64] | None = None
    last_cmd = ""
    i = 0
    cmd = ""
    while i < len(tokens):
        tok = tokens[i]
        if isinstance(tok, str):
            cmd = tok
            i += 1
            if cmd in "Zz":
                if current:
                    subpaths.append(current)
                current = []
                cur = start.copy()
                last_cmd, last_ctrl = "Z", None
                continue
        elif not cmd:
            raise InputError(f"{source}: path d: expected a command letter first, got {tok!r}")
        up = cmd.upper()
        if up == "A":
            raise InputError(f"{source}: path d: arc commands (A) are not supported; "
                             "convert arcs to curves or lines")
        if up == "Z":
            raise InputError(f"{source}: path d: numbers after Z")
        n = _ARITY[up]
        args = tokens[i : i + n]
        if len(args) < n or any(isinstance(a, str) for a in args):
            raise InputError(f"{source}: path d: command {cmd} needs {n} numbers")
        i += n
        a = np.array(args, dtype=np.float64)
        rel = cmd.islower()
        base = cur if rel else np.zeros(2)
        if up == "M":
            if current:
                subpaths.append(current)
            cur = a + base
            start = cur.copy()
            current = [cur.copy()]
            cmd = "l" if rel else "L"  # further pairs are line-tos
            last_ctrl = None
        elif up in "LHV":
            if up == "L":
                cur = a + base
            elif up == "H":
                cur = np.array([a[0] + (cur[0] if rel else 0.0), cur[1]])
            else:
                cur = np.array([cur[0], a[0] + (cur[1] if rel else 0.0)])
            current.append(cur.copy())
            last_ctrl = None
        else:
            if up in "CS":
                if up == "C":
                    c1, c2, end = a[0:2] + base, a[2:4] + base, a[4:6] + base
                else:
                    c1 = 2 * cur - last_ctrl if last_cmd in "CS" and last_ctrl is not None else cur.copy()
                    c2, end = a[0:2] + base, a[2:4] + base
                ctrl = np.array([cur, c1, c2, end])
                last_ctrl = c2
            else:
                if up == "Q":
                    c1, end = a[0:2] + base, a[2:4] + base
                else:
                    c1 = 2 * cur - last_ctrl if last_cmd in "QT" and last_ctrl is not None else cur.copy()
                    end = a[0:2] + base
                ctrl = np.array([cur, c1, end])
                last_ctrl = c1
            if not current:
                current = [cur.copy()]
            current.extend(_bezier(ctrl))
            cur = end
        last_cmd = up
    if current:
        subpaths.append(current)
    return [np.array(p) for p in subpaths if len(p)]


def _parse_points(text: str) -> NDArray[np.float64]:
    nums = [float(x) for x in _NUMBER.findall(text)]
    if len(nums) % 2:
        raise InputError("svg points: expected an even count of numbers")
    return np.array(nums, dtype=np.float64).reshape(-1, 2)


def outline_from_svg(text: str, source: str = "svg", scale: float = 1.0) -> Outline:
    """An outline from SVG text: its first ``<path>`` (or ``<polygon>``/``<polyline>``).

    The y axis is flipped (SVG's points down) and coordinates multiplied by ``scale``.
    Only the first subpath is used; a warning says when there are more.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{source}: not valid SVG/XML: {exc}") from None
    shape = None
    for el in root.iter():
        tag = el.tag.rsplit("}", 1)[-1]
        if tag == "path" and el.get("d"):
            subpaths = parse_svg_path(el.get("d", ""), source)
            if not subpaths:
                raise InputError(f"{source}: path d: no points")
            if len(subpaths) > 1:
                warnings.warn(f"{source}: the path has {len(subpaths)} subpaths; using the first "
                              "(holes and extra pieces are ignored)", ExgraspWarning, stacklevel=2)
            shape = subpaths[0]
            break
        if tag in ("polygon", "polyline") and el.get("points"):
            shape = _parse_points(el.get("points", ""))
            break
    if shape is None:
        raise InputError(f"{source}: no <path d=...>, <polygon> or <polyline> element found")
    v = np.asarray(shape, dtype=np.float64) * np.array([1.0, -1.0]) * float(scale)
    if len(v) > 1 and np.allclose(v[0], v[-1]):
        v = v[:-1]
    return Outline(v, source)


def is_outline_spec(spec: str) -> bool:
    """Whether ``spec`` names a planar object (built-in outline, .svg, or polygon JSON)."""
    if spec.startswith("builtin:"):
        name = spec[len("builtin:"):]
        return name in BUILTIN_OUTLINES or re.fullmatch(r"disk-\d+", name) is not None
    low = spec.lower()
    if low.endswith(".svg"):
        return True
    if low.endswith(".json"):
        from ..formats.fields import json_format

        return json_format(spec) == POLYGON_FORMAT
    return False


def load_outline(spec: str, scale: float = 1.0) -> Outline:
    """A planar object from ``builtin:NAME``, a polygon JSON file or an SVG file."""
    if spec.startswith("builtin:"):
        return builtin_outline(spec[len("builtin:"):])
    path = Path(spec)
    if not path.is_file():
        raise InputError(f"{spec}: no such file")
    if spec.lower().endswith(".svg"):
        size = path.stat().st_size
        if size > MAX_OUTLINE_BYTES:
            raise InputError(f"{spec}: file is {size} bytes; the limit for SVG input is "
                             f"{MAX_OUTLINE_BYTES} bytes")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(f"{spec}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        return outline_from_svg(text, spec, scale)
    from ..formats.fields import read_json

    out = outline_from_dict(read_json(spec), spec)
    if scale != 1.0:
        out = Outline(out.vertices * scale, out.source, out.center_of_mass * scale)
    return out

"""Outline files: ``exgrasp.polygon/1`` JSON, SVG paths and polygons, and the built-in names.

See :mod:`exgrasp.planar.outline` for the sources accepted by :func:`load_outline`.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ExgraspWarning, InputError
from ..planar.outline import BUILTIN_OUTLINES, POLYGON_FORMAT, Outline, builtin_outline
from ..tol import LIMITS
from .fields import Ctx, as_object, as_vector, check_keys
from .jsonfile import json_format, read_json

CURVE_SEGMENTS = 16


# --------------------------------------------------------------------------- files


def outline_from_dict(data: Any, source: str = "<polygon>") -> Outline:
    """An outline from its ``exgrasp.polygon/1`` JSON form."""

    ctx = Ctx(source)
    obj = as_object(ctx, data)
    if obj.get("format") != POLYGON_FORMAT:
        raise ctx.at("format").fail(f'"{POLYGON_FORMAT}"', obj.get("format"))
    check_keys(ctx, obj, {"format", "vertices", "center_of_mass", "name", "description", "units"})
    verts = obj.get("vertices")
    vctx = ctx.at("vertices")
    if not isinstance(verts, list) or len(verts) < 3:
        raise vctx.fail("a list of at least 3 [x, y] pairs", verts)
    v = np.array([as_vector(vctx.at(i), p, 2) for i, p in enumerate(verts)])
    com = None
    if "center_of_mass" in obj:
        com = as_vector(ctx.at("center_of_mass"), obj["center_of_mass"], 2)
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
        if size > LIMITS.outline_bytes:
            raise InputError(f"{spec}: file is {size} bytes; the limit for SVG input is "
                             f"{LIMITS.outline_bytes} bytes")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(f"{spec}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        return outline_from_svg(text, spec, scale)

    out = outline_from_dict(read_json(spec), spec)
    if scale != 1.0:
        out = Outline(out.vertices * scale, out.source, out.center_of_mass * scale)
    return out

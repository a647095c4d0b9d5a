"""Reading ``space.json`` back to draw grasps from it (``exgrasp sample`` / ``verify``).

Only certified geometry is drawn from: a region's ``pieces`` (certified
tetrahedra; in ``exgrasp.space/1`` files also the polyhedron when it was
``certified``). ``outer_bound`` (and, in ``/1`` files, the ``halfspaces`` and
``vertices`` of a region that was not certified) is never used. Each region
becomes ``points`` volume-uniform positions in its pieces (seeded), each with
one of the expected normals (every one of them is certified at every point).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..formats.grasp import grasp_from_dict
from ..formats.jsonfile import json_format, read_json
from ..formats.task import task_from_dict
from .draw import RegionPoints
from .space import SPACE_FORMAT

SPACE_FORMATS: tuple[str, ...] = ("exgrasp.space/1", SPACE_FORMAT)
POINTS = 20000
"""Positions drawn from each region's certified tetrahedra."""


def _path(path: str) -> str:
    return os.path.join(path, "space.json") if os.path.isdir(path) else path


def is_space_file(path: str) -> bool:
    """Whether ``path`` (or ``path/space.json``) is an ``exgrasp.space`` file."""
    return json_format(_path(path)) in SPACE_FORMATS


def parse_tetrahedra(value: Any, where: str) -> NDArray[np.float64]:
    """A ``pieces`` list of tetrahedra as an array (T, 4, 3); ``where`` names the field in
    errors. Non-numbers and ragged lists are refused, never read as empty."""
    try:
        t = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected a list of tetrahedra [[x, y, z] x 4], got "
                         f"{str(value)[:60]}") from None
    if t.size == 0:
        return np.zeros((0, 4, 3))
    if t.ndim != 3 or t.shape[1:] != (4, 3) or not np.isfinite(t).all():
        raise InputError(f"{where}: expected a list of tetrahedra [[x, y, z] x 4], got shape "
                         f"{list(t.shape)}")
    return t


def _region_tets(c: Any, fmt: str, where: str) -> NDArray[np.float64]:
    """The certified tetrahedra of one contact entry."""
    if not isinstance(c, dict):
        raise InputError(f"{where}: expected an object, got {type(c).__name__}")
    pieces = parse_tetrahedra(c.get("pieces", []), f"{where}.pieces")
    if fmt == "exgrasp.space/1" and c.get("certified") is True and not c.get("empty"):
        # /1 wrote no pieces for a certified polyhedron: its vertices are the region
        verts = np.asarray(c.get("vertices", []), dtype=np.float64).reshape(-1, 3)
        if len(verts) >= 4:
            from scipy.spatial import Delaunay

            pieces = verts[Delaunay(verts).simplices]
    return pieces


def _draw(tets: NDArray[np.float64], normals: NDArray[np.float64], count: int,
          rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    vol = np.abs(np.linalg.det(tets[:, 1:] - tets[:, :1])) / 6.0
    keep = vol > 0
    tets, vol = tets[keep], vol[keep]
    if not len(tets):
        return np.zeros((0, 3)), np.zeros((0, 3))
    pick = rng.choice(len(tets), size=count, p=vol / vol.sum())
    w = rng.dirichlet(np.ones(4), size=count)  # uniform in a tetrahedron
    pos = np.einsum("ki,kij->kj", w, tets[pick])
    nor = normals[rng.integers(0, len(normals), size=count)]
    return pos, nor


def space_from_dict(data: Any, source: str = "<space>", points: int = POINTS, seed: int = 0):
    """A :class:`~exgrasp.results.RegionsFile` drawing only from certified tetrahedra."""
    from .file import RegionsFile

    if not isinstance(data, dict) or data.get("format") not in SPACE_FORMATS:
        fmt = data.get("format") if isinstance(data, dict) else data
        raise InputError(f"{source}: format: expected one of {', '.join(SPACE_FORMATS)}, got "
                         f"{fmt!r}")
    fmt = data["format"]
    example = grasp_from_dict(data.get("example"), f"{source}: example")
    task = task_from_dict(data.get("task"), f"{source}: task")
    contacts = data.get("contacts")
    if not isinstance(contacts, list) or len(contacts) != example.n_contacts:
        raise InputError(f"{source}: contacts: expected a list of {example.n_contacts} entries")
    shared = None if data.get("normals") == "example" else _normals(data.get("normals"),
                                                                    f"{source}: normals")
    gq = data.get("guaranteed_quality")
    beta = data.get("beta")
    if not isinstance(gq, (int, float)) or not isinstance(beta, (int, float)):
        raise InputError(f"{source}: guaranteed_quality, beta: expected numbers, got {gq!r}, "
                         f"{beta!r}")
    eq = data.get("example_quality")
    if not isinstance(eq, (int, float)):
        from .draw import grasp_quality

        eq = grasp_quality(example, task)
    rng = np.random.default_rng(seed)
    regions = []
    for n, c in enumerate(contacts):
        tets = _region_tets(c, fmt, f"{source}: contacts[{n}]")
        own = c.get("normals") if isinstance(c, dict) else None
        if own is None and shared is None:
            raise InputError(f"{source}: contacts[{n}].normals: expected a list of [nx, ny, nz] "
                             "(the file's normals is 'example'), got None")
        normals = shared if own is None else _normals(own, f"{source}: contacts[{n}].normals")
        pos, nor = _draw(tets, normals, int(points), rng)
        regions.append(RegionPoints(pos, nor))
    return RegionsFile(source, example, task, str(data.get("goal", "quality")), float(beta),
                       float(eq), float(gq), tuple(regions), data)


def _normals(value: Any, where: str) -> NDArray[np.float64]:
    """Unit normals (F, 3) from a JSON list of [nx, ny, nz], or an InputError naming ``where``."""
    try:
        normals = np.asarray(value, dtype=np.float64).reshape(-1, 3)
    except (TypeError, ValueError):
        normals = np.zeros((0, 3))
    if not len(normals) or not np.isfinite(normals).all() or np.any(
            np.linalg.norm(normals, axis=1) == 0):
        raise InputError(f"{where}: expected a list of [nx, ny, nz], got {value!r}")
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def load_space(path: str, points: int = POINTS, seed: int = 0):
    """Read ``space.json`` (or ``path/space.json``) for drawing grasps."""
    p = _path(path)
    return space_from_dict(read_json(p), p, points, seed)

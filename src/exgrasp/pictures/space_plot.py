"""The picture of a ``space.json`` (``exgrasp space``, sec. 8.3): each contact's certified
region in 3-D space, drawn as its certified tetrahedra in the contact's colour, with the
example's contacts as numbered spheres. Only certified geometry is drawn: an uncertified
``outer_bound`` is never shown as a region.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..regions.space_file import parse_tetrahedra
from .compose import LegendEntry, compose, trim_rows
from .palette import palette
from .render import DEFAULT_VIEWS, NAMED_VIEWS, Spheres, View, parse_size, parse_views, render_scene

_TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
"""The four faces of a tetrahedron (corner indices)."""


def space_mesh(data: dict, source: str = "<space>") -> tuple[
        NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Triangles of every contact's certified pieces.

    Returns ``(vertices (V, 3), faces (F, 3), face_colors (F, 3), volumes (N,))``,
    lengths in the example's unit; each tetrahedron's faces are wound outward.
    """
    contacts = data.get("contacts")
    if not isinstance(contacts, list):
        raise InputError(f"{source}: contacts: expected a list, got {type(contacts).__name__}")
    colors = palette(len(contacts))
    verts, faces, fcol, vols = [], [], [], []
    base = 0
    for n, c in enumerate(contacts):
        pieces = c.get("pieces") if isinstance(c, dict) else None
        tets = (np.zeros((0, 4, 3)) if pieces is None
                else parse_tetrahedra(pieces, f"{source}: contacts[{n}].pieces"))
        vols.append(float(c.get("certified_volume", 0.0)) if isinstance(c, dict) else 0.0)
        if not len(tets):
            continue
        # orient each tetrahedron positively so that _TET_FACES points outward
        d = np.einsum("ij,ij->i", np.cross(tets[:, 1] - tets[:, 0], tets[:, 2] - tets[:, 0]),
                      tets[:, 3] - tets[:, 0])
        tets = tets.copy()
        neg = d < 0
        tets[neg] = tets[neg][:, [1, 0, 2, 3]]
        k = len(tets)
        verts.append(tets.reshape(-1, 3))
        faces.append((_TET_FACES[None] + 4 * np.arange(k)[:, None, None]).reshape(-1, 3) + base)
        fcol.append(np.repeat(colors[n][None], 4 * k, axis=0))
        base += 4 * k
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3)), np.array(vols)
    return (np.concatenate(verts), np.concatenate(faces).astype(np.int64), np.concatenate(fcol),
            np.array(vols))


def fmt_volume(v: float) -> str:
    """A volume in m^3 shown in cm^3 (lengths in metres)."""
    return f"{v * 1e6:.3g} cm³"


def render_space(
    path: str | os.PathLike[str],
    *,
    views: str | Sequence[str | View] = DEFAULT_VIEWS,
    size: tuple[int, int] | str = (512, 512),
    supersample: int = 3,
) -> NDArray[np.uint8]:
    """The picture of ``space.json`` (or ``path/space.json``): (H, W, 3) uint8 image."""
    from ..formats.grasp import grasp_from_dict
    from ..formats.jsonfile import read_json

    source = os.fspath(path)
    if os.path.isdir(source):
        source = os.path.join(source, "space.json")
    data = read_json(source)
    example = grasp_from_dict(data.get("example"), f"{source}: example")
    vertices, faces, face_colors, volumes = space_mesh(data, source)
    n = example.n_contacts
    colors = palette(n)
    pts = np.vstack([vertices, example.positions]) if len(vertices) else example.positions
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) or 1.0
    r = 0.022 * diag
    spheres = Spheres(example.positions + 0.45 * r * example.normals, np.full(n, r), colors,
                      tuple(str(i) for i in range(n)))
    vs = parse_views(views)
    panels = render_scene(vertices, faces, face_colors if len(faces) else None, spheres=spheres,
                          views=vs, size=parse_size(size), supersample=supersample)
    panels = trim_rows(panels)
    captions = [f"{v.name} (az {v.azimuth:g}°, el {v.elevation:g}°)" if v.name in NAMED_VIEWS else
                f"az {v.azimuth:g}°, el {v.elevation:g}°" for v in vs]
    normals = data.get("normals")
    how = ("each contact's own example normal" if normals == "example"
           else f"normal(s) {np.round(np.asarray(normals, dtype=float), 3).tolist()}")
    title = (f"space regions (eq. 41) · {data.get('example_source') or 'example'} · task "
             f"{data.get('task_source') or (data.get('task') or {}).get('type', '?')} · goal "
             f"{data.get('goal', '?')} · β = {float(data.get('beta', 0.0)):.3g} · expected {how} · "
             "certified pieces only")
    legend = []
    for k in range(n):
        text = (f"contact {k}: certified volume {fmt_volume(volumes[k])}" if volumes[k] > 0
                else f"contact {k}: empty region")
        legend.append(LegendEntry(tuple(float(c) for c in colors[k]), text))  # type: ignore[arg-type]
    return compose(panels, title=title, captions=captions, legend=legend)

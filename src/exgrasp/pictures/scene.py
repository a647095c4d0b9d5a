"""From ``regions.json`` to a picture: :func:`region_scene` reads a result file into a
:class:`RegionScene` (the placed mesh, colours, splats, patches, title, legend) that
:func:`render_regions` draws and :mod:`exgrasp.pictures.glb` and
:mod:`exgrasp.pictures.viewer` reuse; :func:`render_regions_file` writes the PNG.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .compose import LegendEntry, compose, save_png, trim_rows
from .palette import palette
from .render import (
    DEFAULT_VIEWS,
    NAMED_VIEWS,
    Overlay,
    Spheres,
    Splats,
    View,
    offset_triangles,
    parse_size,
    parse_views,
    polygon_triangles,
    render_scene,
)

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
    """Areas in m^2 shown in cm^2, the unit of the demo table (input units are metres)."""
    return f"{a * 1e4:.3g} cm²"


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
    note = cross_object_note(prov.get("example"), obj)
    if note:
        parts.append(note)
    return " · ".join(parts)


def cross_object_note(example: Any, object_source: Any) -> str:
    """A note for a built-in example used on another object (the demo's octahedron-to-bowl).

    Its contacts are drawn where they are on the object they were made for, so on this
    one they float off the surface; the regions are on this object. Empty otherwise.
    """
    from ..mesh.examples import BUILTIN_EXAMPLES

    if not (isinstance(example, str) and example.startswith("builtin:")):
        return ""
    entry = BUILTIN_EXAMPLES.get(example.removeprefix("builtin:"))
    if entry is None or f"builtin:{entry[0]}" == object_source:
        return ""
    return (f"spheres: the example's contacts on builtin:{entry[0]}, the object it was made for, "
            "so they float off this one (the regions are on this object)")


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

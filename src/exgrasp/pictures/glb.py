"""``regions.glb``: the object and its contact regions as coloured glTF geometry.

One node per part, named so that a glTF viewer's outliner reads like the
legend: ``object``, ``region_N`` (contact N's region: a small disc at every
sample it holds, or its projection patches) and ``contact_N`` (a sphere at the
example's contact N). Every material is PBR with ``metallicFactor`` 0 (the glTF
default of 1 renders these colours black in most viewers) and double-sided.
Lengths are those of ``regions.json`` (metres for the built-ins).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .palette import OBJECT_COLOR
from .render import disc_triangles, unit_sphere
from .scene import SPLAT_SCALE, RegionScene, region_scene

#: Disc radius over ``sqrt(area per sample)`` in the glTF file (smaller than the
#: picture's splats: discs overlap instead of being clipped to the nearest sample).
DISC_SCALE = 1.1


def srgb_to_linear(color: NDArray[np.float64]) -> NDArray[np.float64]:
    """sRGB components in [0, 1] -> linear light (glTF's ``baseColorFactor`` is linear)."""
    c = np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _material(name: str, color: NDArray[np.float64], trimesh: Any) -> Any:
    rgba = np.r_[srgb_to_linear(color), 1.0]
    return trimesh.visual.material.PBRMaterial(
        name=name, baseColorFactor=(rgba * 255).round().astype(np.uint8), metallicFactor=0.0,
        roughnessFactor=0.85, doubleSided=True,
    )


def _soup_mesh(tris: NDArray[np.float64], trimesh: Any) -> Any:
    v = tris.reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    return trimesh.Trimesh(v, f, process=True)  # merges the repeated corners


def region_geometry(scene: RegionScene, n: int, disc_segments: int = 8) -> NDArray[np.float64]:
    """Triangles (T, 3, 3) of contact ``n``'s region: discs at its samples and its patches.

    Discs lie slightly off the surface (along the sample normal) so they do not
    z-fight with it; each contact gets its own small offset.
    """
    parts = []
    diag = scene.diagonal
    sp = scene.splats
    if sp is not None:
        mine = sp.membership[:, n]
        if mine.any():
            off = (1e-3 + 2e-4 * n) * diag
            centers = sp.positions[mine] + off * sp.normals[mine]
            radii = sp.radii[mine] * (DISC_SCALE / SPLAT_SCALE)
            parts.append(disc_triangles(centers, sp.normals[mine], radii, disc_segments))
    if len(scene.patches[n]):
        parts.append(scene.patches[n])
    return np.concatenate(parts) if parts else np.zeros((0, 3, 3))


def scene_to_trimesh(scene: RegionScene) -> Any:
    """A :class:`trimesh.Scene` with nodes ``object``, ``region_N``, ``contact_N``."""
    import trimesh

    out = trimesh.Scene()
    obj = trimesh.Trimesh(np.array(scene.mesh.vertices), np.array(scene.mesh.faces), process=False)
    obj.visual = trimesh.visual.TextureVisuals(
        material=_material("object", np.asarray(OBJECT_COLOR), trimesh))
    out.add_geometry(obj, node_name="object", geom_name="object")
    sv, sf = unit_sphere(2)
    spheres = scene.spheres()
    for n in range(scene.n_contacts):
        color = scene.colors[n]
        tris = region_geometry(scene, n)
        if len(tris):
            m = _soup_mesh(tris, trimesh)
            m.visual = trimesh.visual.TextureVisuals(material=_material(f"region_{n}", color, trimesh))
            out.add_geometry(m, node_name=f"region_{n}", geom_name=f"region_{n}")
        ball = trimesh.Trimesh(spheres.centers[n] + spheres.radii[n] * sv, sf, process=False)
        ball.visual = trimesh.visual.TextureVisuals(material=_material(f"contact_{n}", color, trimesh))
        out.add_geometry(ball, node_name=f"contact_{n}", geom_name=f"contact_{n}")
    out.metadata["exgrasp"] = {
        "title": scene.title,
        "areas": [float(a) for a in scene.areas],
    }
    return out


def glb_bytes(scene: RegionScene) -> bytes:
    """The binary glTF (GLB) of a region scene."""
    data = scene_to_trimesh(scene).export(file_type="glb")
    return bytes(data)


def export_glb(regions: str | os.PathLike[str] | dict | RegionScene,
               out: str | os.PathLike[str] | None = None, *, object_spec: str | None = None) -> str:
    """Write ``regions.glb`` (default: beside ``regions.json``); returns the path.

    Parameters
    ----------
    regions : path, directory, parsed dict or RegionScene
    out : path, optional
    object_spec : str, optional
        Mesh to use instead of ``object.source``.
    """
    from ..formats.atomic import write_atomic

    if isinstance(regions, RegionScene):
        scene = regions
        if out is None:
            raise ValueError("export_glb: out is required when passing a RegionScene")
    else:
        scene = region_scene(regions, object_spec=object_spec)
        if out is None:
            if isinstance(regions, dict):
                raise ValueError("export_glb: out is required when passing a dict")
            src = os.fspath(regions)
            base = src if os.path.isdir(src) else os.path.dirname(os.path.abspath(src))
            out = os.path.join(base, "regions.glb")
    write_atomic(out, glb_bytes(scene))
    return os.fspath(out)


def read_glb_json(data: bytes) -> dict:
    """The JSON chunk of a GLB file (for checks and tests)."""
    import json
    import struct

    magic, version, _length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2:
        raise ValueError("not a glTF 2 binary file")
    chunk_len, chunk_type = struct.unpack_from("<I4s", data, 12)
    if chunk_type != b"JSON":
        raise ValueError("first GLB chunk is not JSON")
    return json.loads(data[20:20 + chunk_len].decode("utf-8"))


__all__ = ["DISC_SCALE", "export_glb", "glb_bytes", "read_glb_json", "region_geometry",
           "scene_to_trimesh", "srgb_to_linear"]

"""A hand grasp in 3-D: ``hand.glb`` (glTF binary) and ``hand.html`` (the interactive viewer).

The object with its regions and the example's contact balls, exactly as
``regions.glb`` / ``regions.html`` draw them, plus the hand of one
``handgrasps.json`` entry: one glTF node ``hand_<link>`` per hand link with
colliding geoms (MuJoCo primitives and meshes as triangles, at the grasp's
configuration, :func:`~exgrasp.hands.picture.hand_link_meshes`) and one ball
``certified_<n>`` per certified contact in its region's colour. In the viewer
the links are extra meshes drawn like the object. Everything in the regions
frame (the frame of ``handgrasps.json``'s poses).

The regions file is the ``regions`` field of ``handgrasps.json`` (written by
``hand fit``), else ``regions.json`` beside it, else the one given.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .model import Hand, load_hand
from .picture import HAND_COLOR, hand_link_meshes
from .scene import Pose
from .upstream import ObjectMesh, load_object, pictures3d, read_json, write_atomic

HANDGRASPS_FORMAT = "exgrasp.handgrasps/1"


@dataclass(frozen=True)
class HandGraspScene:
    """One hand grasp ready to draw: the region scene, the hand's link meshes, the certified contacts.

    Attributes
    ----------
    regions : RegionScene
        Of the regions file, with the object in the regions frame.
    links : list of (name, vertices (V, 3), faces (F, 3))
    certified : ndarray, shape (N, 3)
        Certified contact points, one per example contact (row ``n``: region ``n``).
    entry : dict
        The ``handgrasps.json`` entry.
    title : str
    """

    regions: Any
    links: list[tuple[str, NDArray[np.float64], NDArray[np.int64]]]
    certified: NDArray[np.float64]
    entry: dict[str, Any]
    title: str


def _regions_path(path: str, doc: dict[str, Any], regions: str | None) -> str:
    if regions is not None:
        return regions
    named = doc.get("regions")
    if isinstance(named, str) and os.path.isfile(named):
        return named
    beside = os.path.join(os.path.dirname(os.path.abspath(path)), "regions.json")
    if os.path.isfile(beside):
        return beside
    raise InputError(f"{path}: regions: no regions file found (neither {named!r} nor {beside}); "
                     "pass --regions")


def hand_grasp_scene(path: str, grasp: int = 0, *, regions: str | None = None,
                     object_spec: str | None = None, hand: Hand | None = None) -> HandGraspScene:
    """Read ``handgrasps.json`` (a file or the directory holding one) and build grasp ``grasp``."""
    if os.path.isdir(path):
        path = os.path.join(path, "handgrasps.json")
    doc = read_json(path)
    if not isinstance(doc, dict) or doc.get("format") != HANDGRASPS_FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: format: expected {HANDGRASPS_FORMAT!r}, got {got!r}")
    grasps = doc.get("grasps")
    if not isinstance(grasps, list) or not grasps:
        raise InputError(f"{path}: grasps: no hand grasp to draw (0 found)")
    if not 0 <= grasp < len(grasps):
        raise InputError(f"{path}: grasps[{grasp}]: out of range (the file has {len(grasps)})")
    entry = grasps[grasp]
    info = doc.get("object") or {}
    spec = object_spec or info.get("source")
    if not spec:
        raise InputError(f"{path}: object.source: missing; pass --object")
    obj: ObjectMesh = load_object(spec)
    to_mesh = np.asarray(info.get("to_mesh", [0.0, 0.0, 0.0]), dtype=np.float64)
    placed = obj.translated(-to_mesh)
    model = hand if hand is not None else load_hand(str(doc.get("hand")))
    w = entry["wrist"]
    links = hand_link_meshes(model, placed, Pose(tuple(w["position"]), tuple(w["quaternion"])),
                             entry["joints"])
    rs = pictures3d().region_scene(_regions_path(path, doc, regions), mesh=placed)
    chosen = sorted((c for c in entry["contacts"] if c.get("region") is not None),
                    key=lambda c: c["region"])
    certified = np.array([c["point"] for c in chosen], dtype=np.float64).reshape(-1, 3)
    title = (f"{doc.get('hand')} on {spec}, grasp {grasp}: certified Q(C) >= "
             f"{entry['certified_quality']:.3g}, Q(C) = {entry['quality']:.3g}")
    return HandGraspScene(rs, links, certified, entry, title)


def hand_trimesh(scene: HandGraspScene) -> Any:
    """A ``trimesh.Scene``: the regions scene's nodes, ``hand_<link>`` and ``certified_<n>``."""
    import trimesh

    p3 = pictures3d()
    out = p3.scene_to_trimesh(scene.regions)

    def material(name: str, color: Any) -> Any:
        rgb = p3.srgb_to_linear(np.asarray(color, dtype=np.float64))
        return trimesh.visual.material.PBRMaterial(
            name=name, baseColorFactor=[*rgb.tolist(), 1.0], metallicFactor=0.0, roughnessFactor=0.7)

    for name, v, f in scene.links:
        mesh = trimesh.Trimesh(v, f, process=False)
        mesh.visual = trimesh.visual.TextureVisuals(material=material(f"hand_{name}", HAND_COLOR))
        out.add_geometry(mesh, node_name=f"hand_{name}", geom_name=f"hand_{name}")
    sv, sf = p3.unit_sphere(2)
    radius = 0.6 * float(scene.regions.spheres().radii.max()) if scene.regions.n_contacts else 1e-3
    for n, p in enumerate(scene.certified):
        ball = trimesh.Trimesh(p + radius * sv, sf, process=False)
        ball.visual = trimesh.visual.TextureVisuals(
            material=material(f"certified_{n}", scene.regions.colors[n]))
        out.add_geometry(ball, node_name=f"certified_{n}", geom_name=f"certified_{n}")
    out.metadata.setdefault("exgrasp", {})["hand_title"] = scene.title
    return out


def export_hand_glb(scene: HandGraspScene, out: str) -> str:
    """Write the grasp as GLB to ``out`` (atomically); returns the path."""
    write_atomic(out, bytes(hand_trimesh(scene).export(file_type="glb")))
    return out


def hand_viewer_html(scene: HandGraspScene) -> str:
    """The viewer page of the regions with the hand's links as extra meshes."""
    p3 = pictures3d()
    data = p3.viewer_data(scene.regions)
    extra = []
    points = [np.asarray(scene.regions.mesh.vertices)]
    for name, v, f in scene.links:
        extra.append({"name": name, "positions": _b64f(v[f].reshape(-1)),
                      "normals": _b64f(p3.crease_normals(v, f).reshape(-1)),
                      "color": p3.to_hex(HAND_COLOR)})
        points.append(v)
    data["extra"] = extra
    frame = p3.Frame.around(np.concatenate(points))
    data["frame"] = {"center": frame.center.tolist(), "radius": float(frame.radius)}
    return p3.viewer_page(data, scene.title)


def _b64f(a: NDArray[Any]) -> str:
    """Little-endian float32 bytes in base64, as the viewer's other arrays."""
    import base64

    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def write_hand_viewer(scene: HandGraspScene, out: str) -> str:
    """Write the viewer page to ``out`` (atomically); returns the path."""
    write_atomic(out, hand_viewer_html(scene))
    return out

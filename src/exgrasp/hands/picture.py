"""``hand.png``: a hand grasp drawn by exgrasp's renderer from MuJoCo's geoms.

The object (grey) with its regions (splats in the region colours, as in
``regions.png``), the hand's colliding geoms as triangle meshes at the grasp's
configuration (sand), and the certified contacts as balls in their region's
colour.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .model import Hand, import_mujoco
from .scene import Pose, build_scene
from .upstream import ObjectMesh, renderer

HAND_COLOR = (0.87, 0.75, 0.58)


def primitive_mesh(kind: int, size: NDArray[np.float64], mujoco: Any, model: Any, g: int) -> Any:
    """A ``trimesh.Trimesh`` of MuJoCo geom ``g`` in its own frame (None for planes and others)."""
    import trimesh

    t = mujoco.mjtGeom
    if kind == t.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == t.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[12, 12])
    if kind == t.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=20)
    if kind == t.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size[:3])
    if kind == t.mjGEOM_ELLIPSOID:
        s = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        s.apply_scale(size[:3])
        return s
    if kind == t.mjGEOM_MESH:
        mid = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        f0, nf = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        return trimesh.Trimesh(model.mesh_vert[v0 : v0 + nv].copy(),
                               model.mesh_face[f0 : f0 + nf].copy(), process=False)
    return None


def hand_link_meshes(hand: Hand, obj: ObjectMesh, wrist: Pose, joints: dict[str, float]
                     ) -> list[tuple[str, NDArray[np.float64], NDArray[np.int64]]]:
    """Per hand link (body) with colliding geoms: ``(name, vertices (V, 3), faces (F, 3))``,
    in the object frame at a configuration (link order: MuJoCo's body order)."""
    mujoco = import_mujoco()
    scene = build_scene(hand, obj, wrist=wrist)
    scene.data.qpos[scene.qadr] = scene.joint_vector(joints)
    mujoco.mj_kinematics(scene.model, scene.data)
    m, d = scene.model, scene.data
    per: dict[int, tuple[list, list, int]] = {}
    for g in np.flatnonzero(scene.is_hand):
        mesh = primitive_mesh(int(m.geom_type[g]), np.asarray(m.geom_size[g]), mujoco, m, int(g))
        if mesh is None:
            continue
        body = int(m.geom_bodyid[g])
        verts, faces, base = per.get(body, ([], [], 0))
        rot = d.geom_xmat[g].reshape(3, 3)
        verts.append(np.asarray(mesh.vertices) @ rot.T + d.geom_xpos[g])
        faces.append(np.asarray(mesh.faces) + base)
        per[body] = (verts, faces, base + len(mesh.vertices))
    return [(m.body(b).name, np.concatenate(v), np.concatenate(f))
            for b, (v, f, _) in sorted(per.items())]


def hand_triangles(hand: Hand, obj: ObjectMesh, wrist: Pose, joints: dict[str, float]
                   ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertices (V, 3) and faces (F, 3) of the hand's colliding geoms at a configuration."""
    verts, faces, base = [], [], 0
    for _, v, f in hand_link_meshes(hand, obj, wrist, joints):
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.concatenate(verts), np.concatenate(faces)


def render_hand_grasp(regions_path: str, hand: Hand, obj: ObjectMesh, entry: dict[str, Any],
                      *, size: tuple[int, int] = (512, 512)) -> NDArray[np.uint8]:
    """The picture of one ``handgrasps.json`` entry (front and back views), (H, W, 3) uint8."""
    r = renderer()
    rs = r.region_scene(regions_path, mesh=obj)
    w = entry["wrist"]
    hv, hf = hand_triangles(hand, obj, Pose(tuple(w["position"]), tuple(w["quaternion"])),
                            entry["joints"])
    ov, of = np.asarray(obj.vertices), np.asarray(obj.faces)
    vertices = np.concatenate([ov, hv])
    faces = np.concatenate([of, hf + len(ov)])
    colors = np.concatenate([np.tile([0.8, 0.8, 0.8], (len(of), 1)),
                             np.tile(HAND_COLOR, (len(hf), 1))])
    chosen = [c for c in entry["contacts"] if c["region"] is not None]
    radius = 0.04 * float(np.linalg.norm(obj.bounds[1] - obj.bounds[0])) / 2
    spheres = r.Spheres(np.array([c["point"] for c in chosen]).reshape(-1, 3),
                      np.full(len(chosen), radius),
                      np.array([rs.colors[c["region"]] for c in chosen]).reshape(-1, 3),
                      tuple(f"{c['region']}" for c in chosen))
    panels = r.render_scene(vertices, faces, colors, spheres=spheres, splats=rs.splats,
                          views=("front", "back"), size=size)
    title = (f"{hand.source}: certified Q(C) >= {entry['certified_quality']:.3g}, "
             f"Q(C) = {entry['quality']:.3g}")
    return r.compose(r.trim_rows(panels), title=title, captions=["front", "back"])

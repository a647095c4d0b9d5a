"""Curved test objects for issue 9: a box with a finely tessellated fillet, fine cylinders,
float32-rounded (near-coplanar) caps, and grasps on them.

Built here from arrays (no files), so the tests can vary the tessellation.
"""

from __future__ import annotations

import numpy as np

from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.mesh.geometry import volume_centroid
from exgrasp.mesh.objects import ObjectMesh


def _mesh(vertices, faces, name: str) -> ObjectMesh:
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    _, com = volume_centroid(v, f)
    return ObjectMesh(v, f, f"test:{name}", com, True)


def prism(profile, depth: float, name: str = "prism") -> ObjectMesh:
    """A convex counter-clockwise polygon ``profile`` (P, 2) in the (x, z) plane, extruded
    along y over ``[-depth/2, depth/2]`` (m): side quads and fan-triangulated caps."""
    p = np.asarray(profile, dtype=np.float64)
    k = len(p)
    front = np.column_stack([p[:, 0], np.full(k, -depth / 2), p[:, 1]])
    back = np.column_stack([p[:, 0], np.full(k, depth / 2), p[:, 1]])
    c = p.mean(axis=0)
    v = np.vstack([front, back, [[c[0], -depth / 2, c[1]], [c[0], depth / 2, c[1]]]])
    i = np.arange(k)
    j = (i + 1) % k
    # ccw in (x, z) seen from -y... the orientation is fixed below from the volume sign
    sides = np.vstack([np.column_stack([i, j, k + j]), np.column_stack([i, k + j, k + i])])
    caps = np.vstack([np.column_stack([np.full(k, 2 * k), j, i]),
                      np.column_stack([np.full(k, 2 * k + 1), k + i, k + j])])
    f = np.vstack([sides, caps])
    vol, _ = volume_centroid(v, f)
    if vol < 0:
        f = f[:, ::-1]
    return _mesh(v, f, name)


def filleted_box(half: float = 0.03, radius: float = 0.02, segments: int = 240) -> ObjectMesh:
    """A 2 half x 2 half x 2 half box (m) whose +x/+z edge is a 90-degree fillet of ``segments``."""
    a, r = half, radius
    t = np.linspace(0.0, np.pi / 2, segments + 1)
    arc = np.column_stack([a - r + r * np.cos(t), a - r + r * np.sin(t)])
    profile = np.vstack([[[-a, -a], [a, -a]], arc, [[-a, a]]])
    return prism(profile, 2 * a, f"fillet-{segments}")


def cylinder(sections: int, radius: float = 0.03, height: float = 0.1) -> ObjectMesh:
    """A cylinder about z with ``sections`` side quads and fan caps (m)."""
    import trimesh

    m = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return _mesh(m.vertices, m.faces, f"cylinder-{sections}")


def rounded_float32(obj: ObjectMesh, seed: int = 0) -> ObjectMesh:
    """``obj`` turned by a random rotation and its vertices rounded to float32: planar caps
    become slightly non-coplanar (about 1e-8 of the size)."""
    from scipy.spatial.transform import Rotation

    rot = Rotation.random(random_state=seed).as_matrix()
    v = (obj.vertices @ rot.T).astype(np.float32).astype(np.float64)
    return _mesh(v, obj.faces, obj.source.removeprefix("test:") + "-f32")


def family_on(obj: ObjectMesh, contacts: int, model: ContactModel, beta: float, seed: int = 0,
              task=None):
    """A family of ``contacts`` contacts at area-uniform samples of ``obj`` (the gravity task by
    default), re-drawn (seeded) until the example is valid for the ``quality`` goal."""
    from exgrasp.core.family import Family
    from exgrasp.core.task import gravity_task
    from exgrasp.errors import DegenerateExampleError
    from exgrasp.mesh.objects import sample_surface

    task = gravity_task() if task is None else task
    rng = np.random.default_rng(seed)
    for _ in range(200):
        pos, nor, _ = sample_surface(obj, contacts, seed=int(rng.integers(2**31)))
        reach = float(np.linalg.norm(obj.vertices - obj.center_of_mass, axis=1).max())
        g = Grasp(pos, nor, (model,), obj.center_of_mass, reach)
        try:
            fam = Family.build(g, task, "quality", beta)
        except DegenerateExampleError:
            continue
        if fam.example_quality > 0:
            return fam
    raise AssertionError(f"no valid example of {contacts} contacts on {obj.source}")

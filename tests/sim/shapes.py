"""Small meshes for the simulation tests (built here, no files)."""

from __future__ import annotations

import numpy as np

from exgrasp.objects import ObjectMesh, volume_centroid


def l_prism(size: float = 0.06, arm: float = 0.02, height: float = 0.02) -> ObjectMesh:
    """An L-shaped prism (concave, watertight), m, outward normals."""
    ring = np.array([[0, 0], [size, 0], [size, arm], [arm, arm], [arm, size], [0, size]], dtype=float)
    n = len(ring)
    vertices = np.vstack([np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, height)]])
    fan = [(3, 4, 5), (3, 5, 0), (3, 0, 1), (3, 1, 2)]  # the polygon is star-shaped from vertex 3
    faces = [(a + n, b + n, c + n) for a, b, c in fan] + [(a, c, b) for a, b, c in fan]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n)]
    f = np.array(faces, dtype=np.int64)
    _, com = volume_centroid(vertices, f)
    return ObjectMesh(vertices - com, f, "test:L", np.zeros(3), True)

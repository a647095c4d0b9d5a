"""The procedurally built library of objects (:data:`BUILTIN_OBJECTS`), made on first use."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .geometry import face_geometry, volume_centroid
from .objects import ObjectMesh
from .repair import closed_and_consistent

if TYPE_CHECKING:
    pass


BUILTIN_OBJECTS: dict[str, str] = {
    "octahedron": "regular octahedron, vertices 0.1 m from the center on each axis (8 faces)",
    "box": "box 0.10 x 0.08 x 0.06 m (12 faces)",
    "cylinder": "capped cylinder, radius 0.04 m, height 0.12 m, axis z, 48 segments",
    "sphere": "sphere of radius 0.05 m (icosphere, 3 subdivisions)",
    "bowl": "open hemispherical bowl, outer radius 0.1 m, wall 0.006 m, rounded rim, opening +z",
    "mug": "mug, outer radius 0.04 m, height 0.1 m, wall 0.005 m, handle on the +x side",
    "basket": "open rectangular basket 0.30 x 0.20 x 0.15 m, wall and floor 0.008 m",
}
"""Name -> one-line description of every built-in object (metres, z up)."""

BUILTIN_PREFIX = "builtin:"


# --------------------------------------------------------------------------------------
# Built-in objects
# --------------------------------------------------------------------------------------


def _revolve(
    rx: NDArray[np.float64],
    ry: NDArray[np.float64],
    z: NDArray[np.float64],
    cos_t: NDArray[np.float64],
    sin_t: NDArray[np.float64],
    skip: frozenset[tuple[int, int]] = frozenset(),
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed surface swept by a profile around the z axis.

    The profile is a polyline ``(r_i, z_i)`` whose first and last points lie on the
    axis (``r == 0``) and that keeps the solid on its left (counter-clockwise in the
    ``(r, z)`` half-plane); ring ``i`` (profile point ``i + 1``) is the loop of
    vertices ``(rx_i cos t, ry_i sin t, z_i)`` over the increasing angles ``t``.

    Parameters
    ----------
    rx, ry, z : (P,) float64 arrays
        Profile, m; ``rx`` and ``ry`` scale cosine and sine (equal for a circle).
    cos_t, sin_t : (N,) float64 arrays
        Cosine and sine of the ring angles, counter-clockwise seen from +z.
    skip : set of (ring, segment)
        Quads to leave out (ring ``i`` to ``i + 1``, angular segment ``a`` to ``a + 1``).

    Returns
    -------
    vertices : (2 + (P - 2) N, 3) float64 array
        Bottom pole, rings, top pole; ring ``i`` vertex ``a`` is ``1 + i N + a``.
    faces : (F, 3) int64 array
        Outward-wound triangles.
    """
    n = len(cos_t)
    k = len(z) - 2
    rings = np.stack(
        [
            rx[1:-1, None] * cos_t[None, :],
            ry[1:-1, None] * sin_t[None, :],
            np.broadcast_to(z[1:-1, None], (k, n)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.vstack([[0.0, 0.0, z[0]], rings, [0.0, 0.0, z[-1]]])
    top = 1 + k * n
    a = np.arange(n)
    b = (a + 1) % n
    faces = [np.stack([np.zeros(n, np.int64), 1 + b, 1 + a], axis=1)]
    for i in range(k - 1):
        keep = np.array([(i, s) not in skip for s in range(n)])
        ri, rj = 1 + i * n, 1 + (i + 1) * n
        faces.append(np.stack([ri + a, ri + b, rj + b], axis=1)[keep])
        faces.append(np.stack([ri + a, rj + b, rj + a], axis=1)[keep])
    last = 1 + (k - 1) * n
    faces.append(np.stack([last + a, last + b, np.full(n, top)], axis=1))
    return vertices, np.vstack(faces).astype(np.int64)


def _circle_profile(
    profile: list[tuple[float, float]],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    p = np.asarray(profile, dtype=np.float64)
    return p[:, 0], p[:, 0], p[:, 1]


def _uniform_angles(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t = 2.0 * np.pi * np.arange(n) / n
    return np.cos(t), np.sin(t)


def _orient_convex(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Wind each face of a convex mesh around its centroid so that normals point away."""
    normals, _ = face_geometry(vertices, faces)
    centers = vertices[faces].mean(axis=1) - vertices.mean(axis=0)
    inward = np.einsum("ij,ij->i", normals, centers) < 0.0
    out = faces.copy()
    out[inward] = out[inward][:, ::-1]
    return out


def _build_octahedron() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    s = 0.1
    v = np.array(
        [[s, 0, 0], [-s, 0, 0], [0, s, 0], [0, -s, 0], [0, 0, s], [0, 0, -s]], dtype=np.float64
    )
    f = np.array([[x, y, z] for x in (0, 1) for y in (2, 3) for z in (4, 5)], dtype=np.int64)
    return v, _orient_convex(v, f)


def _build_box() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    half = np.array([0.10, 0.08, 0.06]) / 2.0
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    v = corners * half
    # vertex index = 4 i + 2 j + k with i, j, k in {0, 1}
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))])
    return v, _orient_convex(v, f.astype(np.int64))


def _build_cylinder() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    r, h = 0.04, 0.12
    rx, ry, z = _circle_profile([(0.0, -h / 2), (r, -h / 2), (r, h / 2), (0.0, h / 2)])
    return _revolve(rx, ry, z, *_uniform_angles(48))


def _build_sphere() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    v = np.array(ico.vertices, dtype=np.float64)
    return v, _orient_convex(v, np.array(ico.faces, dtype=np.int64))


def _arc(
    cr: float, cz: float, radius: float, start: float, stop: float, count: int
) -> list[tuple[float, float]]:
    """``count`` points after ``start`` up to and including ``stop`` (angles in degrees)."""
    t = np.radians(np.linspace(start, stop, count + 1)[1:])
    return [(cr + radius * math.cos(x), cz + radius * math.sin(x)) for x in t]


def _build_bowl() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    outer, wall = 0.1, 0.006
    inner = outer - wall
    profile = [(0.0, -outer)]
    profile += _arc(0.0, 0.0, outer, -90.0, 0.0, 6)  # outer wall, up to the rim
    profile += _arc(outer - wall / 2, 0.0, wall / 2, 0.0, 180.0, 6)  # lip, ends on the inner wall
    profile += _arc(0.0, 0.0, inner, 0.0, -90.0, 6)[:-1]  # inner wall, down to the pole
    profile += [(0.0, -inner)]
    rx, ry, z = _circle_profile(profile)
    return _revolve(rx, ry, z, *_uniform_angles(24))


def _build_basket() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    hx, hy, height, wall = 0.15, 0.10, 0.15, 0.008
    rx = np.array([0.0, hx, hx, hx - wall, hx - wall, 0.0])
    ry = np.array([0.0, hy, hy, hy - wall, hy - wall, 0.0])
    z = np.array([0.0, 0.0, height, height, wall, wall])
    cos_t = np.array([1.0, -1.0, -1.0, 1.0])
    sin_t = np.array([1.0, 1.0, -1.0, -1.0])
    return _revolve(rx, ry, z, cos_t, sin_t)


def _zip_loops(
    outer: NDArray[np.int64], inner: NDArray[np.int64], points: NDArray[np.float64]
) -> NDArray[np.int64]:
    """Triangulate the planar ring between a convex outer loop and an inner loop (2-D).

    Both loops surround the origin of ``points``. Walking both by angle, an outer edge
    takes its triangle when the walk on the inner loop passes the edge's middle angle,
    so each outer vertex fans over the inner vertices that face it.
    """
    ang = np.arctan2(points[:, 1], points[:, 0])
    outer = outer[np.argsort(ang[outer])]
    inner = inner[np.argsort(ang[inner])]
    ao = np.append(ang[outer], ang[outer[0]] + 2 * np.pi)
    ai = np.append(ang[inner], ang[inner[0]] + 2 * np.pi)
    no, ni = len(outer), len(inner)
    i = j = 0
    tris = []
    while i < no or j < ni:
        if j == ni or (i < no and 0.5 * (ao[i] + ao[i + 1]) <= ai[j + 1]):
            tris.append((outer[i], outer[(i + 1) % no], inner[j % ni]))
            i += 1
        else:
            tris.append((outer[i % no], inner[(j + 1) % ni], inner[j]))
            j += 1
    return np.array(tris, dtype=np.int64)


def _build_mug() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Cup (surface of revolution) and half-torus handle, one watertight body.

    The cup's rings leave one wide flat facet strip facing +x (angles -phi..phi).
    The handle is half a torus whose centre circle is centred on that plane, so both
    tube ends are circles lying exactly in it; the two wall quads around them are
    replaced by triangulated rings joining the quad corners to the tube ends.
    """
    r_out, height, wall = 0.04, 0.1, 0.005
    r_in = r_out - wall
    tube, bend, z_mid = 0.006, 0.0175, 0.055  # tube radius, centre-circle radius, its height
    n_around, n_tube, n_sweep = 40, 16, 16
    phi = math.radians(15.0)

    t = np.concatenate(
        [[-phi], phi + (2 * np.pi - 2 * phi) * np.arange(n_around - 1) / (n_around - 1)]
    )
    cos_t, sin_t = np.cos(t), np.sin(t)
    cos_t[0], sin_t[0] = cos_t[1], -sin_t[1]  # the +x strip is exactly planar
    half_w = r_out * sin_t[1]
    z_lo, z_hi = z_mid - bend, z_mid + bend  # tube ends
    lip_z = height - wall / 2
    profile = [
        (0.0, 0.0),
        (r_out, 0.0),
        (r_out, z_lo - half_w),
        (r_out, z_lo + half_w),
        (r_out, z_hi - half_w),
        (r_out, z_hi + half_w),
        (r_out, lip_z),
    ]
    profile += _arc(r_out - wall / 2, lip_z, wall / 2, 0.0, 180.0, 6)
    profile += [(r_in, wall), (0.0, wall)]
    rx, ry, z = _circle_profile(profile)
    # ring i is profile point i + 1: the attachment quads are rings 1-2 and 3-4, segment 0
    cup_v, cup_f = _revolve(rx, ry, z, cos_t, sin_t, skip=frozenset({(1, 0), (3, 0)}))

    x_wall = r_out * cos_t[1]
    psi = -np.pi / 2 + np.pi * np.arange(n_sweep + 1) / n_sweep
    beta = 2 * np.pi * (np.arange(n_tube) + 0.5) / n_tube
    cp, sp = np.cos(psi)[:, None], np.sin(psi)[:, None]
    cb, sb = np.cos(beta)[None, :], np.sin(beta)[None, :]
    spread = bend + tube * cb  # distance from the centre circle's centre, (1, n_tube)
    tube_x = x_wall + spread * cp
    tube_v = np.stack(
        [tube_x, np.broadcast_to(tube * sb, tube_x.shape), z_mid + spread * sp], axis=-1
    )
    tube_v[0, :, 0] = x_wall  # both ends lie exactly in the wall plane
    tube_v[-1, :, 0] = x_wall
    base = len(cup_v)
    vertices = np.vstack([cup_v, tube_v.reshape(-1, 3)])

    a = np.arange(n_tube)
    b = (a + 1) % n_tube
    tube_f = []
    for q in range(n_sweep):
        ri, rj = base + q * n_tube, base + (q + 1) * n_tube
        tube_f.append(np.stack([ri + a, ri + b, rj + b], axis=1))
        tube_f.append(np.stack([ri + a, rj + b, rj + a], axis=1))

    def ring(i: int, s: int) -> int:
        return 1 + i * n_around + s

    patches = []
    for lower_ring, tube_ring, z_c in ((1, 0, z_lo), (3, n_sweep, z_hi)):
        corners = np.array(
            [
                ring(lower_ring, 0),
                ring(lower_ring, 1),
                ring(lower_ring + 1, 1),
                ring(lower_ring + 1, 0),
            ]
        )
        end = base + tube_ring * n_tube + a
        loop = np.concatenate([corners, end])
        local = np.zeros((len(vertices), 2))
        local[loop] = vertices[loop][:, 1:] - [0.0, z_c]
        tris = _zip_loops(corners, end, local)
        normals, _ = face_geometry(vertices, tris)
        back = normals[:, 0] < 0.0
        tris[back] = tris[back][:, ::-1]
        patches.append(tris)
    faces = np.vstack([cup_f, *tube_f, *patches]).astype(np.int64)
    return vertices, faces


_BUILDERS: dict[str, Callable[[], tuple[NDArray[np.float64], NDArray[np.int64]]]] = {
    "octahedron": _build_octahedron,
    "box": _build_box,
    "cylinder": _build_cylinder,
    "sphere": _build_sphere,
    "bowl": _build_bowl,
    "mug": _build_mug,
    "basket": _build_basket,
}


@cache
def _builtin_cached(name: str) -> ObjectMesh:
    vertices, faces = _BUILDERS[name]()
    volume, centroid = volume_centroid(vertices, faces)
    if not (volume > 0.0 and closed_and_consistent(faces, len(vertices))):
        raise AssertionError(f"builtin:{name}: construction is not a watertight outward mesh")
    return ObjectMesh(
        vertices=vertices - centroid,
        faces=faces,
        source=BUILTIN_PREFIX + name,
        center_of_mass=np.zeros(3),
        watertight=True,
    )


def builtin_object(name: str) -> ObjectMesh:
    """A procedurally built object from :data:`BUILTIN_OBJECTS`.

    Every built-in is in metres, z up, watertight, wound outward and translated so
    that its volume centroid (center of mass at uniform density) is the origin.
    The result is cached; it is immutable, so sharing it is safe.

    Parameters
    ----------
    name : str
        A key of :data:`BUILTIN_OBJECTS` (a leading ``"builtin:"`` is accepted).

    Returns
    -------
    ObjectMesh
        With ``source == "builtin:" + name`` and ``center_of_mass == 0``.

    Raises
    ------
    InputError
        Unknown name (the message lists the known ones).
    """
    if not isinstance(name, str):
        raise InputError(f"builtin:{name!r}: object name must be a string")
    if name.startswith(BUILTIN_PREFIX):
        name = name[len(BUILTIN_PREFIX) :]
    if name not in _BUILDERS:
        raise InputError(
            f"{BUILTIN_PREFIX}{name}: unknown object; known: {', '.join(BUILTIN_OBJECTS)}"
        )
    return _builtin_cached(name)

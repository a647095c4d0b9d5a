"""Landing's pruning compiled (numba): the triangles that can hold a contact's closest point.

:func:`exgrasp.regions.connected.land` finds the closest surface point of each
example contact by an exact test (:func:`~exgrasp.mesh.closest.closest_on_triangles`)
on the triangles that can win. Which can win follows from the distances to the
vertices alone: with ``u`` the distance from the contact to the nearest vertex
of any face (a point of the surface), a triangle holds a point within ``u``
only if each of its corners lies within ``u + e_f`` of the contact, ``e_f`` its
longest edge (every point of a triangle is within ``e_f`` of each corner).

In numpy that takes a dozen passes over (contacts x vertices) and (contacts x
faces) arrays; the two loops here do it in one pass each (:func:`face_reach`
once per mesh, :func:`near_faces` per contact). The distances are computed
directly (``sqrt(dx^2 + dy^2 + dz^2)``, a few ulps of the distance), and the
bound is widened by ``64 eps`` relative and ``64 eps`` times the coordinates'
size, far above both roundings, so every triangle that can win is kept. numba is
optional (the ``fast`` extra): :func:`landing_compiled` says whether these loops
run (numba installed and the membership kernel on).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..core.membership.kernel import HAVE_NUMBA, compiled_loop, kernel_enabled

_EPS = float(np.finfo(np.float64).eps)


def landing_compiled() -> bool:
    """Whether :func:`~exgrasp.regions.connected.land` prunes with these compiled loops."""
    return HAVE_NUMBA and kernel_enabled()


def _face_reach_py(v, faces, longest, used):  # noqa: ANN001, ANN202
    """Each face's longest edge into ``longest`` (F,), the vertices of a face into ``used``
    (V,); returns the largest ``|v|``."""
    for f in range(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        used[a] = True
        used[b] = True
        used[c] = True
        e = 0.0
        for p, q in ((a, b), (b, c), (c, a)):
            dx = v[q, 0] - v[p, 0]
            dy = v[q, 1] - v[p, 1]
            dz = v[q, 2] - v[p, 2]
            s = dx * dx + dy * dy + dz * dz
            if s > e:
                e = s
        longest[f] = math.sqrt(e)
    size = 0.0
    for i in range(v.shape[0]):
        s = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
        if s > size:
            size = s
    return size


def _near_faces_py(v, faces, longest, used, point, slack, dist, out):  # noqa: ANN001, ANN202
    """Faces (ascending, into ``out``) whose three corners lie within ``u + e_f`` of
    ``point`` (widened); ``dist`` (V,) is scratch. Returns their number."""
    best = np.inf
    for i in range(v.shape[0]):
        dx = v[i, 0] - point[0]
        dy = v[i, 1] - point[1]
        dz = v[i, 2] - point[2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        dist[i] = d
        if used[i] and d < best:
            best = d
    widen = 1.0 + 64.0 * 2.220446049250313e-16
    count = 0
    for f in range(faces.shape[0]):
        reach = (best + longest[f]) * widen + slack
        if (dist[faces[f, 0]] <= reach and dist[faces[f, 1]] <= reach
                and dist[faces[f, 2]] <= reach):
            out[count] = f
            count += 1
    return count


def _jit(py_function):  # noqa: ANN001, ANN202
    return compiled_loop(py_function, "landing")


def face_reach(vertices: NDArray[np.float64], faces: NDArray[np.int64]
               ) -> tuple[NDArray[np.float64], NDArray[np.bool_], float]:
    """What :func:`near_faces` needs of a mesh.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
        m.
    faces : ndarray of int, shape (F, 3)
        Indices in ``[0, V)`` (not checked here).

    Returns
    -------
    longest : ndarray, shape (F,)
        Each triangle's longest edge (m).
    used : ndarray of bool, shape (V,)
        The vertices of some face (the others are not on the surface).
    size : float
        The largest ``|v|`` (m), for the rounding slack.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    longest = np.empty(len(f))
    used = np.zeros(len(v), dtype=bool)
    size = _jit(_face_reach_py)(v, f, longest, used)
    return longest, used, float(size)


def near_faces(vertices: NDArray[np.float64], faces: NDArray[np.int64],
               reach: tuple[NDArray[np.float64], NDArray[np.bool_], float],
               points: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(point, face) pairs whose face can hold the point's closest surface point.

    Parameters
    ----------
    vertices, faces
        As for :func:`face_reach`.
    reach
        :func:`face_reach` of the mesh.
    points : ndarray, shape (K, 3)
        m.

    Returns
    -------
    who, face : ndarray of int, shape (P,)
        By point, faces ascending within each; every face of least distance to a
        point is among its pairs, and each point has at least one pair.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    longest, used, size = reach
    pts = np.ascontiguousarray(np.atleast_2d(points), dtype=np.float64)
    fn = _jit(_near_faces_py)
    dist = np.empty(len(v))
    out = np.empty(len(f), dtype=np.int64)
    who, which = [], []
    for k in range(len(pts)):
        slack = 64.0 * _EPS * (size + float(np.abs(pts[k]).sum()))
        n = fn(v, f, longest, used, pts[k], slack, dist, out)
        who.append(np.full(n, k, dtype=np.int64))
        which.append(out[:n].copy())
    if not who:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(who), np.concatenate(which)

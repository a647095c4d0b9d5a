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
from ..mesh.closest import closest_on_triangles

_EPS = float(np.finfo(np.float64).eps)
_AGREES: dict[str, bool] = {}


def landing_compiled() -> bool:
    """Whether :func:`~exgrasp.regions.connected.land` prunes with these compiled loops."""
    return HAVE_NUMBA and kernel_enabled()


def exact_test_compiled() -> bool:
    """Whether :func:`land_points` may run (the compiled loops run and
    :func:`einsum_agrees`); else landing runs the exact test in numpy on the pruned pairs."""
    return landing_compiled() and einsum_agrees()


def einsum_agrees() -> bool:
    """Whether :func:`land_points` computes this numpy's
    :func:`~exgrasp.mesh.closest.closest_on_triangles` bit for bit (checked once per process).

    That function's dot products are ``np.einsum("ij,ij->i")`` sums of three products,
    whose order and rounding (lanes, fused multiply-adds) belong to numpy's build, not
    to the formula; the compiled loop writes out the order of the x86-64 builds (two
    lanes from zero). The check lands 738 points on each of sixteen triangles
    (random, right-angled, needle-thin, collinear, with a repeated corner, far from
    the origin): a grid that reaches every region of the closest-point test, the
    corners, the edges' midpoints and zero coordinates (where the sign of a zero
    shows); it compares points (signs of zeros included)
    and distances with numpy's. Where any differs, landing keeps the numpy exact test.
    """
    if "einsum" not in _AGREES:
        _AGREES["einsum"] = _probe()
    return _AGREES["einsum"]


def probe_cases() -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The (triangle (3, 3), points (k, 3)) cases of :func:`einsum_agrees`."""
    rng = np.random.default_rng(20261216)
    triangles = [rng.normal(size=(3, 3)) for _ in range(10)]
    triangles += [np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
                  np.array([[-0.0, 0.0, -0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 3.0]]),
                  np.array([[0.0, 0.0, 0.0], [1.0, 1e-9, 0.0], [2.0, 0.0, 1e-12]]),
                  np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]),
                  np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, -1.0, 0.5]]),
                  0.05 * rng.normal(size=(3, 3)) + 1e3]
    grid = np.array([-1.5, -1.0, -0.5, -0.0, 0.0, 0.25, 0.5, 1.0, 2.0])
    lattice = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    cases = []
    for t in triangles:
        centre = t.mean(axis=0)
        size = float(np.abs(t - centre).max()) or 1.0
        cases.append((t, np.vstack([centre + size * lattice, t, 0.5 * (t + np.roll(t, 1, axis=0)),
                                    centre + size * rng.normal(size=(1, 3)), np.zeros((1, 3)),
                                    -np.zeros((1, 3))])))
    return cases


def _probe() -> bool:
    faces = np.array([[0, 1, 2]], dtype=np.int64)
    for t, pts in probe_cases():
        # read-only, as landing keeps them on a mesh: the same compiled specialization
        longest, used, size = face_reach(t, faces)
        corners = first_corners(faces, 3)
        for a in (longest, used, *corners):
            a.flags.writeable = False
        got, dist = land_points(t, faces, (longest, used, size), pts, corners)
        k = len(pts)
        want = closest_on_triangles(pts, np.repeat(t[:1], k, axis=0),
                                    np.repeat(t[1:2], k, axis=0), np.repeat(t[2:], k, axis=0))
        want_d = np.linalg.norm(want - pts, axis=1)
        if not (np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
                and np.array_equal(dist, want_d)):
            return False
    return True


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


def _land_py(v, faces, longest, used, first, by_first, points, size, dist, closest, distance):  # noqa: ANN001, ANN202, E501
    """For each point: the pruning of :func:`_near_faces_py`, and on each face that passes
    the exact test of :func:`~exgrasp.mesh.closest.closest_on_triangles` (its arithmetic,
    operation by operation) and the distance ``|q - p|`` of ``np.linalg.norm``; the first
    face of least distance wins. The faces are visited from their first corner
    (``by_first[first[i]:first[i + 1]]``, the faces whose corner 0 is vertex ``i``, of
    :func:`first_corners`), only at vertices within the largest reach: a face is kept
    only if all three corners are within its reach. Writes ``closest`` (K, 3) and
    ``distance`` (K,)."""
    widen = 1.0 + 64.0 * 2.220446049250313e-16
    longest_all = 0.0
    for f in range(longest.shape[0]):
        if longest[f] > longest_all:
            longest_all = longest[f]
    for k in range(points.shape[0]):
        p0, p1, p2 = points[k, 0], points[k, 1], points[k, 2]
        slack = 64.0 * 2.220446049250313e-16 * (size + ((abs(p0) + abs(p1)) + abs(p2)))
        # squared distances: the test sqrt(s) <= reach widened to s <= reach^2 (1 + 16 eps),
        # which keeps every face the unsquared test keeps (the roundings of the root and
        # of the square are an ulp each)
        best_sq = np.inf
        for i in range(v.shape[0]):
            dx = v[i, 0] - p0
            dy = v[i, 1] - p1
            dz = v[i, 2] - p2
            d = dx * dx + dy * dy + dz * dz
            dist[i] = d
            if used[i] and d < best_sq:
                best_sq = d
        best = math.sqrt(best_sq)
        # every face's reach is at most this one (rounding is monotonic)
        outer = (best + longest_all) * widen + slack
        outer_sq = outer * outer * (1.0 + 16.0 * 2.220446049250313e-16)
        least = np.inf
        winner = -1
        q0 = q1 = q2 = 0.0
        for i0 in range(v.shape[0]):
            if not dist[i0] <= outer_sq:
                continue
            for e in range(first[i0], first[i0 + 1]):
                f = by_first[e]
                ia, ib, ic = faces[f, 0], faces[f, 1], faces[f, 2]
                reach = (best + longest[f]) * widen + slack
                reach_sq = reach * reach * (1.0 + 16.0 * 2.220446049250313e-16)
                if not (dist[ia] <= reach_sq and dist[ib] <= reach_sq
                        and dist[ic] <= reach_sq):
                    continue
                a0, a1, a2 = v[ia, 0], v[ia, 1], v[ia, 2]
                b0, b1, b2 = v[ib, 0], v[ib, 1], v[ib, 2]
                c0, c1, c2 = v[ic, 0], v[ic, 1], v[ic, 2]
                ab0, ab1, ab2 = b0 - a0, b1 - a1, b2 - a2
                ac0, ac1, ac2 = c0 - a0, c1 - a1, c2 - a2
                ap0, ap1, ap2 = p0 - a0, p1 - a1, p2 - a2
                bp0, bp1, bp2 = p0 - b0, p1 - b1, p2 - b2
                cp0, cp1, cp2 = p0 - c0, p1 - c1, p2 - c2
                # np.einsum("ij,ij->i") of 3 columns as numpy's SIMD kernel sums them (two
                # lanes from zero, then the lanes added; checked by einsum_agrees)
                d1 = ((0.0 + ab0 * ap0) + ab2 * ap2) + ((0.0 + ab1 * ap1) + 0.0)
                d2 = ((0.0 + ac0 * ap0) + ac2 * ap2) + ((0.0 + ac1 * ap1) + 0.0)
                d3 = ((0.0 + ab0 * bp0) + ab2 * bp2) + ((0.0 + ab1 * bp1) + 0.0)
                d4 = ((0.0 + ac0 * bp0) + ac2 * bp2) + ((0.0 + ac1 * bp1) + 0.0)
                d5 = ((0.0 + ab0 * cp0) + ab2 * cp2) + ((0.0 + ab1 * cp1) + 0.0)
                d6 = ((0.0 + ac0 * cp0) + ac2 * cp2) + ((0.0 + ac1 * cp1) + 0.0)
                va = d3 * d6 - d5 * d4
                vb = d5 * d2 - d1 * d6
                vc = d1 * d4 - d3 * d2
                # the last of closest_on_triangles' overrides that holds wins
                if d6 >= 0 and d5 <= d6:
                    x0, x1, x2 = c0, c1, c2
                elif d3 >= 0 and d4 <= d3:
                    x0, x1, x2 = b0, b1, b2
                elif d1 <= 0 and d2 <= 0:
                    x0, x1, x2 = a0, a1, a2
                elif va <= 0 and d4 - d3 >= 0 and d5 - d6 >= 0:
                    e43, e56 = d4 - d3, d5 - d6
                    t = e43 / (e43 + e56) if e43 + e56 != 0 else 0.0
                    x0, x1, x2 = b0 + t * (c0 - b0), b1 + t * (c1 - b1), b2 + t * (c2 - b2)
                elif vb <= 0 and d2 >= 0 and d6 <= 0:
                    t = d2 / (d2 - d6) if d2 - d6 != 0 else 0.0
                    x0, x1, x2 = a0 + t * ac0, a1 + t * ac1, a2 + t * ac2
                elif vc <= 0 and d1 >= 0 and d3 <= 0:
                    t = d1 / (d1 - d3) if d1 - d3 != 0 else 0.0
                    x0, x1, x2 = a0 + t * ab0, a1 + t * ab1, a2 + t * ab2
                else:
                    denom = (va + vb) + vc
                    sv = vb / denom if denom != 0 else 0.0
                    sw = vc / denom if denom != 0 else 0.0
                    x0 = (a0 + sv * ab0) + sw * ac0
                    x1 = (a1 + sv * ab1) + sw * ac1
                    x2 = (a2 + sv * ab2) + sw * ac2
                e0, e1, e2 = x0 - p0, x1 - p1, x2 - p2
                d = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
                # the faces come by first corner, not in order: the least distance, then
                # the lowest face (closest_points' first of equal distance)
                if d < least or (d == least and f < winner):
                    least = d
                    winner = f
                    q0, q1, q2 = x0, x1, x2
        closest[k, 0] = q0
        closest[k, 1] = q1
        closest[k, 2] = q2
        distance[k] = least


def _nearest_py(positions, points, out):  # noqa: ANN001, ANN202
    """Per point, the first position of least distance (``np.argmin`` of the distances of
    :func:`~exgrasp.regions.connected.distances`: squares summed in coordinate order, the
    root; the first NaN wins, as argmin's)."""
    n, dim = positions.shape
    for k in range(points.shape[0]):
        # a root only when the sum of squares falls: a smaller sum whose root rounds to
        # the best root so far keeps the earlier position (argmin's first of equal)
        least = np.inf
        best = np.inf
        at = 0
        for s in range(n):
            if dim == 3:  # the common case, unrolled
                e0 = positions[s, 0] - points[k, 0]
                e1 = positions[s, 1] - points[k, 1]
                e2 = positions[s, 2] - points[k, 2]
                total = (e0 * e0 + e1 * e1) + e2 * e2
            else:
                total = 0.0
                for i in range(dim):
                    e = positions[s, i] - points[k, i]
                    total = e * e if i == 0 else total + e * e
            if total != total:  # argmin: the first NaN
                at = s
                break
            if total < least:
                least = total
                root = math.sqrt(total)
                if root < best:
                    best = root
                    at = s
        out[k] = at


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


def land_points(vertices: NDArray[np.float64], faces: NDArray[np.int64],
                reach: tuple[NDArray[np.float64], NDArray[np.bool_], float],
                points: NDArray[np.float64],
                corners: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None,
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The closest surface point of each of ``points`` and its distance, in one compiled loop.

    The pruning of :func:`near_faces`, then on the faces that pass the exact test of
    :func:`~exgrasp.mesh.closest.closest_on_triangles` (the same operations in the same
    order, so the same numbers) and the distance of ``np.linalg.norm``; per point the
    first face of least distance wins, as in
    :func:`~exgrasp.mesh.closest.closest_points`.

    Parameters
    ----------
    vertices, faces
        As for :func:`face_reach`.
    reach
        :func:`face_reach` of the mesh.
    points : ndarray, shape (K, 3)
        m.
    corners
        :func:`first_corners` of the faces (computed here when not given).

    Returns
    -------
    closest : ndarray, shape (K, 3)
        m.
    distance : ndarray, shape (K,)
        m.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    longest, used, size = reach
    start, by_first = first_corners(f, len(v)) if corners is None else corners
    pts = np.ascontiguousarray(np.atleast_2d(points), dtype=np.float64)
    closest = np.empty((len(pts), 3))
    distance = np.empty(len(pts))
    _jit(_land_py)(v, f, longest, used, start, by_first, pts, float(size), np.empty(len(v)),
                   closest, distance)
    return closest, distance


def first_corners(faces: NDArray[np.int64], n_vertices: int
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The faces grouped by their first corner: ``by_first[start[i]:start[i + 1]]`` are
    the faces whose corner 0 is vertex ``i`` (ascending), shapes (V + 1,) and (F,)."""
    f = np.ascontiguousarray(faces, dtype=np.int64)
    start = np.zeros(int(n_vertices) + 1, dtype=np.int64)
    np.cumsum(np.bincount(f[:, 0], minlength=int(n_vertices)), out=start[1:])
    if landing_compiled():  # a counting sort: the stable argsort's order
        by_first = np.empty(len(f), dtype=np.int64)
        _jit(_by_first_py)(f, start, by_first)
        return start, by_first
    return start, np.argsort(f[:, 0], kind="stable").astype(np.int64)


def _by_first_py(faces, start, out):  # noqa: ANN001, ANN202
    """Faces by first corner, ascending within each (``start`` the groups' offsets)."""
    fill = start[:-1].copy()
    for f in range(faces.shape[0]):
        a = faces[f, 0]
        out[fill[a]] = f
        fill[a] += 1


def nearest_rows(positions: NDArray[np.float64], points: NDArray[np.float64]
                 ) -> NDArray[np.int64]:
    """Index of the position nearest to each point (the first of equal distance), shape (K,).

    :func:`~exgrasp.regions.connected.nearest_each` compiled: the same distances, so
    the same indices. ``positions`` (S, d), ``points`` (K, d), m.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    pts = np.ascontiguousarray(np.atleast_2d(points), dtype=np.float64)
    out = np.empty(len(pts), dtype=np.int64)
    _jit(_nearest_py)(pos, pts, out)
    return out

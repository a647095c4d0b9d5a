"""Mesh topology and repair: welding, cleaning, consistent outward orientation, bodies."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..tol import TOL
from .geometry import face_geometry, signed_volumes6

if TYPE_CHECKING:
    pass


# --------------------------------------------------------------------------------------
# Topology: welding, cleaning, orientation
# --------------------------------------------------------------------------------------


def weld(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Faces re-indexed so that vertices closer than ``TOL.weld`` (1e-10) of the mesh size are one."""
    extent = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    step = extent * TOL.weld if extent > 0.0 else 1.0
    keys = np.round((vertices - vertices.min(axis=0)) / step).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    # every vertex is replaced by the first vertex of its group
    return first[inverse.reshape(-1)][faces].astype(np.int64)


def compact(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Drop unreferenced vertices and renumber the faces."""
    used, inverse = np.unique(faces, return_inverse=True)
    return vertices[used], inverse.reshape(faces.shape).astype(np.int64)


def _edge_table(
    faces: NDArray[np.int64], n_vertices: int
) -> tuple[NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64]]:
    """Undirected key, direction flag (u < v) and use count of each of the 3F directed edges."""
    e = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    key = np.minimum(e[:, 0], e[:, 1]) * n_vertices + np.maximum(e[:, 0], e[:, 1])
    forward = e[:, 0] < e[:, 1]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return key, forward, counts[inverse.reshape(-1)]


def closed_and_consistent(faces: NDArray[np.int64], n_vertices: int) -> bool:
    """Every edge in exactly two faces, traversed in opposite directions."""
    key, forward, count = _edge_table(faces, n_vertices)
    if not np.all(count == 2):
        return False
    order = np.argsort(key, kind="stable")
    f = forward[order]
    return bool(np.all(f[0::2] != f[1::2]))


def _winding_number(points: NDArray[np.float64], tris: NDArray[np.float64]) -> NDArray[np.float64]:
    """Generalised winding number of a closed triangle soup (T, 3, 3) at points (P, 3)."""
    out = np.empty(len(points))
    for i, p in enumerate(points):
        a, b, c = (tris[:, k] - p for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", a, c) * lb
            + np.einsum("ij,ij->i", b, c) * la
        )
        out[i] = 2.0 * np.arctan2(det, den).sum() / (4.0 * np.pi)
    return out


def _nesting_depth(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    labels: NDArray[np.int64],
    n_comp: int,
    closed_ids: NDArray[np.int64],
) -> NDArray[np.int64]:
    """How many other closed patches enclose each closed patch.

    Patch ``i`` is inside patch ``j`` when its bounding box lies in ``j``'s and the
    winding number of ``j`` is about 1 at (up to 32 of) ``i``'s vertices; patches that
    merely intersect have vertices outside and do not count.
    """
    by_label = np.argsort(labels, kind="stable")
    starts = np.concatenate([[0], np.cumsum(np.bincount(labels, minlength=n_comp))])
    tri = vertices[faces[by_label]]
    lo = np.minimum.reduceat(tri.min(axis=1), starts[:-1])[closed_ids]
    hi = np.maximum.reduceat(tri.max(axis=1), starts[:-1])[closed_ids]
    depth = np.zeros(len(closed_ids), dtype=np.int64)
    for i, ci in enumerate(closed_ids):
        inside_box = np.all(lo[i] >= lo, axis=1) & np.all(hi[i] <= hi, axis=1)
        inside_box[i] = False
        if not inside_box.any():
            continue
        own = np.unique(faces[by_label[starts[ci] : starts[ci + 1]]])
        probe = vertices[own[:: max(1, len(own) // 32)]]
        for j in np.flatnonzero(inside_box):
            cj = closed_ids[j]
            w = _winding_number(probe, tri[starts[cj] : starts[cj + 1]])
            if np.all(np.abs(w) > 0.5):
                depth[i] += 1
    return depth


def orient(
    vertices: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.int64], int, int]:
    """Consistent, outward winding.

    Faces are grouped into patches connected across manifold edges (edges of
    exactly two faces). Within a patch the winding is propagated from one face by a
    breadth-first traversal. Then each patch is turned as a whole: a closed patch so
    that its signed volume is positive, or negative when it lies inside an odd number
    of other closed patches (a cavity); an open patch so that as little area as
    possible changes orientation from the file (open surfaces have no inside).

    Returns
    -------
    faces : (F, 3) int64 array
        Re-wound faces.
    n_flipped : int
        Number of faces whose orientation changed.
    n_cavities : int
        Number of closed patches oriented as cavities.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    n_faces = len(faces)
    nv = len(vertices)
    key, forward, count = _edge_table(faces, nv)
    face_of = np.repeat(np.arange(n_faces, dtype=np.int64), 3)
    two = np.flatnonzero(count == 2)
    order = two[np.argsort(key[two], kind="stable")]
    ea, eb = order[0::2], order[1::2]
    fa, fb = face_of[ea], face_of[eb]
    same_dir = forward[ea] == forward[eb]  # the two faces disagree: one must flip
    keep = fa != fb
    fa, fb, same_dir = fa[keep], fb[keep], same_dir[keep]
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    pair_key, first = np.unique(lo * n_faces + hi, return_index=True)
    lo, hi, same_dir = lo[first], hi[first], same_dir[first]

    graph = coo_matrix((np.ones(len(lo)), (lo, hi)), shape=(n_faces, n_faces)).tocsr()
    n_comp, labels = connected_components(graph, directed=False)
    roots = np.unique(labels, return_index=True)[1]
    # one traversal from a virtual root joined to the first face of every patch
    virtual = n_faces
    rows = np.concatenate([lo, hi, np.full(len(roots), virtual)])
    cols = np.concatenate([hi, lo, roots])
    full = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_faces + 1, n_faces + 1)).tocsr()
    _, pred = breadth_first_order(full, virtual, directed=True, return_predecessors=True)
    pred = pred.astype(np.int64)
    pred[virtual] = virtual
    parity = np.zeros(n_faces + 1, dtype=bool)
    tree = np.flatnonzero(pred[:n_faces] != virtual)
    if len(tree):
        k = np.minimum(tree, pred[tree]) * n_faces + np.maximum(tree, pred[tree])
        parity[tree] = same_dir[np.searchsorted(pair_key, k)]
    # pointer jumping: parity of the path from each face to the virtual root
    p = pred
    while np.any(p != virtual):
        parity = parity ^ parity[p]
        p = p[p]
    flip = parity[:n_faces]

    wound = faces.copy()
    wound[flip] = wound[flip][:, ::-1]

    # closed patches: all three edges of every face are shared by exactly two faces
    face_closed = (count == 2).reshape(-1, 3).all(axis=1)
    comp_closed = np.bincount(labels, weights=~face_closed, minlength=n_comp) == 0
    _, areas = face_geometry(vertices, faces)
    origin = vertices.mean(axis=0)
    v6 = signed_volumes6(vertices, wound, origin)[0]
    comp_vol = np.bincount(labels, weights=v6, minlength=n_comp)
    comp_area = np.bincount(labels, weights=areas, minlength=n_comp)
    flipped_area = np.bincount(labels, weights=areas * flip, minlength=n_comp)

    depth = np.zeros(n_comp, dtype=np.int64)
    closed_ids = np.flatnonzero(comp_closed)
    if len(closed_ids) > 1:
        depth[closed_ids] = _nesting_depth(vertices, wound, labels, n_comp, closed_ids)

    turn = np.where(
        comp_closed,
        (comp_vol < 0.0) != (depth % 2 == 1),
        flipped_area > 0.5 * comp_area,
    )
    final = flip ^ turn[labels]
    out = faces.copy()
    out[final] = out[final][:, ::-1]
    n_cavities = int(np.count_nonzero(comp_closed & (depth % 2 == 1)))
    return out, int(np.count_nonzero(final)), n_cavities


def count_bodies(faces: NDArray[np.int64], n_vertices: int) -> int:
    """Number of vertex-connected components (as trimesh's ``body_count``)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = faces[:, [0, 1, 1, 2]].reshape(-1, 2)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n_vertices, n_vertices))
    return int(connected_components(graph, directed=False)[0])

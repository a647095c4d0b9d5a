"""The growth's graph bookkeeping compiled (numba): floods and frontier batches on CSR arrays.

:func:`exgrasp.regions.grow.grow_component` grows a region ring by ring; in
numpy each ring costs a few small array operations (``neighbours``,
``unique``, ``setdiff1d``), which dominate when the decisions themselves are
compiled. The two loops here do the same set operations in one pass each,
on the adjacency's CSR arrays (``indptr``, ``indices``) and a status array
(``-1`` undecided, ``0`` outside, ``1`` member):

* :func:`flood`: add to the component every decided member connected to a
  layer already in it; returns the layer and everything added (the order of
  the numpy version: layer by layer);
* :func:`next_batch`: the frontier (undecided neighbours of the newly added
  members), widened by further rings of undecided neighbours while it holds
  fewer than ``min_batch`` candidates; both returned sorted, as sets equal to
  the numpy version's;
* :func:`edge_csr`: the CSR arrays of a triangle mesh's edge graph, straight
  from the faces (a count, a fill and a small sort per row), the arrays
  scipy.sparse builds from the same edges.

Pure bookkeeping: the decisions stay with the caller, so the grown component
is the one the numpy path grows (the tests compare the batches of both).
numba is optional (the ``fast`` extra): :func:`growth_compiled` says whether
these loops run (numba installed and the membership kernel on, see
:func:`~exgrasp.core.membership.kernel.kernel_enabled`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.membership.kernel import HAVE_NUMBA, compiled_loop, kernel_enabled


def growth_compiled() -> bool:
    """Whether :func:`~exgrasp.regions.grow.grow_component` uses these compiled loops."""
    return HAVE_NUMBA and kernel_enabled()


def _flood_py(indptr, indices, status, comp, layer, out):  # noqa: ANN001, ANN202
    """Breadth-first over members from ``layer``; writes layer + added into ``out``, returns count."""
    count = 0
    for i in range(len(layer)):
        out[count] = layer[i]
        count += 1
    head = 0
    while head < count:
        v = out[head]
        head += 1
        for e in range(indptr[v], indptr[v + 1]):
            u = indices[e]
            if status[u] == 1 and not comp[u]:
                comp[u] = True
                out[count] = u
                count += 1
    return count


def _batch_py(indptr, indices, status, added, min_batch, mark, stamp, out):  # noqa: ANN001, ANN202
    """Frontier of ``added`` widened to ``min_batch``; ``out[:n_batch]`` the batch (unsorted),
    ``out[:n_front]`` its first ring. ``mark`` holds stamps ``< stamp`` (the marks of this call)."""
    n = 0
    for i in range(len(added)):
        v = added[i]
        for e in range(indptr[v], indptr[v + 1]):
            u = indices[e]
            if status[u] == -1 and mark[u] != stamp:
                mark[u] = stamp
                out[n] = u
                n += 1
    n_front = n
    lo = 0
    while n < min_batch and lo < n:
        hi = n
        for i in range(lo, hi):
            v = out[i]
            for e in range(indptr[v], indptr[v + 1]):
                u = indices[e]
                if status[u] == -1 and mark[u] != stamp:
                    mark[u] = stamp
                    out[n] = u
                    n += 1
        lo = hi
    return n_front, n


def _edges_py(faces, n, indptr, indices):  # noqa: ANN001, ANN202
    """Symmetric edge graph of triangles ``faces`` (F, 3) on ``n`` vertices, in CSR: fills
    ``indptr`` (n + 1) and ``indices`` (at least 6 F) with each row's neighbours sorted and
    unique; returns their number."""
    start = np.zeros(n + 1, dtype=np.int64)
    for t in range(faces.shape[0]):
        for c in range(3):
            start[faces[t, c] + 1] += 2  # edges (c, c+1) and (c-1, c) both touch corner c
    for i in range(n):
        start[i + 1] += start[i]
    fill = start[:-1].copy()
    buf = np.empty(start[n], dtype=np.int64)
    for t in range(faces.shape[0]):
        for c in range(3):
            a = faces[t, c]
            b = faces[t, (c + 1) % 3]
            buf[fill[a]] = b
            fill[a] += 1
            buf[fill[b]] = a
            fill[b] += 1
    # rows sorted without a sort: the graph is symmetric, so going through the vertices j
    # in order and appending j to each of its neighbours' rows fills every row ascending,
    # with repeats side by side
    row = np.empty(start[n], dtype=np.int64)
    end = start[:-1].copy()
    for j in range(n):
        for e in range(start[j], start[j + 1]):
            i = buf[e]
            if end[i] == start[i] or row[end[i] - 1] != j:
                row[end[i]] = j
                end[i] += 1
    count = 0
    indptr[0] = 0
    for i in range(n):
        for e in range(start[i], end[i]):
            indices[count] = row[e]
            count += 1
        indptr[i + 1] = count
    return count


def _jit(py_function):  # noqa: ANN001, ANN202
    return compiled_loop(py_function, "growth")


def flood(indptr: NDArray[np.int32], indices: NDArray[np.int32], status: NDArray[np.int8],
          comp: NDArray[np.bool_], layer: NDArray[np.int64]) -> NDArray[np.int64]:
    """Add to ``comp`` (in place) the members (``status == 1``) connected to ``layer``.

    Parameters
    ----------
    indptr, indices : ndarray of int
        The symmetric adjacency's CSR arrays, shapes (S + 1,) and (E,).
    status : ndarray of int8, shape (S,)
    comp : ndarray of bool, shape (S,)
        The component so far; ``layer`` must be in it already.
    layer : ndarray of int, shape (k,)

    Returns
    -------
    ndarray of int, shape (k + added,)
        ``layer``, then every candidate added, in breadth-first order.
    """
    out = np.empty(len(status), dtype=np.int64)
    count = _jit(_flood_py)(indptr, indices, status, comp,
                            np.ascontiguousarray(layer, dtype=np.int64), out)
    return out[:count]


def next_batch(indptr: NDArray[np.int32], indices: NDArray[np.int32], status: NDArray[np.int8],
               added: NDArray[np.int64], min_batch: int, mark: NDArray[np.int64],
               stamp: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The frontier of ``added`` and the batch it widens to, both sorted.

    Parameters
    ----------
    indptr, indices, status
        As for :func:`flood`.
    added : ndarray of int
        The members added to the component since the last batch.
    min_batch : int
        Rings of undecided neighbours are added while the batch is smaller.
    mark : ndarray of int64, shape (S,)
        Scratch, updated in place; every entry must be below ``stamp`` (pass
        a fresh ``stamp`` each call).
    stamp : int

    Returns
    -------
    frontier : ndarray of int
        The undecided neighbours of ``added``.
    batch : ndarray of int
        ``frontier`` and the rings added to it.
    """
    out = np.empty(len(status), dtype=np.int64)
    n_front, n = _jit(_batch_py)(indptr, indices, status,
                                 np.ascontiguousarray(added, dtype=np.int64), int(min_batch),
                                 mark, int(stamp), out)
    return np.sort(out[:n_front]), np.sort(out[:n])


def edge_csr(faces: NDArray[np.int64], n_vertices: int) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """CSR arrays ``(indptr, indices)`` of the edge graph of triangles ``faces``.

    Parameters
    ----------
    faces : ndarray of int, shape (F, 3)
        Vertex indices in ``[0, n_vertices)`` (not checked here).
    n_vertices : int

    Returns
    -------
    indptr : ndarray of int32, shape (V + 1,)
    indices : ndarray of int32, shape (E,)
        Row ``i``'s neighbours ``indices[indptr[i]:indptr[i + 1]]``, ascending and
        unique: every ``j`` with an edge ``(i, j)`` or ``(j, i)`` in a face (a face
        that repeats a vertex joins it to itself, as scipy.sparse keeps it). int64
        instead of int32 where the counts do not fit.
    """
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    n = int(n_vertices)
    wide = max(n, 6 * len(faces)) >= np.iinfo(np.int32).max
    dtype = np.int64 if wide else np.int32
    indptr = np.empty(n + 1, dtype=dtype)
    indices = np.empty(6 * len(faces), dtype=dtype)
    count = _jit(_edges_py)(faces, n, indptr, indices)
    return indptr, indices[:count].copy()

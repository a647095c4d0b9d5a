"""Neighbour graphs of candidate contacts and regions grown over them.

A region a hand can slide in (the independent contact regions of Roa and
Suarez) is a *connected* part of ``W_n``. Connectivity is a graph on the
candidates:

* mesh vertices: the mesh's edges (:func:`mesh_adjacency`);
* area samples: two samples are neighbours when they lie within a stated
  ``radius`` of each other and their normals do not point apart
  (``n_i . n_j > 0``, so the two sides of a thin wall are not joined;
  :func:`radius_adjacency`).

:func:`grow_component` grows the component that holds a seed breadth-first
and decides only candidates next to it (the frontier), a batch at a time;
:func:`component_of` takes the same component out of an answer decided for
every candidate. The two agree because each decision is exact and does not
depend on which other candidates are decided with it.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import breadth_first_order
from scipy.spatial import cKDTree

from ..errors import InputError
from .grow_kernel import edge_csr, growth_compiled, next_batch
from .grow_kernel import flood as compiled_flood

MIN_BATCH = 256
"""Candidates decided together while growing: the frontier, widened by further
rings of undecided neighbours until it holds at least this many."""


def mesh_adjacency(faces: NDArray[np.int64], n_vertices: int) -> sp.csr_matrix:
    """Vertex adjacency of a triangle mesh (its edges), symmetric CSR, shape (V, V).

    Entries are ``int8`` ones, indices sorted and unique in each row. With the
    compiled growth (:func:`~exgrasp.regions.grow_kernel.growth_compiled`) the
    arrays come straight from the faces (:func:`~exgrasp.regions.grow_kernel.edge_csr`),
    otherwise from a scipy.sparse build of the same edges; the two are equal.

    For an immutable faces array (read-only and owning its memory, as an
    :class:`~exgrasp.mesh.objects.ObjectMesh`'s faces, which its translated copies
    share) the graph is built on the first call and kept while that array lives:
    later calls with the same array return the same matrix, whose arrays are then
    read-only.

    Raises
    ------
    InputError
        A face index outside ``[0, n_vertices)``.
    """
    kept = _KEPT.get(id(faces))
    if kept is not None and kept[0]() is faces and kept[1] == n_vertices and _immutable(faces):
        return kept[2]
    m = _build_mesh_adjacency(faces, n_vertices)
    if _immutable(faces):
        for a in (m.data, m.indices, m.indptr):
            a.flags.writeable = False
        key = id(faces)
        # dropped when the faces array goes (a benign race at worst builds it twice)
        ref = weakref.ref(faces, lambda _, key=key: _KEPT.pop(key, None))
        _KEPT[key] = (ref, int(n_vertices), m)
    return m


_KEPT: dict[int, tuple[weakref.ref, int, sp.csr_matrix]] = {}
""":func:`mesh_adjacency` of immutable faces arrays, by the array's id."""


def _immutable(faces: object) -> bool:
    return (type(faces) is np.ndarray and not faces.flags.writeable and faces.base is None
            and faces.dtype == np.int64)


def _build_mesh_adjacency(faces: NDArray[np.int64], n_vertices: int) -> sp.csr_matrix:
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) and (faces.min() < 0 or faces.max() >= n_vertices):
        raise InputError(f"faces: index out of range [0, {n_vertices}): min {faces.min()}, "
                         f"max {faces.max()}")
    if growth_compiled():
        indptr, indices = edge_csr(faces, n_vertices)
        data = np.ones(len(indices), dtype=np.int8)
        m = sp.csr_matrix((data, indices, indptr), shape=(n_vertices, n_vertices))
        m.has_canonical_format = True  # sorted, unique: as edge_csr returns them
        return m
    return scipy_mesh_adjacency(faces, n_vertices)


def scipy_mesh_adjacency(faces: NDArray[np.int64], n_vertices: int) -> sp.csr_matrix:
    """:func:`mesh_adjacency` by a general scipy.sparse build (the path without numba)."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    i = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2]])
    j = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0]])
    return _symmetric(i, j, n_vertices)


def default_radius(area: float, count: int) -> float:
    """``2 sqrt(area / count)``: twice the mean spacing of ``count`` samples on ``area``.

    A uniform sample then has about ``4 pi`` (12.6) neighbours per sample.
    """
    return 2.0 * float(np.sqrt(area / max(1, count)))


def radius_adjacency(positions: NDArray[np.float64], normals: NDArray[np.float64],
                     radius: float) -> sp.csr_matrix:
    """Samples within ``radius`` (m) of each other whose normals satisfy ``n_i . n_j > 0``.

    Parameters
    ----------
    positions, normals : ndarray, shape (S, 3)
    radius : float
        m, > 0.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (S, S), symmetric
    """
    pairs = cKDTree(positions).query_pairs(float(radius), output_type="ndarray")
    if len(pairs):
        keep = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]]) > 0.0
        pairs = pairs[keep]
    return _symmetric(pairs[:, 0], pairs[:, 1], len(positions))


def _symmetric(i: NDArray[np.int64], j: NDArray[np.int64], n: int) -> sp.csr_matrix:
    data = np.ones(2 * len(i), dtype=np.int8)
    m = sp.csr_matrix((data, (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    m.sum_duplicates()
    m.data[:] = 1
    return m


def neighbours(adjacency: sp.csr_matrix, rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """Every neighbour of the nodes ``rows`` (sorted, unique; may include ``rows``)."""
    rows = np.asarray(rows, dtype=np.int64)
    if not len(rows):
        return rows
    ptr = adjacency.indptr
    starts, ends = ptr[rows], ptr[rows + 1]
    lengths = ends - starts
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    # positions starts[k] .. ends[k] - 1 of every row k, concatenated
    offsets = np.repeat(starts - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
    return np.unique(adjacency.indices[np.arange(total) + offsets]).astype(np.int64)


def component_of(adjacency: sp.csr_matrix, members: NDArray[np.bool_],
                 seed: int) -> NDArray[np.bool_]:
    """The connected component holding ``seed`` of the graph restricted to ``members``.

    Returns all False when ``seed`` is not a member.
    """
    members = np.asarray(members, dtype=bool)
    out = np.zeros(len(members), dtype=bool)
    if not members[seed]:
        return out
    keep = np.flatnonzero(members)
    sub = adjacency[keep][:, keep]
    order = breadth_first_order(sub, int(np.searchsorted(keep, seed)), directed=False,
                                return_predecessors=False)
    out[keep[order]] = True
    return out


def grow_component(
    adjacency: sp.csr_matrix, seed: int,
    decide: Callable[[NDArray[np.int64]], NDArray[np.bool_]],
    min_batch: int | None = None,
    known: NDArray[np.int8] | None = None,
) -> tuple[NDArray[np.bool_], int]:
    """Grow the member component holding ``seed`` breadth-first.

    Parameters
    ----------
    adjacency : scipy.sparse.csr_matrix, shape (S, S), symmetric
    seed : int
    decide : callable
        ``decide(rows) -> members`` (bool, one per row) for candidate indices
        ``rows`` (sorted, unique); called only on undecided candidates.
    min_batch : int
        Each call gets the frontier (undecided neighbours of the newly added
        members), widened by more rings of undecided candidates while it
        holds fewer than ``min_batch``. The first frontier is the seed itself
        (when undecided): one call decides it with the rings around it, which
        the next calls would ask for if it is a member (wasted only when it is
        not; ``min_batch=1`` decides the seed alone).
    known : ndarray of int8, shape (S,), optional
        Decisions made already: -1 undecided, 0 outside, 1 member.

    Returns
    -------
    component : ndarray of bool, shape (S,)
        All False when the seed is not a member.
    decided : int
        Candidates decided.
    """
    min_batch = MIN_BATCH if min_batch is None else min_batch
    s = adjacency.shape[0]
    status = (np.full(s, -1, dtype=np.int8) if known is None
              else np.array(known, dtype=np.int8))  # -1 undecided, 0 outside, 1 member
    comp = np.zeros(s, dtype=bool)
    first = np.array([seed], dtype=np.int64)
    decided = 0
    compiled = growth_compiled()
    ptr, ind = adjacency.indptr, adjacency.indices
    mark = np.zeros(s, dtype=np.int64) if compiled else None

    def rings(added: NDArray[np.int64], stamp: int, size: int
              ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        if compiled:  # the same sets, by the loops of grow_kernel
            return next_batch(ptr, ind, status, added, size, mark, stamp)
        return _batch(adjacency, added, status, size)

    stamp = 0
    if status[seed] == -1:
        # the seed is the first frontier: decided with the rings around it, up to min_batch
        # candidates in one call (the calls after it need them if the seed is a member)
        batch = first
        if min_batch > 1:
            stamp += 1
            status[seed] = 0  # not among its own rings
            _, around = rings(first, stamp, min_batch - 1)
            status[seed] = -1
            batch = np.insert(around, np.searchsorted(around, seed), seed)  # sorted, unique
        status[batch] = decide(batch).astype(np.int8)
        decided = len(batch)
    if status[seed] != 1:
        return comp, decided
    comp[seed] = True

    def flood(layer: NDArray[np.int64]) -> NDArray[np.int64]:
        if compiled:
            return compiled_flood(ptr, ind, status, comp, layer)
        return _flood(adjacency, layer, status, comp)

    added = flood(first)
    while True:
        stamp += 1
        frontier, batch = rings(added, stamp, min_batch)
        if not len(frontier):
            break
        status[batch] = decide(batch).astype(np.int8)
        decided += len(batch)
        # members joined to the component: the frontier's members, then members next to them
        layer = frontier[status[frontier] == 1]
        comp[layer] = True
        added = flood(layer)
    return comp, decided


def _batch(adjacency: sp.csr_matrix, added: NDArray[np.int64], status: NDArray[np.int8],
           min_batch: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The frontier of ``added`` (undecided neighbours) and the batch it widens to (numpy)."""
    frontier = neighbours(adjacency, added)
    frontier = frontier[status[frontier] == -1]
    batch, ring = frontier, frontier
    while len(batch) < min_batch and len(ring):
        ring = neighbours(adjacency, ring)
        ring = ring[status[ring] == -1]
        ring = np.setdiff1d(ring, batch, assume_unique=True)
        if not len(ring):
            break
        batch = np.union1d(batch, ring)
    return frontier, batch


def _flood(adjacency: sp.csr_matrix, layer: NDArray[np.int64], status: NDArray[np.int8],
           comp: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Add to ``comp`` the decided members connected to ``layer`` (in ``comp`` already);
    returns ``layer`` and everything added."""
    new = [layer]
    while len(layer):
        nb = neighbours(adjacency, layer)
        layer = nb[(status[nb] == 1) & ~comp[nb]]
        comp[layer] = True
        new.append(layer)
    return np.concatenate(new)

"""Neighbour graphs and grown regions (:mod:`exgrasp.regions.grow`).

Graphs are checked against their definition, built here by brute force; the growth against
the connected component of the global answer (scipy's ``connected_components``).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.sparse.csgraph import connected_components

from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.errors import InputError
from exgrasp.regions.grow import (
    component_of,
    default_radius,
    grow_component,
    mesh_adjacency,
    neighbours,
    radius_adjacency,
    scipy_mesh_adjacency,
)


def test_default_radius_is_twice_the_spacing():
    assert_allclose(default_radius(4.0, 100), 0.4, rtol=1e-15)


def _random_graph(rng: np.random.Generator, s: int, p: float) -> sp.csr_matrix:
    a = sp.random(s, s, density=p, random_state=np.random.RandomState(int(rng.integers(1 << 30))),
                  format="csr")
    a = ((a + a.T) > 0).astype(np.int8)
    a.setdiag(0)
    a.eliminate_zeros()
    return sp.csr_matrix(a)


def _component(adjacency: sp.csr_matrix, members: np.ndarray, seed: int) -> np.ndarray:
    """The component of ``seed`` among ``members``, by scipy's labelling (independent of grow)."""
    out = np.zeros(len(members), dtype=bool)
    if not members[seed]:
        return out
    keep = np.flatnonzero(members)
    _, label = connected_components(adjacency[keep][:, keep], directed=False)
    out[keep[label == label[np.searchsorted(keep, seed)]]] = True
    return out


def test_mesh_adjacency_of_a_tetrahedron_is_complete() -> None:
    faces = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])
    a = mesh_adjacency(faces, 5).toarray()  # vertex 4 is in no face: no neighbour
    want = np.ones((5, 5), dtype=np.int8) - np.eye(5, dtype=np.int8)
    want[4, :] = want[:, 4] = 0
    np.testing.assert_array_equal(a, want)


def _edge_matrix(faces: np.ndarray, n: int) -> np.ndarray:
    """Dense adjacency from the faces' edges, one by one (the definition)."""
    want = np.zeros((n, n), dtype=np.int8)
    for a, b, c in faces.tolist():
        for i, j in ((a, b), (b, c), (c, a)):
            want[i, j] = want[j, i] = 1
    return want


@given(seed=st.integers(0, 2**31 - 1), n=st.integers(3, 40), f=st.integers(1, 60))
def test_mesh_adjacency_is_the_faces_edges_on_both_paths(seed: int, n: int, f: int) -> None:
    """Random faces (repeated faces, faces that repeat a vertex, vertices of no face): the
    compiled path and the scipy one give the same CSR arrays, and both the definition."""
    rng = np.random.default_rng(seed)
    faces = rng.integers(0, n, size=(f, 3))
    repeat = rng.random(f) < 0.2
    faces[repeat, 2] = faces[repeat, 0]  # a face that joins a vertex to itself
    faces[-1] = faces[0]  # a face twice
    want = _edge_matrix(faces, n)
    ref = scipy_mesh_adjacency(faces, n)
    paths = [True, False] if HAVE_NUMBA else [False]
    for compiled in paths:
        with use_kernel(compiled):
            a = mesh_adjacency(faces, n)
        np.testing.assert_array_equal(a.toarray(), want)
        assert a.data.dtype == np.int8 and a.has_canonical_format
        for x, y in ((a.indptr, ref.indptr), (a.indices, ref.indices), (a.data, ref.data)):
            assert x.dtype == y.dtype and np.array_equal(x, y)


def test_mesh_adjacency_of_an_objects_faces_is_built_once_and_read_only() -> None:
    """An ObjectMesh's faces (read-only, owning their memory, shared by translated copies):
    one matrix, read-only, equal to a fresh build; writable faces are built every time."""
    import gc

    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.mesh.objects import ObjectMesh
    from exgrasp.regions import grow

    base = builtin_object("mug")
    obj = ObjectMesh(base.vertices, base.faces, base.source, base.center_of_mass,
                     base.watertight)
    n = len(obj.vertices)
    a = mesh_adjacency(obj.faces, n)
    assert mesh_adjacency(obj.translated([1.0, 0.0, 0.0]).faces, n) is a
    assert all(not x.flags.writeable for x in (a.data, a.indices, a.indptr))
    fresh = scipy_mesh_adjacency(np.array(obj.faces), n)
    for x, y in ((a.indptr, fresh.indptr), (a.indices, fresh.indices), (a.data, fresh.data)):
        assert np.array_equal(x, y)
    assert mesh_adjacency(obj.faces, n + 1) is not a  # another vertex count: built again
    writable = np.array(obj.faces)
    assert mesh_adjacency(writable, n) is not mesh_adjacency(writable, n)
    key = id(obj.faces)
    assert key in grow._KEPT
    del obj, a
    gc.collect()
    assert key not in grow._KEPT  # dropped with its faces array


def test_mesh_adjacency_refuses_a_face_index_out_of_range() -> None:
    with pytest.raises(InputError, match=r"faces: index out of range \[0, 4\): min 0, max 4"):
        mesh_adjacency(np.array([[0, 1, 4]]), 4)
    with pytest.raises(InputError, match="min -1"):
        mesh_adjacency(np.array([[0, -1, 2]]), 4)


@given(seed=st.integers(0, 2**31 - 1), radius=st.sampled_from([0.05, 0.2, 0.5]))
def test_radius_adjacency_matches_brute_force(seed: int, radius: float) -> None:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1, 1, size=(60, 3))
    nor = rng.normal(size=(60, 3))
    nor /= np.linalg.norm(nor, axis=1, keepdims=True)
    a = radius_adjacency(pos, nor, radius).toarray()
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    want = (d <= radius) & (nor @ nor.T > 0)
    np.fill_diagonal(want, False)
    np.testing.assert_array_equal(a.astype(bool), want)
    assert set(np.unique(a)) <= {0, 1}


def test_radius_adjacency_does_not_join_the_two_sides_of_a_thin_wall() -> None:
    pos = np.array([[0.0, 0, 0], [0.0, 0, 0.001], [0.001, 0, 0]])
    nor = np.array([[0.0, 0, -1], [0.0, 0, 1], [0.0, 0, -1]])
    a = radius_adjacency(pos, nor, 0.01).toarray()
    np.testing.assert_array_equal(a, [[0, 0, 1], [0, 0, 0], [1, 0, 0]])


def test_neighbours_of_a_path() -> None:
    a = mesh_adjacency(np.array([[0, 1, 1], [2, 3, 3]]), 5)  # edges 0-1 and 2-3; 4 alone
    np.testing.assert_array_equal(neighbours(a, np.array([0])), [1])
    np.testing.assert_array_equal(neighbours(a, np.array([0, 1, 2])), [0, 1, 3])
    assert neighbours(a, np.array([4])).shape == (0,)
    assert neighbours(a, np.zeros(0, dtype=np.int64)).shape == (0,)


@given(seed=st.integers(0, 2**31 - 1), p=st.sampled_from([0.01, 0.03, 0.1]),
       fill=st.sampled_from([0.3, 0.7, 1.0]), min_batch=st.sampled_from([1, 7, 256]))
def test_growth_equals_the_component_of_the_global_answer(seed: int, p: float, fill: float,
                                                          min_batch: int) -> None:
    rng = np.random.default_rng(seed)
    s = 120
    adjacency = _random_graph(rng, s, p)
    members = rng.random(s) < fill
    start = int(rng.integers(s))
    decided = np.zeros(s, dtype=bool)

    def decide(rows: np.ndarray) -> np.ndarray:
        assert np.array_equal(rows, np.unique(rows)), "rows sorted and unique"
        assert not decided[rows].any(), "a candidate decided twice"
        decided[rows] = True
        return members[rows]

    comp, count = grow_component(adjacency, start, decide, min_batch=min_batch)
    want = _component(adjacency, members, start)
    np.testing.assert_array_equal(comp, want)
    np.testing.assert_array_equal(component_of(adjacency, members, start), want)
    assert count == decided.sum()
    # only the component and its rim need deciding (plus the widening when min_batch > 1)
    rim = (adjacency @ want.astype(np.int64) > 0) & ~want
    if min_batch == 1:
        assert not (decided & ~want & ~rim).any() or not members[start]


def test_growth_uses_known_decisions_and_a_seed_outside_is_empty() -> None:
    a = mesh_adjacency(np.array([[0, 1, 2], [2, 3, 4]]), 6)
    members = np.array([True, True, True, False, True, True])
    calls = []

    def decide(rows: np.ndarray) -> np.ndarray:
        calls.append(rows.tolist())
        return members[rows]

    known = np.full(6, -1, dtype=np.int8)
    known[[0, 3]] = [1, 0]
    comp, count = grow_component(a, 0, decide, min_batch=1, known=known)
    np.testing.assert_array_equal(comp, [True, True, True, False, True, False])
    assert all(0 not in c and 3 not in c for c in calls)  # known ones are never asked again
    assert count == sum(len(c) for c in calls)
    comp, count = grow_component(a, 3, decide, min_batch=1)
    assert not comp.any() and count == 1
    assert not component_of(a, members, 3).any()


def test_the_seed_is_decided_with_the_rings_around_it_in_one_call() -> None:
    """On a path 0-1-2-...-9 grown from 0 with min_batch 4: the first call holds the seed
    and its next three neighbours; a seed outside W_n still gives an empty component."""
    n = 10
    faces = np.array([[i, i + 1, i + 1] for i in range(n - 1)])  # edges i-(i+1) only
    a = mesh_adjacency(faces, n)
    members = np.array([True] * 6 + [False] * 4)
    for compiled in ([True, False] if HAVE_NUMBA else [False]):
        calls: list[list[int]] = []

        def decide(rows: np.ndarray, calls: list[list[int]] = calls) -> np.ndarray:
            calls.append(rows.tolist())
            return members[rows]

        with use_kernel(compiled):
            comp, count = grow_component(a, 0, decide, min_batch=4)
            np.testing.assert_array_equal(comp, members)
            assert calls == [[0, 1, 2, 3], [4, 5, 6, 7]]  # then the frontier {4}, widened
            assert count == 8
            calls.clear()
            comp, count = grow_component(a, 8, decide, min_batch=4)
        assert not comp.any() and calls == [[6, 7, 8, 9]] and count == 4

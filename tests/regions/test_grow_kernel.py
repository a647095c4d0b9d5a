"""The compiled growth bookkeeping (:mod:`exgrasp.regions.grow_kernel`).

Its floods and batches are checked against the numpy path of ``grow.py`` (the same
sets, call by call) and the grown regions of both paths against each other and
against the component of the global answer.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.task import ball_task
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.regions.grow import (
    component_of,
    grow_component,
    mesh_adjacency,
    neighbours,
    scipy_mesh_adjacency,
)
from exgrasp.regions.grow_kernel import edge_csr, flood, growth_compiled, next_batch
from exgrasp.regions.sample import sample_regions

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the compiled growth is not available to test")


def _random_graph(rng: np.random.Generator, s: int, p: float) -> sp.csr_matrix:
    a = sp.random(s, s, density=p, random_state=np.random.RandomState(int(rng.integers(1 << 30))),
                  format="csr")
    a = ((a + a.T) > 0).astype(np.int8)
    a.setdiag(0)
    a.eliminate_zeros()
    return sp.csr_matrix(a)


def _flood_by_sets(a: sp.csr_matrix, layer: np.ndarray, status: np.ndarray,
                   comp: np.ndarray) -> set[int]:
    """Members reachable from ``layer`` through members not yet in ``comp`` (plain sets)."""
    reach, todo = set(layer.tolist()), list(layer.tolist())
    while todo:
        v = todo.pop()
        for u in a.indices[a.indptr[v]:a.indptr[v + 1]].tolist():
            if status[u] == 1 and not comp[u] and u not in reach:
                reach.add(u)
                todo.append(u)
    return reach


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), p=st.sampled_from([0.01, 0.03, 0.1]),
       min_batch=st.sampled_from([1, 5, 40, 1000]))
def test_flood_and_batch_equal_the_set_definitions(seed: int, p: float, min_batch: int) -> None:
    rng = np.random.default_rng(seed)
    s = 150
    a = _random_graph(rng, s, p)
    status = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=s)
    start = int(rng.integers(s))
    status[start] = 1
    comp = np.zeros(s, dtype=bool)
    comp[start] = True
    want = _flood_by_sets(a, np.array([start]), status, comp)
    added = flood(a.indptr, a.indices, status, comp, np.array([start]))
    assert added[0] == start and len(set(added.tolist())) == len(added)
    assert set(added.tolist()) == want
    assert set(np.flatnonzero(comp).tolist()) == want
    # the frontier: undecided neighbours of what was added; rings added while too small
    mark = np.zeros(s, dtype=np.int64)
    frontier, batch = next_batch(a.indptr, a.indices, status, added, min_batch, mark, 1)
    nb = neighbours(a, added)
    np.testing.assert_array_equal(frontier, nb[status[nb] == -1])
    grown, ring = set(frontier.tolist()), frontier
    while len(grown) < min_batch and len(ring):
        nb = neighbours(a, ring)
        ring = np.array(sorted(set(nb[status[nb] == -1].tolist()) - grown), dtype=np.int64)
        grown |= set(ring.tolist())
    np.testing.assert_array_equal(batch, sorted(grown))
    # a second call with a new stamp sees nothing of the first
    again = next_batch(a.indptr, a.indices, status, added, min_batch, mark, 2)
    np.testing.assert_array_equal(again[1], batch)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), p=st.sampled_from([0.01, 0.03, 0.1]),
       fill=st.sampled_from([0.3, 0.7, 1.0]), min_batch=st.sampled_from([1, 7, 256]))
def test_both_paths_ask_the_same_batches(seed: int, p: float, fill: float, min_batch: int) -> None:
    rng = np.random.default_rng(seed)
    s = 200
    a = _random_graph(rng, s, p)
    members = rng.random(s) < fill
    start = int(rng.integers(s))
    known = np.full(s, -1, dtype=np.int8)
    pre = rng.random(s) < 0.1
    known[pre] = members[pre]
    runs = {}
    for compiled in (True, False):
        calls: list[list[int]] = []

        def decide(rows: np.ndarray, calls=calls) -> np.ndarray:
            calls.append(rows.tolist())
            return members[rows]

        with use_kernel(compiled):
            assert growth_compiled() == compiled
            comp, count = grow_component(a, start, decide, min_batch=min_batch, known=known)
        runs[compiled] = (comp, count, calls)
    np.testing.assert_array_equal(runs[True][0], runs[False][0])
    assert runs[True][1:] == runs[False][1:]
    want = component_of(a, np.where(known >= 0, known == 1, members), start)
    np.testing.assert_array_equal(runs[True][0], want)


def test_sphere_regions_grown_on_both_paths_equal_the_global_components() -> None:
    """icrcpp's setting (8 contacts over a sphere): kernel and numpy growth, and the global answer's
    components, give the same regions on every vertex."""
    i = np.arange(8) + 0.5
    phi, th = np.arccos(1 - 2 * i / 8), np.pi * (1 + 5**0.5) * i
    d = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)
    fam = Family.build(Grasp(0.05 * d, d, (ContactModel("hard", 0.5, 6),)), ball_task(),
                       "quality", 0.5)
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    obj = ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64), "icosphere(3)",
                     np.zeros(3), True)
    out = {}
    for compiled in (True, False):
        with use_kernel(compiled):
            out[compiled] = sample_regions(fam, obj, 1, 3, at="vertices", connected=True)
    flat = sample_regions(fam, obj, 1, 3, at="vertices", connected=True, grow=False)
    np.testing.assert_array_equal(out[True]["members"], out[False]["members"])
    np.testing.assert_array_equal(out[True]["members"], flat["members"])
    assert out[True]["params"]["connected"] == out[False]["params"]["connected"]
    sizes = out[True]["members"].sum(axis=1)
    assert sizes.min() > 20, sizes  # real regions, grown over many batches
    adjacency = mesh_adjacency(obj.faces, len(obj.vertices))
    for n, seed in enumerate(out[True]["params"]["connected"]["seeds"]):
        np.testing.assert_array_equal(
            out[True]["members"][n], component_of(adjacency, out[True]["members"][n], seed))


@pytest.mark.parametrize("subdivisions", [0, 2, 4])
def test_edge_csr_of_an_icosphere_is_scipys_build(subdivisions: int) -> None:
    """Every vertex of an icosphere has 5 or 6 neighbours; the arrays are scipy's."""
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    faces = np.asarray(m.faces, dtype=np.int64)
    indptr, indices = edge_csr(faces, len(m.vertices))
    ref = scipy_mesh_adjacency(faces, len(m.vertices))
    assert indptr.dtype == ref.indptr.dtype and np.array_equal(indptr, ref.indptr)
    assert indices.dtype == ref.indices.dtype and np.array_equal(indices, ref.indices)
    assert set(np.diff(indptr).tolist()) <= {5, 6}
    edges = {tuple(sorted(e)) for e in np.asarray(m.edges_unique).tolist()}
    assert len(indices) == 2 * len(edges)

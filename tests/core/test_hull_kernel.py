"""The hull's compiled certification loops (:mod:`exgrasp.core.hull_kernel`) against the numpy
path of :mod:`exgrasp.core.hull`: the same groups, sums, checks, incidence sets and rank
decisions, bit for bit, and whole families equal with the loops on and off."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import exgrasp.core.hull as hull_module
from exgrasp.core.family import Family
from exgrasp.core.hull import QhullTriangulation, incidence_from_products, wrench_scale
from exgrasp.core.hull_kernel import (
    hull_compiled,
    incidence_runs,
    merge_groups,
    surely_spans,
    vertex_checks,
)
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.errors import ExgraspWarning
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example
from exgrasp.planar.model import PLANAR_EXAMPLES, planar_ball_task, planar_example
from exgrasp.tol import TOL

from ..helpers import random_example, random_polytope_task

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the compiled hull loops are not available to test")


def _qhull_of(points: np.ndarray) -> tuple[QhullTriangulation, np.ndarray, float]:
    """Qhull's triangulation of ``points`` and the origin, as hull_facets makes it."""
    p = np.concatenate([points, np.zeros((1, points.shape[1]))])
    scale = wrench_scale(p)
    try:  # hull_facets' order: Q0 first in more than 4-D, then Qx
        return hull_module._qhull_triangulation(p / scale, "Q0" if p.shape[1] > 4 else ""), p, scale
    except hull_module.QhullError:
        return hull_module._qhull_triangulation(p / scale, "Qx"), p, scale


def _real_hulls():
    """Qhull triangulations of built-in examples and of seeded random point sets in 2-6 D."""
    for name in sorted(BUILTIN_EXAMPLES):
        yield _qhull_of(builtin_example(name).extremes()[0])
    rng = np.random.default_rng(3)
    for dim, m in ((2, 9), (3, 30), (4, 40), (5, 35), (6, 45)):
        yield _qhull_of(rng.normal(size=(m, dim)))
        yield _qhull_of(rng.normal(size=(m, dim)) + 3.0)  # the origin outside: a vertex
    # a cube's corners and face centres: many coplanar points, facets cut into pieces
    cube = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    yield _qhull_of(np.vstack([cube, np.eye(3), -np.eye(3)]))


def test_the_loops_run_here():
    """numba is installed and the membership kernel is on (else the module is skipped)."""
    assert hull_compiled()
    with use_kernel(False):
        assert not hull_compiled()


def test_merge_groups_are_the_numpy_groups_and_sums_on_real_hulls():
    seen_merged = 0
    for hull, _, _ in _real_hulls():
        eq = hull.equations
        got = merge_groups(eq, hull.neighbors, TOL.facet_merge)
        assert got is not None
        labels, summed = got
        want_labels, first, merged = hull_module._facet_groups(eq, TOL.facet_merge, hull.neighbors)
        want = hull_module._group_sums(eq[:, :-1], want_labels, first, merged)
        np.testing.assert_array_equal(labels, want_labels)
        assert summed.shape == want.shape
        assert np.array_equal(summed, want) and np.array_equal(np.signbit(summed), np.signbit(want))
        seen_merged += int(merged.any())
    assert seen_merged >= 3  # pieces were really merged, not only single simplices


def _synthetic(sizes: list[int], seed: int, zeros: bool) -> tuple[np.ndarray, np.ndarray]:
    """Equations of groups of ``sizes`` near-identical rows (differences ~1e-13), shuffled,
    with a neighbour table that links each group's rows in a random spanning tree and
    points elsewhere at random."""
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(len(sizes), 7)) * 10.0 ** rng.integers(-3, 3, size=(len(sizes), 1))
    if zeros:  # signed zeros must come out as numpy's do
        base[rng.random(base.shape) < 0.3] = -0.0
    rows = np.repeat(base, sizes, axis=0)
    jitter = rng.normal(size=rows.shape) * 1e-13
    jitter[rng.random(rows.shape) < 0.5] = 0.0
    rows = rows + jitter
    perm = rng.permutation(len(rows))
    rows = rows[perm]
    where = np.argsort(perm)  # row k of the unshuffled table is now at where[k]
    m = len(rows)
    nb = rng.integers(0, m, size=(m, 6))
    slot = np.zeros(m, dtype=np.int64)
    start = 0
    for s in sizes:
        members = where[start:start + s]
        for j in range(1, s):  # a random tree: each member linked to an earlier one
            a, b = members[j], members[rng.integers(j)]
            nb[a, slot[a] % 6] = b
            slot[a] += 1
        start += s
    return rows, nb.astype(np.intc)


@settings(max_examples=60, deadline=None)
@given(sizes=st.lists(st.integers(1, 40), min_size=1, max_size=30),
       seed=st.integers(0, 2**31 - 1), zeros=st.booleans())
def test_merge_groups_sum_as_reduceat_does_for_groups_of_any_size(sizes, seed, zeros):
    """Groups of 1 to 40 rows (numpy's pairwise sum: one running sum below 8 terms, eight
    above) in random order: the same labels and the same sums, signed zeros included."""
    eq, nb = _synthetic(sizes, seed, zeros)
    got = merge_groups(eq, nb, TOL.facet_merge)
    assert got is not None
    labels, first, merged = hull_module._facet_groups(eq, TOL.facet_merge, nb)
    want = hull_module._group_sums(eq[:, :-1], labels, first, merged)
    np.testing.assert_array_equal(got[0], labels)
    assert np.array_equal(got[1], want) and np.array_equal(np.signbit(got[1]), np.signbit(want))


@pytest.mark.parametrize("size", [129, 130, 137, 200, 257, 300, 513, 1100])
def test_merge_groups_sum_large_groups_as_numpys_recursive_pairwise_sum(size):
    """Beyond 128 terms numpy's pairwise sum splits the run in two (recursively): a group of
    ``size`` rows among small ones, the same sums."""
    eq, nb = _synthetic([3, size, 1, 9], size, True)
    labels, first, merged = hull_module._facet_groups(eq, TOL.facet_merge, nb)
    want = hull_module._group_sums(eq[:, :-1], labels, first, merged)
    got = merge_groups(eq, nb, TOL.facet_merge)
    np.testing.assert_array_equal(got[0], labels)
    assert np.array_equal(got[1], want) and np.array_equal(np.signbit(got[1]), np.signbit(want))


def test_merge_groups_leave_a_pair_at_the_tolerance_to_the_numpy_path():
    tol = TOL.facet_merge
    eq = np.zeros((2, 4))
    eq[1, 0] = tol  # squared distance tol ** 2, up to rounding: the order of the sum matters
    nb = np.array([[1, 1, 1], [0, 0, 0]], dtype=np.intc)
    assert merge_groups(eq, nb, tol) is None
    eq[1, 0] = 0.5 * tol  # clearly close: merged
    labels, summed = merge_groups(eq, nb, tol)
    assert labels.tolist() == [0, 0] and summed.shape == (1, 3)
    eq[1, 0] = 2.0 * tol  # clearly not
    assert merge_groups(eq, nb, tol)[0].tolist() == [0, 1]


def test_a_hull_whose_pair_sits_at_the_tolerance_is_certified_by_numpy_alike(monkeypatch):
    """When merge_groups declines, _certified_facets takes the numpy path: same result."""
    hull, p, scale = _qhull_of(builtin_example("octahedron-8-hard").extremes()[0])
    want = hull_module._certified_facets(hull, p, scale, len(p) - 1)
    monkeypatch.setattr(hull_module, "merge_groups", lambda *a: None)
    got = hull_module._certified_facets(hull, p, scale, len(p) - 1)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


def _numpy_checks(hull, p, scale, normals, labels, offsets, prod, origin):
    """The numpy path's least vertex gap, drift bound and origin facets, written out."""
    dim = p.shape[1]
    eq = hull.equations
    gap = prod[hull.simplices, labels[:, None]] - offsets[labels][:, None]
    radius = np.sqrt((p * p).sum(axis=1).max()) / scale
    raw = eq[:, :dim] - normals[labels]
    bound = np.abs(offsets[labels] / scale + eq[:, dim]) + np.sqrt((raw * raw).sum(axis=1)) * radius
    at_origin = np.zeros(len(offsets), dtype=bool)
    at_origin[labels[(hull.simplices == origin).any(axis=1)]] = True
    return gap.min(), bound.max(), at_origin


def test_vertex_checks_are_the_numpy_checks():
    with_origin = 0
    for hull, p, scale in _real_hulls():
        labels, summed = merge_groups(hull.equations, hull.neighbors, TOL.facet_merge)
        normals = summed / np.linalg.norm(summed, axis=1)[:, None]
        prod = p @ normals.T
        offsets = prod.max(axis=0)
        origin = len(p) - 1
        least, bound, at_origin, sets = vertex_checks(prod, offsets, labels, hull.simplices,
                                                      hull.equations, normals, p, scale, origin,
                                                      True)
        assert sets is None  # not asked for
        want_least, want_bound, want_origin = _numpy_checks(hull, p, scale, normals, labels,
                                                            offsets, prod, origin)
        assert least == want_least  # a minimum of the same differences: exact
        np.testing.assert_allclose(bound, want_bound, rtol=1e-9, atol=1e-18)
        np.testing.assert_array_equal(at_origin, want_origin)
        with_origin += int(at_origin.any())
        _, no_bound, _, _ = vertex_checks(prod, offsets, labels, hull.simplices,
                                          hull.equations, normals, p, scale, None, False)
        assert no_bound == 0.0
        # finished: the offsets as hull_facets leaves them, the sets of incidence_from_products
        zero, threshold = TOL.zero_offset * scale, -TOL.incidence * scale
        want_offsets = offsets.copy()
        want_offsets[want_origin] = 0.0
        want_offsets[want_offsets <= zero] = 0.0
        with use_kernel(False):
            want_sets = incidence_from_products(prod[:origin].copy(), want_offsets, scale)
        done = offsets.copy()
        *_, sets = vertex_checks(prod, done, labels, hull.simplices, hull.equations, normals, p,
                                 scale, origin, True, (0.5 * TOL.incidence, zero, threshold))
        assert sets is not None
        assert np.array_equal(done, want_offsets) and not np.signbit(done[done == 0]).any()
        cols, b = sets
        assert len(b) == origin + 1
        for i, want in enumerate(want_sets):
            np.testing.assert_array_equal(cols[b[i]:b[i + 1]], want)
    assert with_origin >= 5  # hulls with the origin as a vertex were among them


def test_vertex_checks_report_nan_as_nan():
    hull, p, scale = _qhull_of(builtin_example("octahedron-8-hard").extremes()[0])
    labels, summed = merge_groups(hull.equations, hull.neighbors, TOL.facet_merge)
    normals = summed / np.linalg.norm(summed, axis=1)[:, None]
    prod = p @ normals.T
    offsets = prod.max(axis=0)
    prod[hull.simplices[5, 2], labels[5]] = np.nan
    kept = offsets.copy()
    least, bound, _, sets = vertex_checks(prod, offsets, labels, hull.simplices, hull.equations,
                                          normals, p, scale, len(p) - 1, True,
                                          (0.5 * TOL.incidence, 0.0, -1e-9))
    assert np.isnan(least) and np.isnan(bound) and sets is None
    assert np.array_equal(offsets, kept)  # not finished: nothing changed
    eq = hull.equations.copy()
    eq[7, 1] = np.nan
    least, bound, _, _ = vertex_checks(p @ normals.T, offsets, labels, hull.simplices, eq,
                                       normals, p, scale, len(p) - 1, True)
    assert np.isnan(bound)


def test_vertex_checks_finish_only_what_passes():
    """A vertex inside its facet by more than half the tolerance, or a drift bound above it:
    no sets, offsets untouched (the caller reports the failure or checks the drift)."""
    hull, p, scale = _qhull_of(builtin_example("octahedron-8-hard").extremes()[0])
    labels, summed = merge_groups(hull.equations, hull.neighbors, TOL.facet_merge)
    normals = summed / np.linalg.norm(summed, axis=1)[:, None]
    prod = p @ normals.T
    finish = (0.5 * TOL.incidence, TOL.zero_offset * scale, -TOL.incidence * scale)
    inside = prod.copy()
    v, lab = hull.simplices[3, 0], labels[3]
    inside[v, lab] -= TOL.incidence * scale  # this vertex now lies inside its facet
    offsets = inside.max(axis=0)
    kept = offsets.copy()
    least, _, _, sets = vertex_checks(inside, offsets, labels, hull.simplices, hull.equations,
                                      normals, p, scale, len(p) - 1, True, finish)
    assert sets is None and np.array_equal(offsets, kept)
    assert -least / scale > 0.5 * TOL.incidence
    drifted = hull.equations.copy()
    drifted[:, -1] += TOL.incidence  # Qhull's offsets off by the tolerance: the bound fails
    offsets = prod.max(axis=0)
    kept = offsets.copy()
    _, bound, _, sets = vertex_checks(prod, offsets, labels, hull.simplices, drifted, normals,
                                      p, scale, len(p) - 1, True, finish)
    assert bound > 0.5 * TOL.incidence and sets is None and np.array_equal(offsets, kept)
    _, _, _, sets = vertex_checks(prod, offsets, labels, hull.simplices, drifted, normals, p,
                                  scale, len(p) - 1, False, finish)
    assert sets is not None  # without the drift check (a joggled hull) it finishes


@pytest.mark.parametrize("seed", range(5))
def test_incidence_runs_are_the_numpy_incidence_sets(seed):
    rng = np.random.default_rng(seed)
    m, h = int(rng.integers(1, 60)), int(rng.integers(1, 400))
    prod = rng.normal(size=(m, h))
    d = prod.max(axis=0)
    near = rng.random((m, h)) < 0.3  # some within, some just beyond the tolerance
    prod[near] = (d[None, :] - rng.choice([0.0, 0.5e-9, 0.99e-9, 1e-9, 1.01e-9], size=(m, h)))[near]
    before = prod.copy()
    cols, bounds = incidence_runs(prod, d, -TOL.incidence * 1.0)
    np.testing.assert_array_equal(prod, before)  # not modified
    with use_kernel(False):
        want = incidence_from_products(prod.copy(), d, 1.0)
    got = [cols[i:j] for i, j in zip(bounds[:-1], bounds[1:], strict=True)]
    assert len(got) == len(want) == m
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)
        assert a.dtype == np.int64
    with use_kernel(True):
        shared = incidence_from_products(prod.copy(), d, 1.0)
    for a, b in zip(shared, want, strict=True):
        np.testing.assert_array_equal(a, b)
        assert not a.flags.writeable


def test_incidence_runs_of_empty_products():
    cols, bounds = incidence_runs(np.zeros((0, 5)), np.zeros(5), -1.0)
    assert len(cols) == 0 and bounds == [0]
    cols, bounds = incidence_runs(np.zeros((3, 0)), np.zeros(0), -1.0)
    assert len(cols) == 0 and bounds == [0, 0, 0, 0]


def _svd_passes(p: np.ndarray) -> bool:
    sv = np.linalg.svd(p, compute_uv=False)
    return bool(len(sv) == p.shape[1] and sv[-1] > TOL.rank * sv[0])


def test_surely_spans_never_passes_what_the_svd_refuses():
    """Seeded matrices with singular value ratios from 1e-14 to 1: whenever the fast test
    says yes the SVD test passes, and it says yes for every ratio above 1e-3."""
    rng = np.random.default_rng(11)
    said_yes = 0
    for k in range(400):
        m, dim = int(rng.integers(1, 60)), int(rng.choice([2, 3, 6]))
        q1, _ = np.linalg.qr(rng.normal(size=(max(m, dim), max(m, dim))))
        q2, _ = np.linalg.qr(rng.normal(size=(dim, dim)))
        ratio = 10.0 ** rng.uniform(-14, 0)
        sv = np.geomspace(1.0, ratio, dim) * 10.0 ** rng.uniform(-3, 3)
        a = (q1[:, :dim] * sv) @ q2
        p = a[:m]
        p = p / wrench_scale(p)
        fast = surely_spans(p, TOL.rank)
        if fast:
            assert _svd_passes(p), k
            said_yes += 1
        if m >= dim and ratio > 1e-3:
            assert fast, (k, ratio)
    assert said_yes > 100
    assert not surely_spans(np.eye(3)[:2], TOL.rank)  # fewer rows than dimensions
    assert not surely_spans(np.eye(6), 1e-5)  # a tolerance too large for its margin
    assert not surely_spans(np.zeros((8, 6)), TOL.rank)


def _families(kernel: bool):
    """Families of the built-in and planar examples, and of seeded random grasps, built with
    the compiled loops on or off (each item: the family, or the error's type and message)."""
    rng = np.random.default_rng(9)
    cases = [(builtin_example(name), task, goal)
             for name in sorted(BUILTIN_EXAMPLES)
             for task in (gravity_task(), ball_task())
             for goal in ("quality", "closure")]
    cases += [(planar_example(name), planar_ball_task(dim=planar_example(name).wrench_dim),
               "any-task") for name in sorted(PLANAR_EXAMPLES)]
    for k in range(12):
        g = random_example(rng, ("mug", "box", "cylinder")[k % 3], int(rng.integers(3, 7)))
        cases.append((g, random_polytope_task(rng), ("quality", "any-task", "closure")[k % 3]))
    out = []
    with use_kernel(kernel):
        for grasp, task, goal in cases:
            try:
                out.append(Family.build(grasp, task, goal, 0.7))
            except Exception as exc:  # noqa: BLE001 - compared below, never hidden
                out.append((type(exc).__name__, str(exc)))
    return out


def _same(a, b) -> bool:
    if isinstance(a, tuple) or isinstance(b, tuple):
        return a == b
    arrays = [(a.hull.normals, b.hull.normals), (a.hull.offsets, b.hull.offsets),
              (a.epsilon, b.epsilon), (a.acceptance, b.acceptance),
              (a.task_support, b.task_support)]
    arrays += list(zip(a.hull.incidence(), b.hull.incidence(), strict=True))
    arrays += [(x, y) for u, v in zip(a.rho, b.rho, strict=True)
               for x, y in zip(u, v, strict=True)]
    return (all(np.array_equal(x, y) for x, y in arrays)
            and len(a.hull.incidence()) == len(b.hull.incidence())
            and a.example_quality == b.example_quality
            and a.guaranteed_quality == b.guaranteed_quality)


def test_families_are_the_same_with_the_loops_on_and_off():
    on, off = _families(True), _families(False)
    assert len(on) == len(off)
    for k, (a, b) in enumerate(zip(on, off, strict=True)):
        assert _same(a, b), k
    assert sum(not isinstance(f, tuple) for f in on) >= 30


def test_a_joggled_hull_is_certified_alike_on_both_paths(monkeypatch):
    real = hull_module._qhull_triangulation

    def fake(points, options):
        if "QJ" not in options:
            raise hull_module.QhullError("QH6271 qhull precision error (made up)")
        return real(points, options)

    monkeypatch.setattr(hull_module, "_qhull_triangulation", fake)
    w = builtin_example("octahedron-8-hard").extremes()[0]
    results = []
    for kernel in (True, False):
        with use_kernel(kernel), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            results.append((hull_module.hull_facets(w), [str(c.message) for c in caught]))
    (a, wa), (b, wb) = results
    assert wa == wb and len(wa) == 1 and issubclass(ExgraspWarning, Warning)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_incidence_runs_read_every_pattern_of_eight_columns():
    """Each block of eight columns holds one of the 256 patterns of incident columns (and
    a ragged last block): the gathered bytes give every pattern's places."""
    patterns = np.array([[b >> j & 1 for j in range(8)] for b in range(256)], dtype=bool)
    rng = np.random.default_rng(4)
    for h in (2048, 2045, 7, 1):
        onto = np.resize(patterns, (2 + h // 8, 8)).reshape(-1)[:h]
        rows = np.vstack([onto, rng.permutation(onto), ~onto])
        d = rng.normal(size=h)
        prod = np.where(rows, d[None, :], d[None, :] - 1.0)
        cols, bounds = incidence_runs(prod, d, -1e-9)
        for i in range(3):
            np.testing.assert_array_equal(cols[bounds[i]:bounds[i + 1]], np.flatnonzero(rows[i]))

"""The hull of the example's wrenches (section 4): half-spaces, rank, incidence, Hull."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import linprog
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

import exgrasp.core.hull as hull_module
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.hull import (
    Hull,
    component_labels,
    describe_missing,
    hull_halfspaces,
    incidence,
    incidence_from_products,
    missing_directions,
    support,
    wrench_scale,
)
from exgrasp.core.task import ball_task
from exgrasp.errors import DegenerateExampleError, ExgraspWarning
from exgrasp.mesh.examples import builtin_example
from exgrasp.tol import TOL

from ..helpers import random_example, run_cli

CUBE = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def _lp_support(normals: np.ndarray, offsets: np.ndarray, u: np.ndarray) -> float:
    """max u.x over {x : normals x <= offsets} by HiGHS: independent of Qhull."""
    res = linprog(-u, A_ub=normals, b_ub=offsets, bounds=[(None, None)] * len(u), method="highs")
    assert res.status == 0, res.message
    return -res.fun


def test_cube_has_six_unit_facets_at_distance_one() -> None:
    normals, offsets = hull_halfspaces(CUBE)
    assert normals.shape == (6, 3)
    assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    assert_allclose(offsets, 1.0, rtol=1e-12)
    axes = {tuple(np.round(n).astype(int)) for n in normals}
    assert axes == {(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)}


@pytest.mark.parametrize("dim", [2, 3, 4, 6])
def test_halfspaces_describe_exactly_the_hull(dim: int) -> None:
    """Every point inside every half-space; the LP support over the half-spaces equals the
    support of the points (with the origin) in random directions: no facet missing."""
    rng = np.random.default_rng(100 + dim)
    p = rng.normal(size=(4 * dim + 6, dim))
    normals, offsets = hull_halfspaces(p)
    assert (p @ normals.T <= offsets[None, :] + 1e-12 * wrench_scale(p)).all()
    with_origin = np.vstack([p, np.zeros(dim)])
    for u in rng.normal(size=(8, dim)):
        assert_allclose(_lp_support(normals, offsets, u), (with_origin @ u).max(), rtol=1e-9)


def test_offsets_are_exact_supports_of_the_points() -> None:
    rng = np.random.default_rng(7)
    p = rng.normal(size=(30, 4))
    normals, offsets = hull_halfspaces(p, include_origin=False)
    assert_allclose(support(p, normals), offsets, rtol=1e-12, atol=1e-15)


def test_flat_points_are_refused_naming_the_missing_direction() -> None:
    flat = np.array([[1.0, 0, 0], [0, 1, 0], [-1, -1, 0]])
    assert_allclose(np.abs(missing_directions(flat)), [[0.0, 0.0, 1.0]], atol=1e-12)
    assert missing_directions(CUBE).shape == (0, 3)
    with pytest.raises(DegenerateExampleError, match="span"):
        hull_halfspaces(flat)
    assert describe_missing(missing_directions(flat))


def test_non_finite_points_are_refused() -> None:
    bad = CUBE.copy()
    bad[0, 0] = np.nan
    with pytest.raises(DegenerateExampleError, match="not finite"):
        hull_halfspaces(bad)


def test_incidence_of_a_cube_vertex_is_its_three_faces() -> None:
    normals, offsets = hull_halfspaces(CUBE)
    rho = incidence(CUBE, normals, offsets, wrench_scale(CUBE))
    assert [len(r) for r in rho] == [3] * 8
    for vertex, facets in zip(CUBE, rho, strict=True):
        assert_allclose(normals[facets] @ vertex, 1.0, rtol=1e-12)


def test_hull_force_closure_is_the_origin_inside() -> None:
    h = Hull.of(CUBE)
    assert h.force_closure and h.n_facets == 6 and h.dim == 3
    assert len(h.zero_facets) == 0
    assert not h.points.flags.writeable and not h.normals.flags.writeable
    corner = (CUBE + 1.0) / 2.0  # the unit cube: the origin is one of its vertices
    h0 = Hull.of(corner)
    assert not h0.force_closure
    assert len(h0.zero_facets) == 3  # the coordinate planes through the origin
    assert_allclose(np.sort(h0.offsets), [0, 0, 0, 1, 1, 1], atol=1e-12)
    assert [len(r) for r in h0.incidence()] == [len(r) for r in incidence(
        h0.points, h0.normals, h0.offsets, h0.scale)]


def test_wrench_scale_is_the_largest_norm_or_one() -> None:
    assert wrench_scale([[3.0, 4.0], [1.0, 0.0]]) == pytest.approx(5.0, rel=1e-15)
    assert wrench_scale(np.zeros((2, 3))) == 1.0


def test_single_frictionless_contact_names_the_missing_directions(tmp_path, capsys):
    """``regions`` needs a family, so it refuses (``quality`` evaluates it: issue 10)."""
    doc = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
           "contacts": [{"position": [0.05, 0, 0], "normal": [1, 0, 0]}]}
    (tmp_path / "one.json").write_text(json.dumps(doc))
    code, _, err = run_cli(["regions", str(tmp_path / "one.json"), "--object", "builtin:box",
                            "--out", str(tmp_path / "o")], capsys)
    assert code == 2
    assert err == ("exgrasp: error: the example's wrenches do not span R^6: missing direction(s) "
                   "[+1*fy]; [+1*fz]; [+1*tx]; [+1*ty]; [+1*tz] (add contacts or friction that can "
                   "push or twist that way)\n")


FRICTIONLESS = ContactModel("frictionless", 0.0, 1)


def test_coplanar_frictionless_contacts_cannot_twist_out_of_plane():
    """Contacts in the plane z = 0 pushing within it (not through the centre): no fz, tx, ty."""
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    radial = np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)
    nor = np.stack([np.cos(angles + 0.3), np.sin(angles + 0.3), 0 * angles], axis=1)
    g = Grasp(0.05 * radial, nor, (FRICTIONLESS,))
    with pytest.raises(DegenerateExampleError) as info:
        Hull.of(g.extremes()[0])
    message = str(info.value)
    assert "missing direction(s)" in message
    for name in ("fz", "tx", "ty"):
        assert f"1*{name}" in message
    assert "fx" not in message and "tz" not in message and "torque_scale" not in message


def test_symmetric_grasp_merges_non_simplicial_facets():
    """The mirror-symmetric octahedron grasp: Qhull triangulates its facets; each merged facet
    is one plane, so no two facets share a normal."""
    fam = Family.build(builtin_example("octahedron-8-frictionless"), ball_task(), "quality", 0.5)
    n = fam.hull.normals
    gram = n @ n.T - np.eye(len(n))
    assert gram.max() < 1 - 1e-6
    assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    support = (fam.hull.points @ n.T).max(axis=0)
    assert_allclose(support, fam.hull.offsets, rtol=1e-12, atol=1e-15)


def test_badly_scaled_torques_get_a_hint():
    g = builtin_example("octahedron-8-hard")
    tiny = Grasp(g.positions * 1e-11, g.normals, g.models, g.center_of_mass, 1.0)
    with pytest.raises(DegenerateExampleError, match="torques are .* times the forces: set "
                                                     "torque_scale"):
        Hull.of(tiny.extremes()[0])


def test_non_finite_and_too_many_wrenches_are_refused():
    w = builtin_example("octahedron-8-hard").extremes()[0].copy()
    w[3, 4] = np.inf
    with pytest.raises(DegenerateExampleError, match="not finite"):
        Hull.of(w)
    with pytest.raises(DegenerateExampleError, match="limited to 1000"):
        Hull.of(np.random.default_rng(0).normal(size=(1001, 6)))


_REAL_QHULL = hull_module._qhull_triangulation


class _FailingHull:
    """Stands in for the Qhull call: fails when asked without joggle (or always)."""

    def __init__(self, always: bool = False, perturb: float = 0.0) -> None:
        self.always = always
        self.perturb = perturb
        self.calls: list[str] = []

    def __call__(self, points, options):  # noqa: ANN001
        self.calls.append(options)
        if self.always or "QJ" not in options:
            raise QhullError("QH6154 Qhull precision error: initial simplex is flat")
        rng = np.random.default_rng(0)
        return _REAL_QHULL(points + self.perturb * rng.normal(size=points.shape), options)


def test_qhull_failure_is_retried_with_joggle_and_certified(monkeypatch):
    w = builtin_example("octahedron-8-frictionless").extremes()[0]
    exact = Hull.of(w)
    fake = _FailingHull()
    monkeypatch.setattr(hull_module, "_qhull_triangulation", fake)
    with pytest.warns(ExgraspWarning, match=r"used Qhull with joggle \(QJ\).*certified"):
        joggled = Hull.of(w)
    assert fake.calls == ["Q0", "Qx", "QJ"]  # the fast attempt, the exact one, joggle
    # the same facets, up to the joggle's size (it only triangulates symmetric facets differently)
    a = np.column_stack([exact.normals, exact.offsets])
    b = np.column_stack([joggled.normals, joggled.offsets])
    assert len(a) == len(b)
    distance = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    assert distance.min(axis=1).max() < 1e-8 and distance.min(axis=0).max() < 1e-8


def test_uncertifiable_joggle_is_refused(monkeypatch):
    """A hull of points moved by 1e-6 does not pass through the exact wrenches: refused."""
    w = builtin_example("octahedron-8-hard").extremes()[0]
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _FailingHull(perturb=1e-6))
    with pytest.raises(DegenerateExampleError) as info:
        Hull.of(w)
    message = str(info.value)
    assert "exact Qhull: Qhull failed: QH6154" in message
    assert "with joggle (QJ): a facet vertex lies" in message
    assert "the guarantee would not hold" in message


def test_qhull_failing_twice_is_refused(monkeypatch, capsys):
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _FailingHull(always=True))
    code, _, err = run_cli(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "no certified 6-D hull" in err and "QH6154" in err


# --------------------------------------------------------------------------- issue 14, fifth pass


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 60), st.lists(st.tuples(st.integers(0, 59), st.integers(0, 59)), max_size=90))
def test_component_labels_equal_scipys_connected_components(m, edges):
    pairs = np.array([(a % m, b % m) for a, b in edges], dtype=np.int64).reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, want = connected_components(graph, directed=False)
    np.testing.assert_array_equal(component_labels(pairs, m), want)


def test_component_labels_of_a_long_chain_need_pointer_jumping():
    m = 1000
    rng = np.random.default_rng(3)
    perm = rng.permutation(m)  # one path through every node, in random order
    pairs = np.stack([perm[:-1], perm[1:]], axis=1)
    np.testing.assert_array_equal(component_labels(pairs, m), np.zeros(m, dtype=np.int64))


def _reference_examples():
    rng = np.random.default_rng(11)
    yield from (builtin_example(name) for name in ("octahedron-8-hard", "mug-5-hard", "basket-8-hard"))
    for k in range(4):
        yield random_example(rng, ["sphere", "box", "cylinder", "sphere"][k], int(rng.integers(3, 6)))


@pytest.mark.parametrize("k", range(7))
def test_cached_incidence_is_the_incidence_function_and_offsets_the_supports(k):
    g = list(_reference_examples())[k]
    h = Hull.of(g.extremes()[0])
    assert h.point_facets is not None
    cached = h.incidence()
    fresh = incidence(h.points, h.normals, h.offsets, h.scale)
    assert len(cached) == len(fresh) == len(h.points)
    for a, b in zip(cached, fresh, strict=True):
        np.testing.assert_array_equal(a, b)
        assert a.dtype == np.int64 and not a.flags.writeable
    # the offsets are the exact supports over the extremes and the origin (zero where they
    # are within the zero tolerance); the same product, so equal to a few ulps of the scale
    with_origin = np.vstack([h.points, np.zeros((1, h.dim))])
    want = support(with_origin, h.normals)
    want[want <= TOL.zero_offset * h.scale] = 0.0
    assert_allclose(h.offsets, want, rtol=0, atol=4 * np.finfo(float).eps * h.scale)
    assert np.all(h.offsets[h.zero_facets] == 0.0)


@pytest.mark.parametrize("k", range(7))
def test_drift_bound_is_never_below_the_exact_drift(k):
    """The bound used to skip the exact drift check is an upper bound of that check's value."""
    g = list(_reference_examples())[k]
    p = np.vstack([g.extremes()[0], np.zeros((1, 6))])
    scale = wrench_scale(p)
    try:
        hull = ConvexHull(p / scale, qhull_options="Q0")
    except QhullError:  # basket-8-hard: Q0 fails, the library goes on with Qx, so do we
        hull = ConvexHull(p / scale, qhull_options="Qx")
    eq = hull.equations
    labels = hull_module._merge_facets(eq, TOL.facet_merge, hull.neighbors.astype(np.int64))
    result = hull_module._certified_facets(hull, p, scale, len(p) - 1, check_drift=True)
    assert not isinstance(result, str)
    normals, _, prod, _ = result
    d = prod.max(axis=0)  # before the facets through the origin were set to 0
    bound = (np.abs(d[labels] / scale + eq[:, 6])
             + np.linalg.norm(eq[:, :6] - normals[labels], axis=1))
    exact = np.abs(support(p / scale, eq[:, :6]) + eq[:, 6])
    assert np.all(bound >= exact - 1e-15)
    assert bound.max() <= 0.5 * TOL.incidence  # so the exact check was skipped, rightly


class _DriftedHull:
    """Qhull's result with one facet's offset moved by ``shift`` (relative)."""

    def __init__(self, shift):
        self.shift = shift

    def __call__(self, points, options):  # noqa: ANN001
        hull = _REAL_QHULL(points, options)
        eq = hull.equations.copy()
        eq[0, -1] -= self.shift
        return hull._replace(equations=eq)


def test_qhull_facets_that_miss_the_points_are_refused_by_the_exact_drift_check(monkeypatch):
    """Both exact runs (Q0, Qx) drift: refused; the joggled run, certified by its vertices, is used."""
    w = builtin_example("octahedron-8-hard").extremes()[0]
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _DriftedHull(1e-6))
    with pytest.warns(ExgraspWarning, match=r"failed \(Qhull's facets miss the points by 1e-06 "
                                            r"\(relative\)\); used Qhull with joggle"):
        got = Hull.of(w)
    assert_allclose(got.offsets, support(np.vstack([w, np.zeros((1, 6))]), got.normals),
                    rtol=0, atol=4 * np.finfo(float).eps * got.scale)


def test_a_drift_within_the_tolerance_passes_and_changes_nothing(monkeypatch):
    w = builtin_example("octahedron-8-hard").extremes()[0]
    want = Hull.of(w)
    monkeypatch.setattr(hull_module, "_qhull_triangulation", _DriftedHull(0.7 * TOL.incidence))
    exact = []
    real = hull_module._drift
    monkeypatch.setattr(hull_module, "_drift", lambda *a: exact.append(real(*a)) or exact[-1])
    got = Hull.of(w)  # the bound (> half the tolerance) sends it to the exact check, which passes
    assert len(exact) == 1 and 0.5 * TOL.incidence < exact[0] <= TOL.incidence
    np.testing.assert_array_equal(got.normals, want.normals)
    np.testing.assert_array_equal(got.offsets, want.offsets)


# --------------------------------------------------------------------------- issue 14, seventh pass


def _point_sets():
    """Seeded wrench sets of the library's kinds and plain random ones, with their options."""
    for k, g in enumerate(_reference_examples()):
        p = np.vstack([g.extremes()[0], np.zeros((1, 6))])
        yield p / wrench_scale(p), ("Q0", "Qx", "QJ")[k % 3]
    rng = np.random.default_rng(21)
    for dim in (2, 3, 4, 5, 6):
        yield rng.normal(size=(40, dim)), "Qx" if dim > 4 else ""


@pytest.mark.parametrize("k", range(12))
def test_the_low_level_qhull_call_gives_convexhulls_arrays(k):
    """The same Qhull run as scipy's ConvexHull (minus its volume and area): equal arrays."""
    points, options = list(_point_sets())[k]
    got = hull_module._qhull_triangulation(points, options)
    want = ConvexHull(points, qhull_options=options)
    np.testing.assert_array_equal(got.simplices, want.simplices)
    np.testing.assert_array_equal(got.neighbors, want.neighbors)
    np.testing.assert_array_equal(got.equations, want.equations)


class _NoTriangulate:
    """A stand-in for scipy's private wrapper whose interface changed."""

    closed = 0

    def __init__(self, *args, **kwargs):  # noqa: ANN002, ANN003
        pass

    def close(self) -> None:
        _NoTriangulate.closed += 1


class _WrongShapes(_NoTriangulate):
    def triangulate(self) -> None:
        pass

    def get_simplex_facet_array(self):  # noqa: ANN201
        return np.zeros((3, 2), dtype=np.intc), np.zeros((3, 2), dtype=np.intc), np.zeros((3, 7))


def _wrapper_without(kind):  # noqa: ANN001, ANN202
    from types import SimpleNamespace

    if kind == "missing":  # no _Qhull at all
        return SimpleNamespace()
    if kind == "signature":  # takes other arguments
        return SimpleNamespace(_Qhull=lambda mode, points: None)
    return SimpleNamespace(_Qhull={"methods": _NoTriangulate, "shapes": _WrongShapes}[kind])


@pytest.mark.parametrize("kind", ["missing", "signature", "methods", "shapes"])
def test_when_scipys_private_wrapper_changes_convexhull_gives_the_same_hull(kind, monkeypatch):
    w = builtin_example("octahedron-8-hard").extremes()[0]
    want = Hull.of(w)
    monkeypatch.setattr(hull_module, "scipy_qhull", _wrapper_without(kind))
    closed = _NoTriangulate.closed
    got = Hull.of(w)
    np.testing.assert_array_equal(got.normals, want.normals)
    np.testing.assert_array_equal(got.offsets, want.offsets)
    for a, b in zip(got.incidence(), want.incidence(), strict=True):
        np.testing.assert_array_equal(a, b)
    if kind in ("methods", "shapes"):  # a wrapper that was opened is closed again
        assert _NoTriangulate.closed == closed + 1


@pytest.mark.parametrize("fallback", [False, True])
def test_qhulls_own_errors_pass_through_either_path(fallback, monkeypatch):
    if fallback:
        monkeypatch.setattr(hull_module, "scipy_qhull", _wrapper_without("missing"))
    flat = np.c_[np.random.default_rng(2).normal(size=(10, 2)), np.zeros(10)]  # all in z = 0
    with pytest.raises(QhullError, match="QH6154"):
        hull_module._qhull_triangulation(flat, "")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 13), min_size=1, max_size=40), st.integers(0, 2**32 - 1))
def test_group_sums_are_the_reduceat_over_every_row(sizes, seed):
    """Sums made only for the groups of more than one row are those of the reduceat over all
    rows sorted by label (the earlier code), bit for bit; labels numbered by first row."""
    rng = np.random.default_rng(seed)
    rows = rng.normal(size=(sum(sizes), 6)) * 10.0 ** rng.integers(-3, 4, size=(sum(sizes), 1))
    rows = np.hstack([rows, rng.normal(size=(len(rows), 1))])[:, :6]  # a strided view, as Qhull's
    groups = np.repeat(np.arange(len(sizes)), sizes)
    rng.shuffle(groups)
    _, first_at, labels = np.unique(groups, return_index=True, return_inverse=True)
    labels = np.argsort(np.argsort(first_at))[labels]  # renumbered by each group's first row
    first = np.zeros(len(rows), dtype=bool)
    first[np.sort(first_at)] = True
    merged = np.bincount(labels)[labels] > 1
    order = np.argsort(labels, kind="stable")
    want = np.add.reduceat(rows[order], np.flatnonzero(np.diff(labels[order], prepend=-1)), axis=0)
    got = hull_module._group_sums(rows, labels, first, merged)
    np.testing.assert_array_equal(got, want)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 60), st.lists(st.tuples(st.integers(0, 59), st.integers(0, 59)), max_size=90))
def test_component_roots_are_each_components_smallest_node(m, edges):
    pairs = np.array([(a % m, b % m) for a, b in edges], dtype=np.int64).reshape(-1, 2)
    labels, root = hull_module._components(pairs, m)
    smallest = np.array([np.flatnonzero(labels == labels[i])[0] for i in range(m)])
    np.testing.assert_array_equal(root, smallest == np.arange(m))


@pytest.mark.parametrize("seed", range(4))
def test_incidence_from_products_is_the_row_by_row_definition(seed):
    """Against eq. 5 written out per point, on products placed at the tolerance's edge."""
    rng = np.random.default_rng(seed)
    m, h, scale = 30, 200, 3.0
    d = rng.uniform(0, 2, size=h)
    tol = TOL.incidence * scale
    near = d + rng.choice([-2 * tol, -tol, -0.5 * tol, 0.0], size=(m, h))  # on, at and past the edge
    far = d - rng.uniform(0, 1, size=(m, h))
    prod = np.where(rng.random((m, h)) < 0.3, near, far)
    want = [np.flatnonzero(row - d >= -tol) for row in prod]
    got = incidence_from_products(prod.copy(), d, scale)
    assert len(got) == m
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)
        assert a.dtype == np.int64 and not a.flags.writeable
    assert incidence_from_products(np.zeros((0, h)), d, scale) == []
    assert all(len(r) == 0 for r in incidence_from_products(np.zeros((4, 0)), np.zeros(0), scale))


def test_a_rank_that_only_the_singular_vectors_see_is_still_refused():
    """The rank test first looks at singular values alone; a missing direction is reported
    with the vectors, as before."""
    w = builtin_example("octahedron-8-hard").extremes()[0].copy()
    w[:, 5] = 0.0  # no torque about z
    with pytest.raises(DegenerateExampleError, match=r"missing direction\(s\) \[\+1\*tz\]"):
        Hull.of(w)


@pytest.mark.parametrize("name", ["octahedron-8-hard", "mug-5-hard"])
def test_hulls_too_large_for_one_product_are_certified_in_blocks_alike(name, monkeypatch):
    """Past ``_BLOCK`` entries the product is not kept: offsets, vertex gaps and incidence are
    taken block by block, with the same facets and the same sets."""
    w = builtin_example(name).extremes()[0]
    want = Hull.of(w)
    monkeypatch.setattr(hull_module, "_BLOCK", 500)  # far below len(points) x facets
    got = Hull.of(w)
    assert got.point_facets is None and want.point_facets is not None
    np.testing.assert_array_equal(got.normals, want.normals)
    assert_allclose(got.offsets, want.offsets, rtol=0, atol=4 * np.finfo(float).eps * want.scale)
    for a, b in zip(got.incidence(), want.incidence(), strict=True):
        np.testing.assert_array_equal(a, b)

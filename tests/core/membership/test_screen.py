"""Screening facets and the cascade: they change the speed of the decisions, never a decision."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from exgrasp.core.family import Family
from exgrasp.core.membership.decide import decide_membership
from exgrasp.core.membership.kernel import use_kernel
from exgrasp.core.membership.screen import (
    SCREEN_COVER,
    SCREEN_MAX,
    TRAIN,
    ConstraintSet,
    Screen,
    cascade,
    component_major,
    greedy_cover,
    products,
    screening_facets,
)
from exgrasp.core.task import ball_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import place_object


@pytest.fixture
def numpy_path():
    """The numpy path (whose screens this checks; the compiled kernel learns none)."""
    with use_kernel(False):
        yield


def test_screens_change_speed_not_decisions(numpy_path):
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, ball_task(), "quality", 0.4)
    o = place_object(builtin_object("octahedron"), fam)
    pos, nor, _ = sample_surface(o, 4000, seed=2)
    u, groups = fam.constraints(2)
    y = fam.candidate_wrenches(2, pos, nor)
    nrm, bnd = fam.hull.normals[u], fam.acceptance[u]
    plain = decide_membership(y, nrm, bnd, groups, 0.0, screen=Screen(first=np.zeros(0, int)))
    learned = Screen()
    first = decide_membership(y[:2000], nrm, bnd, groups, 0.0, screen=learned)
    assert learned.first is not None
    second = decide_membership(y[2000:], nrm, bnd, groups, 0.0, screen=learned)
    assert np.array_equal(np.concatenate([first, second]), plain)
    # any facets at all are valid screening facets
    rng = np.random.default_rng(0)
    odd = rng.choice(len(u), size=12, replace=False)
    assert np.array_equal(decide_membership(y, nrm, bnd, groups, 0.0, screen=odd), plain)
    assert len(screening_facets(y, nrm, bnd)) > 0


def _random_constraints(rng, s=500, big_l=4, u=60, d=6):
    y = rng.normal(size=(s, big_l, d))
    normals = rng.normal(size=(u, d))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    bounds = rng.uniform(-1.0, 1.5, size=u)
    return y, normals, bounds


def test_component_major_and_products_equal_einsum():
    rng = np.random.default_rng(21)
    y, normals, _ = _random_constraints(rng, s=40, big_l=3, u=7)
    yt = component_major(y)
    assert yt.shape == (6, 3, 40) and yt.flags.c_contiguous
    np.testing.assert_array_equal(yt, np.transpose(y, (2, 1, 0)))
    np.testing.assert_allclose(products(normals, yt), np.einsum("hd,sjd->hjs", normals, y),
                               rtol=1e-12, atol=1e-12)


def test_constraint_set_orders_facets_group_by_group():
    rng = np.random.default_rng(22)
    normals = rng.normal(size=(9, 6))
    bounds = rng.normal(size=9)
    groups = [np.array([4, 0, 7]), np.array([2]), np.array([8, 1, 3, 5])]
    cs = ConstraintSet.of(normals, bounds, groups)
    np.testing.assert_array_equal(cs.starts, [0, 3, 4])
    for g, rows in enumerate(groups):
        np.testing.assert_array_equal(cs.ordered_normals[cs.block(g)], normals[rows])
        np.testing.assert_array_equal(cs.ordered_bounds[cs.block(g)], bounds[rows])
    empty = ConstraintSet.of(normals, bounds, [])
    assert empty.ordered_normals.shape == (0, 6) and len(empty.starts) == 0


def _rejected_by(y, normals, bounds, threshold, facets):
    """Brute force: candidates whose best extreme fails one of ``facets`` (exact rejects)."""
    best = np.einsum("hd,sjd->shj", normals[facets], y).max(axis=2)  # (S, k)
    return (best < bounds[facets] + threshold).any(axis=1)


@pytest.mark.parametrize("threshold", [0.0, 0.3])
def test_cascade_keeps_exactly_what_no_screening_facet_rejects(threshold):
    rng = np.random.default_rng(23)
    y, normals, bounds = _random_constraints(rng)
    order = rng.choice(len(normals), size=13, replace=False)
    alive = cascade(component_major(y), normals, bounds, threshold, order)
    expected = np.flatnonzero(~_rejected_by(y, normals, bounds, threshold, order))
    np.testing.assert_array_equal(alive, expected)
    assert 0 < len(alive) < len(y)  # the case rejects some and keeps some


def test_cascade_on_cells_rejects_a_cell_only_when_every_corner_fails():
    rng = np.random.default_rng(24)
    y, normals, bounds = _random_constraints(rng, s=300)  # 100 cells of 3 corners
    order = rng.choice(len(normals), size=9, replace=False)
    alive = cascade(component_major(y), normals, bounds, 0.0, order, corners=3)
    best = np.einsum("hd,sjd->shj", normals[order], y).max(axis=2).reshape(100, 3, -1).max(axis=1)
    expected = np.flatnonzero(~(best < bounds[order]).any(axis=1))
    np.testing.assert_array_equal(alive, expected)


def test_greedy_cover_known_cover():
    # rows 0-3 rejected by column 2, rows 4-5 by column 0, row 6 by column 1 only; row 7 by none
    rejects = np.zeros((8, 4), dtype=bool)
    rejects[0:4, 2] = True
    rejects[4:6, 0] = True
    rejects[6, 1] = True
    rejects[0, 0] = True
    np.testing.assert_array_equal(greedy_cover(rejects), [2, 0, 1])  # largest gain first
    assert len(greedy_cover(np.zeros((5, 3), dtype=bool))) == 0  # nothing to cover
    assert greedy_cover(np.zeros((0, 3), dtype=bool)).dtype == np.int64


@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(1, 80))
def test_greedy_cover_covers_what_can_be_covered(seed, t, u):
    rng = np.random.default_rng(seed)
    rejects = rng.random((t, u)) < rng.uniform(0.0, 0.2)
    chosen = greedy_cover(rejects)
    assert len(chosen) == len(np.unique(chosen)) <= SCREEN_MAX
    assert np.all((chosen >= 0) & (chosen < u))
    coverable = rejects.any(axis=1)
    covered = rejects[:, chosen].any(axis=1) if len(chosen) else np.zeros(t, dtype=bool)
    assert not (covered & ~coverable).any()
    if len(chosen) < SCREEN_MAX:  # it stopped on coverage, not on the size cap
        assert (coverable & ~covered).sum() <= (1 - SCREEN_COVER) * max(1, coverable.sum())


def test_screening_facets_each_reject_some_candidate_exactly():
    rng = np.random.default_rng(25)
    y, normals, bounds = _random_constraints(rng, s=2000, u=120)
    facets = screening_facets(y, normals, bounds, threshold=0.0, seed=3)
    assert 0 < len(facets) <= SCREEN_MAX and np.all(facets < len(normals))
    np.testing.assert_array_equal(facets, screening_facets(y, normals, bounds, 0.0, seed=3))
    # the first facet is the greedy best on the training subset: no facet rejects more there
    pick = np.random.default_rng(3).choice(len(y), size=min(len(y), TRAIN), replace=False)
    counts = [_rejected_by(y[pick], normals, bounds, 0.0, [h]).sum() for h in range(len(normals))]
    assert counts[facets[0]] == max(counts)



@pytest.mark.parametrize("name", ["octahedron-8-hard", "octahedron-12-frictionless", "mug-5-hard"])
def test_joint_constraints_hold_each_contacts_constraint_set(name):
    """JointConstraints.of: contact n's groups are the rows of its ConstraintSet (same
    normals and bounds, in the same order), padded with empty groups at the end of its
    rows up to the most groups of any contact."""
    from exgrasp.core.membership.kernel import bounds_up, low_precision
    from exgrasp.core.membership.screen import JointConstraints
    from exgrasp.core.task import gravity_task
    from exgrasp.mesh.examples import builtin_example

    fam = Family.build(builtin_example(name), gravity_task(), "quality", 0.5)
    joint = JointConstraints.of(fam.hull.normals, fam.acceptance, fam.rho)
    assert joint.normals_t.flags.c_contiguous
    assert np.array_equal(joint.normals_t, joint.normals.T)
    width = joint.starts.shape[1]
    for n in range(fam.n_contacts):
        union, groups = fam.constraints(n)
        cs = ConstraintSet.of(fam.hull.normals[union], fam.acceptance[union], groups)
        g = int(joint.groups[n])
        assert g == len(groups) and g <= width
        for k in range(g):
            rows = slice(joint.starts[n, k], joint.ends[n, k])
            assert np.array_equal(joint.normals[rows], cs.ordered_normals[cs.block(k)])
            assert np.array_equal(joint.bounds[rows], cs.ordered_bounds[cs.block(k)])
        pad = joint.starts[n, g:]
        assert np.array_equal(pad, joint.ends[n, g:])
        assert np.all(pad == (joint.ends[n, g - 1] if g else pad))
    assert joint.ends.max() == len(joint.normals) == sum(
        len(r) for per in fam.rho for r in per)
    assert np.array_equal(joint.bounds_32, bounds_up(joint.bounds, joint.normals_t))
    assert np.array_equal(joint.normals_t32, low_precision(joint.normals_t))
    with use_kernel(False):  # numpy's gathers: the same arrays, bit for bit
        plain = JointConstraints.of(fam.hull.normals, fam.acceptance, fam.rho)
    for name in ("normals", "normals_t", "normals_t32", "bounds", "bounds_32", "starts", "ends",
                 "groups"):
        a, b = getattr(joint, name), getattr(plain, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


def test_gather_rows_rounds_bounds_up_and_leaves_long_normals_to_float64():
    """gather_rows, compiled and numpy: float32 bounds never below the float64 ones (ties,
    values between floats, signed zeros, infinities), +inf for a normal longer than 1.25."""
    from exgrasp.core.membership.kernel import HAVE_NUMBA, gather_rows

    rng = np.random.default_rng(5)
    normals = rng.normal(size=(50, 6))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[7] *= 1.3  # too long for the float32 slack
    bounds = rng.normal(size=50)
    bounds[:6] = [0.0, -0.0, np.inf, -np.inf, 1.0 + 2.0**-40, np.float32(0.1)]
    rows = rng.integers(0, 50, size=300)
    rows[:8] = np.arange(8)
    outs = []
    for on in ([False, True] if HAVE_NUMBA else [False]):
        with use_kernel(on):
            outs.append(gather_rows(normals, bounds, rows))
    for o in outs:
        ordered, ordered_t, low, ob, lb = o
        assert np.array_equal(ordered, normals[rows]) and np.array_equal(ordered_t, ordered.T)
        assert np.array_equal(ob, bounds[rows])
        finite = np.isfinite(lb)
        assert np.all(lb[finite].astype(np.float64) >= ob[finite])
        assert np.all(np.isinf(lb[rows == 7]) & (lb[rows == 7] > 0))
        assert lb[4] > np.float32(1.0) and lb[5] == np.float32(0.1)
    for a, b in zip(outs[0], outs[-1], strict=True):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()

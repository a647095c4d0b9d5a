"""The membership engine: exact decisions, whatever path decides them (eqs. 30-35)."""

import numpy as np
import pytest

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.membership.blas import single_threaded_blas
from exgrasp.core.membership.decide import MembershipStats, decide_cells, decide_membership
from exgrasp.core.membership.game import game_bounds, lp_margins
from exgrasp.core.membership.kernel import use_kernel
from exgrasp.core.membership.screen import Screen, screening_facets
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import place_object
from exgrasp.regions.sample import sample_regions

from ..helpers import random_example

BAND = 1e-9  # decisions are compared with HiGHS outside this band around the threshold


def _random_games(rng, b, big_l, r, near_zero=False):
    a = rng.normal(size=(b, big_l, r)) + 0.3
    if near_zero:  # shift each game so its value sits just off zero
        a -= lp_margins(a)[:, None, None]
        a += rng.choice([-1.0, 1.0], size=b)[:, None, None] * 10 ** rng.uniform(-8, -3, size=b)[
            :, None, None]
    return a


@pytest.mark.parametrize("shape", [(300, 6, 40), (200, 4, 120), (100, 8, 30), (50, 6, 300)])
@pytest.mark.parametrize("near_zero", [False, True])
def test_game_bounds_bracket_the_lp_value(shape, near_zero):
    rng = np.random.default_rng(hash((shape, near_zero)) % 2**32)
    a = _random_games(rng, *shape, near_zero=near_zero)
    value = lp_margins(a)  # HiGHS, re-certified: a lower bound within its tolerance
    lo, up = game_bounds(a)
    assert np.all(lo <= value + 1e-9)  # tolerance: HiGHS feasibility
    assert np.all(up >= value - 1e-9)
    # every game is decided, and the same way as the LP outside a 1e-9 band
    decided = (lo >= 0) | (up < 0)
    clear = np.abs(value) > BAND
    assert decided[clear].all()
    assert np.all((lo >= 0)[clear] == (value >= 0)[clear])


def test_game_bounds_single_extreme_is_exact():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 1, 20))
    lo, up = game_bounds(a)
    np.testing.assert_allclose(lo, a[:, 0].min(axis=1), rtol=0, atol=0)
    assert np.all(up >= lo)


def _reference(fam, n, y):
    """Membership by one LP per candidate and extreme (Family.margin), and the margins."""
    m = fam.margin(n, y)
    return m >= 0, m


CASES = [
    ("octahedron-8-hard", "octahedron", "ball", 0.4),
    ("octahedron-8-hard", "bowl", "gravity", 0.8),
    ("mug-5-hard", "mug", "gravity", 0.8),
    ("octahedron-12-frictionless", "octahedron", "gravity", 0.8),
]


@pytest.mark.parametrize("example,obj,task,beta", CASES)
def test_decisions_equal_the_lp_reference(example, obj, task, beta):
    g = builtin_example(example)
    fam = Family.build(g, ball_task() if task == "ball" else gravity_task(), "quality", beta)
    o = place_object(builtin_object(obj), fam)
    pos, nor, _ = sample_surface(o, 3000, seed=5)
    for n in (0, g.n_contacts - 1):
        y = fam.candidate_wrenches(n, pos, nor)
        st = MembershipStats()
        got = fam.contains_wrenches(n, y, st)
        # the LP reference only where the fast path cannot have decided (cheap), plus a sample
        u, groups = fam.constraints(n)
        p = np.matmul(y, fam.hull.normals[u].T) - fam.acceptance[u]
        fast_reject = (p.max(axis=1) < 0).any(axis=1)
        assert not got[fast_reject].any()
        check = np.flatnonzero(~fast_reject)
        ref, margin = _reference(fam, n, y[check])
        clear = np.abs(margin) > BAND
        assert np.array_equal(got[check][clear], ref[clear])
        assert st.candidates == st.rejected_fast + st.accepted_fast + st.lp
        if g.models[n].type == "frictionless":
            assert st.lp == 0


def test_random_examples_match_lp(seed=11):
    rng = np.random.default_rng(seed)
    for obj in ("box", "cylinder"):
        g = random_example(rng, obj, 5, ContactModel("hard", 0.7, 5))
        fam = Family.build(g, gravity_task(), "any-task", 0.5)
        o = place_object(builtin_object(obj), fam)
        pos, nor, _ = sample_surface(o, 1500, seed=int(rng.integers(1 << 31)))
        pos = np.vstack([pos, g.positions])
        nor = np.vstack([nor, g.normals])
        for n in (0, 3):
            y = fam.candidate_wrenches(n, pos, nor)
            got = fam.contains_wrenches(n, y)
            u, _ = fam.constraints(n)
            p = np.matmul(y, fam.hull.normals[u].T) - fam.acceptance[u]
            check = np.flatnonzero(~(p.max(axis=1) < 0).any(axis=1))  # the rest: exact rejects
            assert not got[np.setdiff1d(np.arange(len(y)), check)].any()
            if not len(check):
                continue
            ref, margin = _reference(fam, n, y[check])
            clear = np.abs(margin) > BAND
            assert np.array_equal(got[check][clear], ref[clear])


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


def test_cells_agree_with_their_points():
    """decide_cells: accepted cells hold only members, rejected ones none."""
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, ball_task(), "quality", 0.4)
    o = place_object(builtin_object("octahedron"), fam)
    n = 0
    face = int(np.argmax(o.face_normals @ g.normals[n]))
    tri = o.vertices[o.faces[face]]
    rng = np.random.default_rng(4)
    # small random triangles around the example contact, on its face
    centre = rng.dirichlet(np.ones(3), size=300) @ tri
    corners = centre[:, None, :] + rng.normal(scale=0.004, size=(300, 3, 3))
    normal = o.face_normals[face]
    corners -= ((corners - tri[0]) @ normal)[..., None] * normal  # back onto the plane
    y = fam.candidate_wrenches(n, corners.reshape(-1, 3), np.repeat(normal[None], 900, axis=0))
    u, groups = fam.constraints(n)
    status = decide_cells(y.reshape(300, 3, *y.shape[1:]), fam.hull.normals[u],
                          fam.acceptance[u], groups, 0.0, 1e-12)
    assert (status == 1).any() and (status == -1).any()
    w = rng.dirichlet(np.ones(3), size=(300, 20))
    pts = np.einsum("ckj,cjd->ckd", w, corners).reshape(-1, 3)
    inside = fam.contains(n, pts, np.repeat(normal[None], len(pts), axis=0)).reshape(300, 20)
    assert inside[status == 1].all()
    assert not inside[status == -1].any()


def test_sampling_by_cells_equals_sample_by_sample():
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, gravity_task(), "quality", 0.8)
    o = place_object(builtin_object("octahedron"), fam)
    a = sample_regions(fam, o, 6000, 1, cells=False)
    b = sample_regions(fam, o, 6000, 1, cells=True)
    assert np.array_equal(a["members"], b["members"])
    assert a["members"].any()


def test_single_threaded_blas_is_reentrant():
    with single_threaded_blas(), single_threaded_blas():
        x = np.ones((3, 6)) @ np.ones((6, 2))
    np.testing.assert_allclose(x, 6.0, rtol=0, atol=0)

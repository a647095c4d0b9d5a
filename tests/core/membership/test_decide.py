"""Deciding membership for many candidates: exact decisions, whatever path decides them (eqs. 30-35)."""

import numpy as np
import pytest

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.membership.decide import MembershipStats, decide_cells, decide_membership
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import place_object
from exgrasp.regions.sample import sample_regions

from ...helpers import random_example

BAND = 1e-9  # decisions are compared with HiGHS outside this band around the threshold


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




# --------------------------------------------------------------------------- synthetic families


def _lp_value(y, normals, bounds, groups):
    """``min_g max_alpha min_{h in g} (Y alpha . n_h - b_h)`` of each candidate, one dense HiGHS LP
    per candidate and group (shares no code with the engine)."""
    from scipy.optimize import linprog

    s, big_l, _ = y.shape
    values = np.full(s, np.inf)
    for i in range(s):
        for g in groups:
            a = y[i] @ normals[g].T - bounds[g]  # (L, R)
            res = linprog(np.r_[np.zeros(big_l), -1.0],
                          A_ub=np.hstack([-a.T, np.ones((len(g), 1))]), b_ub=np.zeros(len(g)),
                          A_eq=np.r_[np.ones(big_l), 0.0][None], b_eq=[1.0],
                          bounds=[(0, None)] * big_l + [(None, None)], method="highs")
            assert res.status == 0, res.message
            values[i] = min(values[i], -res.fun)
    return values


def _synthetic(seed, s, big_l, u=40, per_group=12, n_groups=3, bound=-0.8):
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(u, 6))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    y = 0.3 * rng.normal(size=(s, 1, 6)) + rng.normal(size=(s, big_l, 6))
    groups = [rng.choice(u, size=per_group, replace=False) for _ in range(n_groups)]
    for h in np.setdiff1d(np.arange(u), np.concatenate(groups)):  # normals: the groups' union
        g = int(rng.integers(n_groups))
        groups[g] = np.append(groups[g], h)
    return y, normals, np.full(u, bound), [np.sort(g) for g in groups]


@pytest.mark.parametrize(("seed", "big_l", "threshold"), [(0, 6, 0.0), (1, 4, 0.05), (2, 8, 0.0)])
def test_decide_membership_equals_a_dense_lp_on_random_families(seed, big_l, threshold):
    y, normals, bounds, groups = _synthetic(seed, 120, big_l)
    st = MembershipStats()
    got = decide_membership(y, normals, bounds, groups, threshold, st)
    value = _lp_value(y, normals, bounds, groups)
    clear = np.abs(value - threshold) > BAND
    np.testing.assert_array_equal(got[clear], (value >= threshold)[clear])
    assert st.candidates == 120 == st.rejected_fast + st.accepted_fast + st.lp
    assert st.lp > 0 and got.any() and not got.all()  # the case exercises the games


def test_frictionless_decisions_are_exact_without_an_lp():
    """L = 1 (eq. 35): a member meets every facet of every group; no LP is needed."""
    y, normals, bounds, groups = _synthetic(3, 2000, 1, bound=-1.2)
    st = MembershipStats()
    got = decide_membership(y, normals, bounds, groups, 0.0, st)
    rows = np.concatenate(groups)
    expected = (y[:, 0] @ normals[rows].T - bounds[rows] >= 0).all(axis=1)
    np.testing.assert_array_equal(got, expected)
    assert st.lp == 0 and got.any() and not got.all()


def test_large_batches_with_a_learned_screen_decide_as_small_ones():
    """Batches big enough to learn screens and guesses decide as the one-by-one LP does."""
    y, normals, bounds, groups = _synthetic(4, 3000, 6, u=80, per_group=30)
    big = decide_membership(y, normals, bounds, groups, 0.0)
    small = np.concatenate([decide_membership(y[i : i + 50], normals, bounds, groups, 0.0)
                            for i in range(0, 3000, 50)])
    np.testing.assert_array_equal(big, small)
    check = np.random.default_rng(5).choice(3000, size=60, replace=False)
    value = _lp_value(y[check], normals, bounds, groups)
    clear = np.abs(value) > BAND
    np.testing.assert_array_equal(big[check][clear], (value >= 0)[clear])


def test_no_groups_accepts_everything_and_no_candidates_decide_nothing():
    y, normals, bounds, groups = _synthetic(6, 10, 3)
    st = MembershipStats()
    assert decide_membership(y, normals, bounds, [], 0.0, st).all()
    assert st.candidates == st.accepted_fast == 10
    out = decide_membership(np.zeros((0, 3, 6)), normals, bounds, groups, 0.0)
    assert out.shape == (0,) and out.dtype == bool


def test_membership_stats_add():
    a = MembershipStats(candidates=5, rejected_fast=1, accepted_fast=2, lp=2, lp_accepted=1,
                        highs=1, by_cells=3)
    b = MembershipStats(candidates=1, lp=1)
    a.add(b)
    assert a == MembershipStats(candidates=6, rejected_fast=1, accepted_fast=2, lp=3,
                                lp_accepted=1, highs=1, by_cells=3)


def test_a_row_in_no_group_is_refused_not_used_to_screen():
    """decide_membership's precondition, checked: screening may reject a candidate by
    any row of ``normals``, so a row that bounds no group would reject members."""
    from exgrasp.errors import InputError

    rng = np.random.default_rng(1)
    normals, bounds = rng.normal(size=(6, 6)), np.zeros(6)
    y = rng.normal(size=(10, 3, 6))
    with pytest.raises(InputError, match=r"groups: rows \[5\] of normals are in no group"):
        decide_membership(y, normals, bounds, [np.array([0, 1, 2]), np.array([3, 4])], 0.0)
    with pytest.raises(InputError, match="groups: row indices"):
        decide_membership(y, normals, bounds, [np.array([0, 1, 2, 3, 4, 9])], 0.0)


@pytest.mark.parametrize("kernel", [True, False])
def test_a_screen_reused_with_other_bounds_gives_the_fresh_answer(kernel):
    """What a Screen learns (the kernel's kept facet mixtures, its last certifying alphas)
    holds for the bounds it was learnt with; deciding again with another threshold must give
    what a fresh Screen gives (a cut learnt with higher bounds would reject members)."""
    from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
    from exgrasp.core.membership.screen import Screen

    if kernel and not HAVE_NUMBA:
        pytest.skip("numba (the fast extra) is not installed: the kernel path cannot run")
    rng = np.random.default_rng(3)
    sizes = [30, 50, 20]
    normals = rng.normal(size=(sum(sizes), 6))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    bounds = rng.uniform(-2.0, -0.5, size=sum(sizes))
    groups = [np.arange(0, 30), np.arange(30, 80), np.arange(80, 100)]
    y = rng.normal(size=(3000, 6, 6))
    with use_kernel(kernel):
        screen = Screen()
        high = decide_membership(y, normals, bounds, groups, 0.4, screen=screen)
        again = decide_membership(y, normals, bounds, groups, 0.0, screen=screen)
        fresh = decide_membership(y, normals, bounds, groups, 0.0, screen=Screen())
    assert high.sum() < fresh.sum()  # the raised bounds did reject members of the lower ones
    assert np.array_equal(again, fresh)


GROW_CASES = [(seed, obj) for seed in range(5) for obj in ("bowl", "sphere", "mug")]


def _components(adj, every):
    """Labels of the member components of ``every`` over ``adj`` (-1 outside)."""
    from scipy.sparse.csgraph import connected_components

    labels = np.full(len(every), -1)
    _, labels[every] = connected_components(adj[every][:, every], directed=False)
    return labels


def _want(labels, start):
    return (labels == labels[start]) & (labels >= 0)


@pytest.mark.parametrize("seed,obj", GROW_CASES)
def test_grown_components_equal_the_components_of_every_decision(seed, obj):
    """grow_all_prepared (the kernel's breadth-first growth of every contact in one call:
    only members and their neighbours decided) gives, per contact, the connected component
    holding its seed of the global answer (decide_membership on every vertex), over the
    mesh's vertex graph; a seed outside, or none (-1), gives an empty component. Each
    contact grown alone gives the same."""
    from exgrasp.core.membership.decide import grow_all_prepared
    from exgrasp.core.membership.kernel import HAVE_NUMBA
    from exgrasp.core.membership.screen import JointConstraints, component_major
    from exgrasp.regions.grow import mesh_adjacency

    if not HAVE_NUMBA:
        pytest.skip("numba (the fast extra) is not installed: growth runs on the kernel only")
    rng = np.random.default_rng(seed)
    fam = Family.build(random_example(rng, obj, 4, force_closure=True), ball_task(), "quality",
                       float(rng.uniform(0.02, 0.4)))
    o = place_object(builtin_object(obj), fam)
    adj = mesh_adjacency(o.faces, len(o.vertices))
    pos, nor = o.vertices, o.vertex_normals
    y = fam.candidate_wrenches(0, pos, nor)  # one model: the contacts share the candidates
    assert len(set(fam.example.models)) == 1
    yt = component_major(y)
    joint = JointConstraints.of(fam.hull.normals, fam.acceptance, fam.rho)
    grown = 0
    for round_ in range(2):
        seeds, want = [], []
        for n in range(fam.n_contacts):
            union, groups = fam.constraints(n)
            every = decide_membership(y, fam.hull.normals[union], fam.acceptance[union], groups,
                                      0.0)
            pick = every if (round_ + n) % 2 == 0 and every.any() else ~every
            if not pick.any() or (round_ == 1 and n == 0):
                seeds.append(-1)
                want.append(np.zeros(len(pos), dtype=bool))
                continue
            start = int(rng.choice(np.flatnonzero(pick)))
            seeds.append(start)
            want.append(_want(_components(adj, every), start) if every[start]
                        else np.zeros(len(pos), dtype=bool))
        stats = MembershipStats()
        comps, decided = grow_all_prepared(yt, joint, 0.0, stats, adj.indptr, adj.indices,
                                           np.array(seeds))
        assert np.array_equal(comps, np.array(want))
        assert decided.sum() == stats.candidates <= fam.n_contacts * len(pos)
        assert stats.accepted_fast + stats.lp_accepted >= comps.sum()
        assert all(decided[n] == 0 for n in range(fam.n_contacts) if seeds[n] < 0)
        grown += int(comps.any(axis=1).sum())
        for n in range(fam.n_contacts):  # alone: the same component
            alone = JointConstraints.of(fam.hull.normals, fam.acceptance, [fam.rho[n]])
            one, _ = grow_all_prepared(yt, alone, 0.0, MembershipStats(), adj.indptr,
                                       adj.indices, np.array([seeds[n]]))
            assert np.array_equal(one[0], comps[n])
    assert grown > 0  # some contact had members to grow from


def _synthetic_contact(rng, sizes, bound=(-0.5, -0.2)):
    normals = rng.normal(size=(sum(sizes), 6))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    bounds = rng.uniform(*bound, size=sum(sizes))
    ends = np.cumsum(sizes)
    return normals, bounds, [np.arange(e - k, e) for k, e in zip(sizes, ends, strict=True)]


@pytest.mark.parametrize("seed", range(4))
def test_grown_components_on_scattered_members_and_known_decisions(seed):
    """Random wrenches per vertex of the sphere (members scattered in many components, many
    games), three contacts with 3, 1 and 2 groups of random facets grown in one call: every
    seed's grown component is its component of the global answer, also when part of the
    decisions is passed in as known (those are not decided again), and when the kernel
    plays no pivot (its open games go to the numpy path, and growth goes on from them).
    On 1, 2 or 3 threads (contacts side by side) the components, counts and stats are the
    same."""
    from exgrasp.core.membership.decide import grow_all_prepared
    from exgrasp.core.membership.kernel import HAVE_NUMBA
    from exgrasp.core.membership.screen import JointConstraints, component_major
    from exgrasp.core.membership.threads import use_threads
    from exgrasp.regions.grow import mesh_adjacency

    if not HAVE_NUMBA:
        pytest.skip("numba (the fast extra) is not installed: growth runs on the kernel only")
    rng = np.random.default_rng(100 + seed)
    o = builtin_object("sphere")
    adj = mesh_adjacency(o.faces, len(o.vertices))
    contacts = [_synthetic_contact(rng, sizes) for sizes in ([30, 50, 20], [40], [25, 35])]
    # one array of facets, each contact's groups indexing it (as a family's rho does)
    offsets = np.cumsum([0] + [len(c[0]) for c in contacts])
    normals = np.vstack([c[0] for c in contacts])
    bounds = np.concatenate([c[1] for c in contacts])
    rho = [[g + off for g in c[2]] for c, off in zip(contacts, offsets[:-1], strict=True)]
    joint = JointConstraints.of(normals, bounds, rho)
    y = rng.normal(size=(len(o.vertices), 6, 6))
    yt = component_major(y)
    every = [decide_membership(y, *c, 0.0) for c in contacts]
    labels = [_components(adj, e) for e in every]
    assert all(0.2 < e.mean() < 0.8 and lab.max() > 5 for e, lab in zip(every, labels, strict=True))
    known = [np.where(rng.random(len(e)) < 0.3, e.astype(np.int8), np.int8(-1)) for e in every]
    played = 0
    for _ in range(3):
        seeds = np.array([int(rng.choice(np.flatnonzero(e))) for e in every])
        want = np.array([_want(lab, s) for lab, s in zip(labels, seeds, strict=True)])
        for kn, pivots in ((None, None), (known, None), (None, 0), (known, 0)):
            runs = []
            for threads in (1, 2, 3):  # contacts side by side: the same answer and counts
                stats = MembershipStats()
                with use_threads(threads):
                    comps, decided = grow_all_prepared(yt, joint, 0.0, stats, adj.indptr,
                                                       adj.indices, seeds, known=kn,
                                                       max_pivots=pivots)
                runs.append((comps, decided, vars(stats)))
            assert all(np.array_equal(r[0], comps) and np.array_equal(r[1], decided)
                       and r[2] == vars(stats) for r in runs)
            assert np.array_equal(comps, want)
            assert decided.sum() == stats.candidates
            played += stats.lp if pivots == 0 else 0
            if kn is not None:
                for n in range(3):
                    reached = want[n] | np.isin(np.arange(len(y)), adj[want[n]].indices)
                    assert decided[n] <= int((reached & (kn[n] == -1)).sum())
    assert played > 0


def test_grown_component_of_a_contact_without_facets_is_the_seeds_mesh_component():
    """A contact with no facets (every candidate a member, as decide_prepared says), grown
    beside one with facets (its groups pad the other's), grows over the whole connected
    mesh; two separate spheres keep the seed's one."""
    from exgrasp.core.membership.decide import grow_all_prepared
    from exgrasp.core.membership.kernel import HAVE_NUMBA
    from exgrasp.core.membership.screen import JointConstraints, component_major
    from exgrasp.regions.grow import mesh_adjacency

    if not HAVE_NUMBA:
        pytest.skip("numba (the fast extra) is not installed: growth runs on the kernel only")
    o = builtin_object("sphere")
    v = len(o.vertices)
    faces = np.vstack([o.faces, o.faces + v])  # two copies: two components
    adj = mesh_adjacency(faces, 2 * v)
    rng = np.random.default_rng(0)
    y = rng.normal(size=(2 * v, 6, 6))
    normals, bounds, groups = _synthetic_contact(rng, [20, 30])
    for rho in ([[]], [groups, []], [[], groups]):
        joint = JointConstraints.of(normals, bounds, rho)
        empty = [n for n, r in enumerate(rho) if not r]
        stats = MembershipStats()
        comps, decided = grow_all_prepared(component_major(y), joint, 0.0, stats, adj.indptr,
                                           adj.indices, np.full(len(rho), v + 3))
        for n in empty:
            assert np.array_equal(comps[n], np.arange(2 * v) >= v)
            assert decided[n] == v
        if len(rho) == 1:
            assert stats.accepted_fast == v

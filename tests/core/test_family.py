"""The family construction and its guarantee (Proposition 2, Lemma 1, eqs. 14-18, 27-28)."""


import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family, epsilon_from_support, epsilon_quality
from exgrasp.core.grasp import Grasp
from exgrasp.core.hull import Hull
from exgrasp.core.quality import quality_from_hull, quality_from_support, quality_lp
from exgrasp.core.task import ball_task, gravity_task, polytope_task, rotation_task
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import compute_regions
from exgrasp.regions.draw import RegionPoints, draw_grasps
from exgrasp.tol import TOL

from ..helpers import independent_quality, random_example, random_model, task_named

RTOL = 1e-6  # the guarantee's relative tolerance in these tests (issue: 1e-6)


def _candidates(obj_name, example, count, seed):
    """Surface samples plus the example's own contacts (so no region is empty)."""
    obj = builtin_object(obj_name)
    pos, nor, _ = sample_surface(obj, count, seed=seed)
    return np.vstack([pos, example.positions]), np.vstack([nor, example.normals])


def _regions(family, pos, nor):
    out = []
    for n in range(family.n_contacts):
        m = family.contains(n, pos, nor)
        out.append(RegionPoints(pos[m], nor[m]))
    return out


GUARANTEE_CASES = [
    # (seed, object, N, task)
    (s, ["sphere", "box", "cylinder", "mug", "octahedron"][s % 5], 4 + (s * 5) % 9,
     ["ball", "gravity", "rotation", "polytope"][s % 4])
    for s in range(24)
]


@pytest.mark.parametrize("seed,obj,n,task_name", GUARANTEE_CASES)
def test_guarantee_every_drawn_grasp_meets_beta_q(seed, obj, n, task_name):
    """Proposition 2 / eq. 17, checked by the LP form of Definition 5."""
    rng = np.random.default_rng(seed)
    mu_choice = [0.0, 0.3, 0.5, 1.0][seed % 4]
    kind = "soft" if seed % 6 == 5 else ("frictionless" if mu_choice == 0.0 else "hard")
    if kind == "frictionless":  # 7 frictionless contacts at least for force-closure
        n, obj = max(n, 9), {"sphere": "box", "cylinder": "octahedron"}.get(obj, obj)
    model = ContactModel(kind, mu_choice, [4, 6, 8][seed % 3], torsion=0.005)
    # force-closure examples: their contacts are strictly inside their regions
    # (d_h > 0); non-force-closure ones are covered by the partial-closure tests
    example = random_example(rng, obj, n, model, force_closure=True)
    task = task_named(task_name, rng)
    beta = float(rng.uniform(0.05, 1.0))
    goal = "quality" if seed % 3 else "any-task"
    fam = Family.build(example, task, goal, beta)
    pos, nor = _candidates(obj, example, 3000, seed)
    regions = _regions(fam, pos, nor)
    assert all(len(r.positions) for r in regions), "example contacts must be in their regions"
    bound = fam.guaranteed_quality
    assert_allclose(bound, beta * fam.example_quality, rtol=1e-9)
    for g in draw_grasps(example, regions, 25, seed=seed):
        q = independent_quality(g, task)
        assert q >= bound * (1 - RTOL), (q, bound)


@pytest.mark.parametrize("seed", range(6))
def test_closure_family_contains_only_force_closure_grasps(seed):
    rng = np.random.default_rng(100 + seed)
    obj = ["sphere", "box", "cylinder"][seed % 3]
    example = random_example(rng, obj, 6, ContactModel("hard", 0.5, 6))
    if not Hull.of(example.extremes()[0]).force_closure:
        example = builtin_example("octahedron-8-hard")
        obj = "octahedron"
    fam = Family.build(example, ball_task(), "closure")
    assert np.all(fam.epsilon > 0)
    pos, nor = _candidates(obj, example, 3000, seed)
    regions = _regions(fam, pos, nor)
    for g in draw_grasps(example, regions, 30, seed=seed):
        w, _, _ = g.extremes()
        assert Hull.of(w).force_closure
        # force-closure by an LP too: every signed unit direction has a finite gauge
        dirs = np.vstack([np.eye(6), -np.eye(6)])
        assert quality_lp(w, dirs) > 0


def test_partial_closure_family_supports_the_object():
    """Fig. 14: 12 frictionless contacts, not force-closure; the gravity task (Lemma 1)."""
    example = builtin_example("octahedron-12-frictionless")
    task = gravity_task()
    fam = Family.build(example, task, "quality", 0.8)
    assert not fam.hull.force_closure and len(fam.hull.zero_facets) > 0
    assert np.all(fam.epsilon[fam.hull.zero_facets] == 0)  # eq. 23
    regions = compute_regions(fam, builtin_object("octahedron"), samples=20000, seed=0)
    assert not regions.empty
    pts = [RegionPoints(*regions.points(n)) for n in range(fam.n_contacts)]
    for g in draw_grasps(example, pts, 40, seed=3):
        w, _, _ = g.extremes()
        q = quality_lp(w, task.points)
        assert q >= fam.guaranteed_quality * (1 - RTOL) and q > 0
        assert not Hull.of(w).force_closure


def test_partial_closure_refuses_a_task_it_cannot_do():
    example = builtin_example("octahedron-12-frictionless")
    with pytest.raises(DegenerateExampleError, match="cannot perform the task"):
        Family.build(example, ball_task(), "quality", 0.8)
    down = polytope_task([[0, 0, -1, 0, 0, 0]])
    with pytest.raises(DegenerateExampleError, match="eq. 28"):
        Family.build(example, down, "quality", 0.8)


def test_epsilon_formulas():
    example = builtin_example("octahedron-8-hard")
    task = gravity_task()
    q = Family.build(example, task, "quality", 0.7)
    sigma = task.support(q.hull.normals)
    assert_allclose(q.epsilon, 0.7 * q.example_quality * np.maximum(sigma, 0), rtol=1e-12,
                    atol=1e-15)  # eq. 16
    a = Family.build(example, task, "any-task", 0.7)
    assert_allclose(a.epsilon, 0.7 * a.hull.offsets, rtol=1e-15)  # eq. 18
    assert np.all(q.epsilon <= a.epsilon + 1e-15)  # eq. 16 <= eq. 18
    c = Family.build(example, task, "closure")
    assert np.all(c.epsilon > 0) and np.all(c.epsilon <= c.hull.offsets)  # eq. 14


@pytest.mark.parametrize("name,obj", [("octahedron-8-hard", "octahedron"),
                                      ("mug-5-hard", "mug"), ("basket-8-hard", "basket"),
                                      ("octahedron-8-frictionless", "octahedron")])
@pytest.mark.parametrize("goal", ["quality", "any-task"])
def test_example_contacts_lie_in_their_own_regions(name, obj, goal):
    example = builtin_example(name)
    task = gravity_task()
    for beta in (0.3, 0.8, 0.999):
        fam = Family.build(example, task, goal, beta)
        for n in range(example.n_contacts):
            assert fam.contains(n, example.positions[n : n + 1], example.normals[n : n + 1])[0]
    # beta = 1 puts the example contacts exactly on their regions' boundaries
    fam = Family.build(example, task, "any-task", 1.0)
    y = fam.candidate_wrenches(0, example.positions[:1], example.normals[:1])
    union, groups = fam.constraints(0)
    gap = y @ fam.hull.normals[union].T - fam.epsilon[union]
    assert_allclose(max(gap[0][:, c].min(axis=1).max() for c in groups), 0.0, atol=1e-12)


def test_regions_grow_as_beta_falls():
    example = builtin_example("octahedron-8-hard")
    obj = builtin_object("octahedron")
    pos, nor, _ = sample_surface(obj, 6000, seed=2)
    previous = None
    for beta in (0.9, 0.6, 0.4, 0.2):
        fam = Family.build(example, ball_task(), "quality", beta)
        members = np.array([fam.contains(n, pos, nor) for n in range(8)])
        if previous is not None:
            assert np.all(members[previous])  # nested: W(beta) within W(beta') for beta' < beta
            assert members.sum() > previous.sum()
        previous = members


def _lp_margin(a):
    """max_alpha min_h (alpha A)_h by a fresh HiGHS LP (independent of membership.py)."""
    from scipy.optimize import linprog

    big_l, r = a.shape
    c = np.zeros(big_l + 1)
    c[-1] = -1.0
    a_ub = np.hstack([-a.T, np.ones((r, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(r), A_eq=[[1.0] * big_l + [0.0]], b_eq=[1.0],
                  bounds=[(0, None)] * big_l + [(None, None)], method="highs")
    assert res.status == 0
    return -res.fun


@pytest.mark.parametrize("seed", range(3))
def test_fast_decisions_equal_the_lp(seed):
    """Brute force: an LP per candidate and extreme (eqs. 30-34) agrees with the fast path."""
    rng = np.random.default_rng(seed)
    example = random_example(rng, "sphere", 6, ContactModel("hard", 0.5, 6), force_closure=True)
    fam = Family.build(example, gravity_task(), "quality", 0.5)
    pos, nor, _ = sample_surface(builtin_object("sphere"), 4000, seed=seed)
    for n in range(2):
        y = fam.candidate_wrenches(n, pos, nor)
        fast = fam.contains_wrenches(n, y)
        pick = np.concatenate([np.flatnonzero(fast)[:40], rng.choice(len(pos), 40, replace=False)])
        union, groups = fam.constraints(n)
        p = y[pick] @ fam.hull.normals[union].T - fam.acceptance[union]
        margin = np.array([min(_lp_margin(p[i][:, cols]) for cols in groups)
                           for i in range(len(pick))])
        clear = np.abs(margin) > 1e-9 * fam.hull.scale
        assert clear.sum() > 60
        assert np.array_equal(fast[pick][clear], margin[clear] >= 0)
        assert np.all(margin[fast[pick]] >= -1e-12)  # every accept is certified


def _rot(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_translation_invariance():
    example = builtin_example("mug-5-hard")
    obj = builtin_object("mug")
    off = np.array([0.3, -1.2, 2.0])
    pos, nor, _ = sample_surface(obj, 4000, seed=5)
    fam = Family.build(example, gravity_task(), "quality", 0.8)
    fam2 = Family.build(example.translated(off), gravity_task(), "quality", 0.8)
    assert_allclose(fam2.example_quality, fam.example_quality, rtol=1e-9)
    for n in range(example.n_contacts):
        a = fam.contains(n, pos, nor)
        b = fam2.contains(n, pos + off, nor)
        differ = np.flatnonzero(a != b)
        if len(differ):  # only candidates on the boundary may flip under rounding
            y = fam.candidate_wrenches(n, pos[differ], nor[differ])
            assert np.all(np.abs(fam.margin(n, y)) < 1e-9)


def test_uniform_scaling_with_torque_scale_leaves_everything_unchanged():
    example = builtin_example("octahedron-8-hard")
    obj = builtin_object("octahedron")
    pos, nor, _ = sample_surface(obj, 4000, seed=6)
    k = 1000.0
    big = Grasp(example.positions * k, example.normals, example.models,
                example.center_of_mass * k, example.torque_scale * k)
    fam = Family.build(example, ball_task(), "quality", 0.5)
    fam2 = Family.build(big, ball_task(), "quality", 0.5)
    assert_allclose(fam2.example_quality, fam.example_quality, rtol=1e-9)
    for n in range(8):
        a = fam.contains(n, pos, nor)
        b = fam2.contains(n, pos * k, nor)
        assert np.sum(a != b) <= 1 and a.sum() > 0


def test_rotation_invariance_frictionless_exact():
    example = builtin_example("octahedron-8-frictionless")
    r = _rot(7)
    rotated = Grasp(example.positions @ r.T, example.normals @ r.T, example.models)
    for task in (ball_task(), gravity_task()):
        t2 = task if task.kind == "ball" else polytope_task(
            np.hstack([task.points[:, :3] @ r.T, task.points[:, 3:] @ r.T]))
        q1 = Family.build(example, task, "any-task", 0.5).example_quality
        q2 = Family.build(rotated, t2, "any-task", 0.5).example_quality
        assert_allclose(q2, q1, rtol=1e-9)


def test_rotation_invariance_with_friction_basis_rotated_along():
    """With friction the pyramid's orientation follows the fixed tangent rule, so we
    rotate the example's wrench extremes themselves (force and torque blocks by R):
    wrench space is rotated by the orthogonal block-diag(R, R), Q must not change."""
    example = builtin_example("mug-5-hard")
    r = _rot(8)
    w, _, _ = example.extremes()
    w_rot = np.hstack([w[:, :3] @ r.T, w[:, 3:] @ r.T])
    task = gravity_task()
    t_rot = polytope_task(np.hstack([task.points[:, :3] @ r.T, task.points[:, 3:] @ r.T]))
    from exgrasp.core.quality import quality

    assert_allclose(quality(w_rot, t_rot), quality(w, task), rtol=1e-9)
    assert_allclose(quality(w_rot, ball_task()), quality(w, ball_task()), rtol=1e-9)


def test_bad_goal_beta_and_closure_margin():
    example = builtin_example("octahedron-8-hard")
    for margin in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(InputError, match="epsilon"):
            Family.build(example, ball_task(), "closure", closure_margin=margin)
    with pytest.raises(InputError, match="goal"):
        Family.build(example, ball_task(), "best", 0.5)
    for beta in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="beta"):
            Family.build(example, ball_task(), "quality", beta)


def test_random_model_helper_covers_all_types():
    rng = np.random.default_rng(0)
    kinds = {random_model(rng).type for _ in range(40)}
    assert kinds == {"frictionless", "hard", "soft"}


def test_rotation_task_family_beta_above_one():
    """Fig. 11's 115%: beta > 1 is allowed when the example is strong where the task is not."""
    example = builtin_example("mug-5-hard")
    fam = Family.build(example, rotation_task(), "quality", 1.15)
    assert_allclose(fam.guaranteed_quality, 1.15 * fam.example_quality, rtol=1e-12)


HARD = ContactModel("hard", 0.5, 6)


def test_coplanar_hard_contacts_are_fine():
    """Four hard contacts in one plane: friction gives every direction; the family is right."""
    pos = np.array([[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0], [0, -0.05, 0]])
    g = Grasp(pos, pos / 0.05, (ContactModel("hard", 0.8, 6),))
    fam = Family.build(g, gravity_task(), "quality", 0.5)
    assert_allclose(fam.example_quality, quality_lp(fam.hull.points, fam.task.points), rtol=1e-7)


def test_duplicate_contacts_change_nothing():
    g = builtin_example("octahedron-8-hard")
    twice = Grasp(np.vstack([g.positions, g.positions]), np.vstack([g.normals, g.normals]), (HARD,))
    a = Family.build(g, gravity_task(), "quality", 0.8)
    b = Family.build(twice, gravity_task(), "quality", 0.8)
    assert_allclose(b.example_quality, a.example_quality, rtol=1e-9)
    assert b.hull.n_facets == a.hull.n_facets
    pos = g.positions + 1e-3 * np.random.default_rng(0).normal(size=g.positions.shape)
    for n in range(8):  # the two copies of a contact have the same region
        assert np.array_equal(b.contains(n, pos, g.normals), b.contains(n + 8, pos, g.normals))


def test_identical_normals_are_refused_with_a_reason():
    """Every finger pushing down (normals +z): no force-closure, and gravity (pushing up) is
    impossible: refused by eq. 28, naming the facets."""
    g = builtin_example("octahedron-8-hard")
    same = Grasp(g.positions, np.tile([0.0, 0.0, 1.0], (8, 1)), (HARD,))
    with pytest.raises(DegenerateExampleError, match=r"cannot perform the task \(eq\. 28\)"):
        Family.build(same, gravity_task(), "quality", 0.8)


@pytest.mark.parametrize("factor", [1e-6, 1e-3, 1e3, 1e6])
def test_units_with_torque_scale_give_the_same_family(factor):
    g = builtin_example("mug-5-hard")
    scaled = Grasp(g.positions * factor, g.normals, g.models, g.center_of_mass * factor,
                   g.torque_scale * factor)
    a = Family.build(g, gravity_task(), "quality", 0.8)
    b = Family.build(scaled, gravity_task(), "quality", 0.8)
    assert_allclose(b.example_quality, a.example_quality, rtol=1e-9)


def test_mm_without_torque_scale_is_still_right():
    """Lengths in mm, torque_scale 1: torques dominate, the family differs, the guarantee holds."""
    g = builtin_example("octahedron-8-hard")
    mm = Grasp(g.positions * 1000, g.normals, g.models, g.center_of_mass * 1000, 1.0)
    fam = Family.build(mm, gravity_task(), "quality", 0.8)
    assert_allclose(fam.example_quality, quality_lp(fam.hull.points, fam.task.points), rtol=1e-7)


@pytest.mark.parametrize("task_name", ["gravity", "ball", "rotation"])
@pytest.mark.parametrize("goal", ["quality", "any-task", "closure"])
def test_the_support_computed_once_gives_the_numbers_of_the_task_itself(task_name, goal):
    """build() takes sigma_T(n_h) once; the public functions that recompute it agree exactly."""
    task = {"gravity": gravity_task(), "ball": ball_task(1.0), "rotation": rotation_task()}[task_name]
    fam = Family.build(builtin_example("octahedron-8-hard"), task, goal, 0.8)
    sigma = task.support(fam.hull.normals)
    np.testing.assert_array_equal(fam.task_support, sigma)
    assert not fam.task_support.flags.writeable
    assert fam.example_quality == quality_from_hull(fam.hull.normals, fam.hull.offsets, task)
    if goal == "quality":
        np.testing.assert_array_equal(
            fam.epsilon, epsilon_quality(fam.hull.normals, task, 0.8, fam.example_quality))
        assert fam.guaranteed_quality == quality_from_hull(fam.hull.normals, fam.epsilon, task)
    # a family built without the support (None) computes the same one
    again = Family(fam.example, task, goal, fam.beta, fam.hull, fam.epsilon, fam.rho,
                   fam.example_quality, fam.guaranteed_quality)
    np.testing.assert_array_equal(again.task_support, sigma)
    np.testing.assert_array_equal(again.acceptance, fam.acceptance)


def test_incidence_sets_stay_read_only_whether_shared_or_copied():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    for per_contact in fam.rho:
        for r in per_contact:
            assert r.dtype == np.int64 and not r.flags.writeable
            with pytest.raises(ValueError):
                r.flags.writeable = True  # a view of a read-only array: cannot be undone
    mine = np.arange(3)  # a caller's writable array is copied, the caller's stays writable
    again = Family(fam.example, fam.task, fam.goal, fam.beta, fam.hull, fam.epsilon,
                   ((mine,),) + fam.rho[1:], fam.example_quality, fam.guaranteed_quality)
    assert again.rho[0][0] is not mine and mine.flags.writeable and not again.rho[0][0].flags.writeable


def _relaxed_examples():
    """Families of each goal, some with facets through the origin that the task does not face."""
    rng = np.random.default_rng(7)
    yield Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    yield Family.build(builtin_example("octahedron-8-frictionless"), ball_task(), "closure", 0.5)
    for k in range(40):
        g = random_example(rng, ["sphere", "box", "cylinder"][k % 3], int(rng.integers(2, 5)))
        goal = ("quality", "any-task", "closure")[k % 3]
        try:
            yield Family.build(g, task_named(("gravity", "polytope")[k % 2], rng), goal, 0.8)
        except DegenerateExampleError:  # the task pushes along a facet through the origin
            continue


def test_rho_and_acceptance_are_their_definitions_written_out():
    """rho[n][l] is the incidence set of contact n's l-th extreme (eq. 5), and the acceptance
    bounds are Family.acceptance's formula with np.where over every facet (its earlier form)."""
    relaxed = 0
    for fam in _relaxed_examples():
        _, owner, _ = fam.example.extremes()
        inc = fam.hull.incidence()
        for n in range(fam.n_contacts):
            want = [inc[i] for i in np.flatnonzero(owner == n)]
            assert len(fam.rho[n]) == len(want)
            for a, b in zip(fam.rho[n], want, strict=True):
                np.testing.assert_array_equal(a, b)
        bound = fam.epsilon + TOL.membership * fam.hull.scale
        if fam.goal == "quality":
            sigma = fam.task.support(fam.hull.normals)
            slack = fam.beta * fam.example_quality * np.abs(sigma) / 2.0
            relax = (fam.epsilon == 0) & (sigma < -TOL.zero_offset * fam.task.scale)
            bound = np.where(relax, -np.minimum(TOL.zero_facet_slack * fam.hull.scale, slack),
                             bound)
            relaxed += int(relax.any())
        np.testing.assert_array_equal(fam.acceptance, bound)
        # computed once: the same read-only array on every access, equal to a fresh one
        assert fam.acceptance is fam.acceptance and not fam.acceptance.flags.writeable
        fresh = fam.acceptance_bounds()
        assert fresh.flags.writeable and fresh is not fam.acceptance
        np.testing.assert_array_equal(fresh, bound)
    assert relaxed >= 3  # the relaxed branch was exercised, not only the plain bound


@pytest.mark.parametrize("seed", range(4))
def test_constraints_are_the_sorted_union_of_rho_and_each_set_s_places_in_it(seed):
    """Against the plain definition (np.unique of the sets, np.searchsorted into it), on
    seeded random examples: the same arrays, values and dtypes."""
    rng = np.random.default_rng(seed)
    model = random_model(rng) if seed % 2 else ContactModel("hard", 0.5, 6)
    example = random_example(rng, "sphere", 4 + seed, model, force_closure=True)
    fam = Family.build(example, gravity_task(), "quality", 0.5)
    for n in range(example.n_contacts):
        union, groups = fam.constraints(n)
        sets = [r for r in fam.rho[n] if len(r)]
        want = np.unique(np.concatenate(sets)) if sets else np.zeros(0, dtype=np.int64)
        assert union.dtype == np.int64 and np.array_equal(union, want)
        assert len(groups) == len(sets)
        for g, r in zip(groups, sets, strict=True):
            assert g.dtype == np.int64
            assert np.array_equal(g, np.searchsorted(want, r))
            assert np.array_equal(union[g], r)  # each place points at its facet


def test_task_support_is_kept_read_only_and_a_callers_array_is_copied():
    """build() hands its own support over without a copy (a read-only view nobody can make
    writable again); a caller's writable array is copied and stays the caller's."""
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    with pytest.raises(ValueError):
        fam.task_support.flags.writeable = True
    mine = fam.task.support(fam.hull.normals)
    again = Family(fam.example, fam.task, fam.goal, fam.beta, fam.hull, fam.epsilon, fam.rho,
                   fam.example_quality, fam.guaranteed_quality, task_support=mine)
    assert again.task_support is not mine and mine.flags.writeable
    assert not again.task_support.flags.writeable
    np.testing.assert_array_equal(again.task_support, fam.task_support)
    mine[0] += 1.0  # the caller's array moves, the family's does not
    assert again.task_support[0] == fam.task_support[0]
    np.testing.assert_array_equal(again.acceptance, fam.acceptance)


@pytest.mark.parametrize("seed", range(3))
def test_quality_epsilon_and_guarantee_are_the_public_functions_on_random_tasks(seed):
    """The pushing facets found once in build(): Q(G), eps and the guaranteed quality equal
    quality_from_support / epsilon_from_support bit for bit, for every goal."""
    rng = np.random.default_rng(100 + seed)
    g = random_example(rng, "mug", 5, force_closure=True)
    task = task_named("polytope", rng)
    for goal in ("quality", "any-task", "closure"):
        fam = Family.build(g, task, goal, 0.6)
        sigma = task.support(fam.hull.normals)
        q = quality_from_support(fam.hull.offsets, sigma, task.scale)
        assert fam.example_quality == q
        if goal == "quality":
            np.testing.assert_array_equal(fam.epsilon,
                                          epsilon_from_support(sigma, task.scale, 0.6, q))
        assert fam.guaranteed_quality == quality_from_support(fam.epsilon, sigma, task.scale)


def test_a_task_subclass_keeping_its_support_array_gets_it_back_writable():
    """build() freezes Task.support's fresh result in place, but copies what a subclass's
    support returns (it may keep that array)."""
    from dataclasses import dataclass

    kept = {}

    @dataclass(frozen=True, eq=False)
    class Keeping(type(gravity_task())):
        def support(self, normals):
            kept["sigma"] = super().support(normals)
            return kept["sigma"]

    base = gravity_task()
    task = Keeping(base.kind, base.dim, points=base.points, spec=base.spec)
    fam = Family.build(builtin_example("octahedron-8-hard"), task, "quality", 0.8)
    assert kept["sigma"].flags.writeable and not fam.task_support.flags.writeable
    ref = Family.build(builtin_example("octahedron-8-hard"), base, "quality", 0.8)
    np.testing.assert_array_equal(fam.task_support, ref.task_support)
    np.testing.assert_array_equal(fam.epsilon, ref.epsilon)

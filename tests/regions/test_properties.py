"""The guarantee under floating point, and invariances, as hypothesis properties.

* Guarantee (Proposition 2, eq. 17): for every drawn example, task, goal, beta
  and object, every grasp drawn from the regions has ``Q(C) >= Q_guaranteed (1 -
  1e-9)`` by the LP of Definition 5 (:func:`quality_lp`, independent of the
  hull) for polytope tasks; for the ball task (no finite LP form) every vertex
  of ``CH_eps`` (scipy ``HalfspaceIntersection``, interior point by a
  Chebyshev-centre LP) has gauge ``<= 1 + 1e-9`` in ``conv(C's wrenches + 0)``.
  Grasps are drawn from the members closest to the region boundaries, where
  rounding matters.
* The tolerance policy only shrinks: every accepted candidate is in the exact
  ``W_n`` (eqs. 7-8) by an independent LP, up to the documented zero-facet
  relaxation; every rejected one fails it by at least ``-1e-9`` of the scale.
* Invariances: rigid motions (translations; rotations about x, which the fixed
  tangent-basis rule commutes with, for every model; any rotation for
  frictionless contacts), uniform scaling with ``torque_scale``, permutation
  of contacts (regions permute the same way), order of the cone edges.
  Decisions may differ only for candidates within ``1e-9`` of the boundary.

``make test`` runs the ``ci`` hypothesis profile, ``make test-long`` the
``long`` one (``tests/conftest.py``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from hypothesis import assume, given, note, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import gauge_lp, quality_lp
from exgrasp.core.task import Task, ball_task, gravity_task, polytope_task, rotation_task
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example, example_object
from exgrasp.mesh.objects import sample_surface
from exgrasp.tol import TOL

RTOL = 1e-9
"""The guarantee is checked as ``Q(C) >= Q_guaranteed (1 - RTOL)``."""
BOUNDARY = 1e-9
"""Decisions of two equivalent families may differ only within this (relative) margin."""

OBJECTS = ("sphere", "box", "octahedron", "cylinder")
MAX_BALL_FACETS = 100
"""Ball cases are kept to hulls this small: CH_eps's vertex count grows fast with the facets."""
BUILTINS = ("octahedron-8-hard", "octahedron-8-frictionless", "octahedron-12-frictionless",
            "mug-5-hard", "basket-4-mid")


# --------------------------------------------------------------------------- independent checks


def lp_margin(y: np.ndarray, normals: np.ndarray, bounds: np.ndarray) -> float:
    """``max_alpha min_h ((y^T alpha) . n_h - b_h)`` over the simplex, by HiGHS (eq. 8's margin).

    ``y`` (L, D) extremes of one candidate; ``normals`` (R, D); ``bounds`` (R,).
    Independent of :mod:`exgrasp.core.membership.decide`.
    """
    a = y @ normals.T - bounds  # (L, R)
    big_l = len(y)
    c = np.zeros(big_l + 1)
    c[-1] = -1.0
    a_ub = np.hstack([-a.T, np.ones((a.shape[1], 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(a.shape[1]),
                  A_eq=np.concatenate([np.ones(big_l), [0.0]])[None], b_eq=[1.0],
                  bounds=[(0, None)] * big_l + [(None, None)], method="highs")
    assert res.status == 0, res.message
    return -float(res.fun)


def exact_margin(fam: Family, n: int, y: np.ndarray, bounds: np.ndarray) -> float:
    """Margin of a candidate with extremes ``y`` (L, D) in ``W_n``: min over l of ``lp_margin``."""
    out = np.inf
    for rho in fam.rho[n]:
        if len(rho):
            out = min(out, lp_margin(y, fam.hull.normals[rho], bounds[rho]))
    return float(out)


def chebyshev_centre(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius of the largest ball in ``{x : a x <= b}``, by LP."""
    dim = a.shape[1]
    c = np.zeros(dim + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.hstack([a, np.linalg.norm(a, axis=1)[:, None]]), b_ub=b,
                  bounds=[(None, None)] * dim + [(0, None)], method="highs")
    assert res.status == 0, res.message
    return res.x[:dim], float(res.x[dim])


def eps_vertices(normals: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Vertices of ``CH_eps = {x : n_h . x <= eps_h}``, shape (V, D)."""
    x0, r = chebyshev_centre(normals, eps)
    assert r > 0, "CH_eps has no interior"
    hs = HalfspaceIntersection(np.hstack([normals, -eps[:, None]]), x0)
    return np.unique(np.round(hs.intersections, 15), axis=0)


def gauges(wrenches: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """:func:`gauge_lp` of many targets in one block-diagonal LP (the same problem per block).

    ``min sum(alpha_v) : W alpha_v = v, alpha_v >= 0`` for each row ``v`` of
    ``targets``; the blocks are independent, so the joint optimum is each one's.
    """
    from scipy import sparse

    m, dim = wrenches.shape
    k = len(targets)
    a_eq = sparse.block_diag([wrenches.T] * k, format="csr")
    res = linprog(np.ones(k * m), A_eq=a_eq, b_eq=targets.reshape(-1), bounds=(0, None),
                  method="highs", options={"primal_feasibility_tolerance": TOL.lp,
                                           "dual_feasibility_tolerance": TOL.lp})
    if res.status == 2:  # some target is outside the cone: find which, one by one
        return gauge_lp(wrenches, targets)
    assert res.status == 0, res.message
    return res.x.reshape(k, m).sum(axis=1)


# --------------------------------------------------------------------------- drawing cases


@dataclass(frozen=True)
class Case:
    example: Grasp
    task: Task
    goal: str
    beta: float
    home: str
    """The object the example's contacts lie on."""
    target: str
    family: Family


def make_task(kind: str, rng: np.random.Generator) -> Task:
    if kind == "ball":
        return ball_task(float(rng.choice([0.5, 1.0, 2.0])))
    up = rng.normal(size=3)
    if kind == "gravity":
        return gravity_task(up, float(rng.uniform(0, 40)), float(rng.uniform(0.5, 2)),
                            int(rng.integers(3, 7)))
    if kind == "rotation":
        return rotation_task(up, rng.normal(size=3), float(rng.uniform(10, 120)),
                             int(rng.integers(1, 4)), 15.0, 1.0, 4)
    w = rng.normal(size=(int(rng.integers(2, 8)), 6))
    w[:, 3:] *= 0.05
    return polytope_task(w)


def random_example(rng: np.random.Generator, obj_name: str) -> Grasp:
    obj = builtin_object(obj_name)
    kind = rng.choice(["hard", "hard", "soft", "frictionless"])
    if kind == "frictionless":
        model, n = ContactModel("frictionless", 0.0, 1), int(rng.integers(7, 13))
    elif kind == "soft":
        model = ContactModel("soft", float(rng.choice([0.5, 1.0])), int(rng.choice([3, 4])),
                             float(rng.uniform(0.0, 0.03)))
        n = int(rng.integers(3, 5))
    else:
        model = ContactModel("hard", float(rng.choice([0.3, 0.5, 1.0])), int(rng.choice([3, 4, 6])))
        n = int(rng.integers(3, 7))
    pos, nor, _ = sample_surface(obj, n, seed=int(rng.integers(2**31)))
    return Grasp(pos, nor, (model,), obj.center_of_mass, float(rng.choice([1.0, 0.05])))


@st.composite
def cases(draw, tasks=("ball", "gravity", "rotation", "polytope"), builtins=True,
          goals=("quality", "quality", "any-task", "closure"),
          betas=(0.2, 0.5, 0.8, 0.95, 1.0), home_only=False) -> Case:
    seed = draw(st.integers(0, 2**32 - 1))
    task_kind = draw(st.sampled_from(tasks))
    goal = draw(st.sampled_from(goals))
    beta = draw(st.sampled_from(betas))
    use_builtin = builtins and task_kind != "ball" and draw(st.booleans())
    rng = np.random.default_rng(seed)
    note(f"seed={seed} task={task_kind} goal={goal} beta={beta} builtin={use_builtin}")
    for _ in range(20):
        task = make_task(task_kind, rng)
        if use_builtin:
            name = str(rng.choice(BUILTINS))
            example, obj_name = builtin_example(name), example_object(name)
        else:
            obj_name = str(rng.choice(OBJECTS))
            example = random_example(rng, obj_name)
        if task_kind == "ball" and example.models[0].n_extremes * example.n_contacts > 24:
            continue  # keeps CH_eps's vertex count (the ball check's cost) small
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fam = Family.build(example, task, goal, beta)
        except (DegenerateExampleError, InputError):
            continue
        if task_kind == "ball" and fam.hull.n_facets > MAX_BALL_FACETS:
            continue
        if goal == "closure" and task_kind == "ball" and not fam.hull.force_closure:
            continue  # a ball task is then not guaranteed at all (guaranteed quality 0)
        target = obj_name if home_only else draw(st.sampled_from([obj_name] * 3 + list(OBJECTS)))
        return Case(example, task, goal, beta, obj_name, target, fam)
    assume(False)
    raise AssertionError  # pragma: no cover


def candidates(case: Case, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Surface samples of the target placed with its centre of mass at the example's.

    On the example's own object, the example's contacts are candidates too (each is in its
    own region for beta < 1), and half the samples are drawn near them, where regions are.
    """
    fam = case.family
    obj = builtin_object(case.target)
    obj = obj.translated(fam.example.center_of_mass - obj.center_of_mass)
    pos, nor, _ = sample_surface(obj, count, seed)
    if case.target != case.home:
        return pos, nor
    g = fam.example
    more, more_n, _ = sample_surface(obj, 20 * count, seed + 1)
    near = np.argsort(np.linalg.norm(more[:, None, :] - g.positions[None], axis=2), axis=0)
    keep = near[: max(1, count // (2 * g.n_contacts))].reshape(-1)
    return (np.vstack([g.positions, pos[: count // 2], more[keep]]),
            np.vstack([g.normals, nor[: count // 2], more_n[keep]]))


def boundary_members(fam: Family, pos: np.ndarray, nor: np.ndarray, keep: int) -> list[np.ndarray]:
    """For each contact, the indices of up to ``keep`` members nearest the region's boundary.

    Nearness by the cheap upper bound ``min_h (max_j Y_j . n_h - acceptance_h)``.
    """
    out = []
    for n in range(fam.n_contacts):
        members = np.flatnonzero(fam.contains(n, pos, nor))
        union, _ = fam.constraints(n)
        if len(members) == 0 or len(union) == 0:
            out.append(members[:keep])
            continue
        y = fam.candidate_wrenches(n, pos[members], nor[members])
        upper = (np.matmul(y, fam.hull.normals[union].T).max(axis=1)
                 - fam.acceptance[union]).min(axis=1)
        out.append(members[np.argsort(upper)[:keep]])
    return out


def draw_grasps(fam: Family, pos, nor, picks: list[np.ndarray], count: int,
                rng: np.random.Generator) -> list[Grasp]:
    grasps = []
    for _ in range(count):
        idx = [int(rng.choice(p)) for p in picks]
        grasps.append(fam.example.with_contacts(pos[idx], nor[idx]))
    return grasps


def check_guarantee(case: Case, grasp: Grasp) -> None:
    fam = case.family
    w, _, _ = grasp.extremes()
    if case.task.kind == "polytope":
        q = quality_lp(w, case.task.points)
        note(f"Q(C)={q!r} guaranteed={fam.guaranteed_quality!r}")
        assert q >= fam.guaranteed_quality * (1 - RTOL)
    else:
        vertices = eps_vertices(fam.hull.normals, fam.epsilon)
        g = gauges(w, vertices)
        note(f"worst gauge {g.max()!r} over {len(vertices)} vertices of CH_eps")
        assert np.all(g <= 1 + RTOL)


# --------------------------------------------------------------------------- the guarantee


@given(case=cases(), seed=st.integers(0, 2**31 - 1))
def test_drawn_grasps_meet_the_guarantee(case, seed):
    fam = case.family
    if case.goal in ("quality", "any-task") and np.isfinite(fam.example_quality):
        assert_allclose(fam.guaranteed_quality, case.beta * fam.example_quality, rtol=1e-9)
    if case.task.kind == "polytope":
        q_lp = quality_lp(fam.hull.points, case.task.points)
        assert_allclose(fam.example_quality, q_lp, rtol=1e-6)
    pos, nor = candidates(case, 400, seed)
    picks = boundary_members(fam, pos, nor, keep=6)
    assume(all(len(p) for p in picks))
    rng = np.random.default_rng(seed)
    count = 2 if case.task.kind == "ball" else 6
    for grasp in draw_grasps(fam, pos, nor, picks, count, rng):
        check_guarantee(case, grasp)


@given(case=cases(tasks=("gravity", "polytope", "ball"), builtins=False, goals=("any-task",),
                  betas=(0.2, 0.5, 0.8), home_only=True),
       seed=st.integers(0, 2**31 - 1))
def test_any_task_families_are_good_for_every_task(case, seed):
    """Eq. 18: eps = beta d_h gives Q(C) >= beta Q(G) for any task, here random polytopes."""
    fam = case.family
    pos, nor = candidates(case, 300, seed)
    picks = boundary_members(fam, pos, nor, keep=5)
    assume(all(len(p) for p in picks))
    rng = np.random.default_rng(seed)
    other = make_task("polytope", rng)
    q_g = quality_lp(fam.hull.points, other.points)
    for grasp in draw_grasps(fam, pos, nor, picks, 4, rng):
        q_c = quality_lp(grasp.extremes()[0], other.points)
        assert q_c >= case.beta * q_g * (1 - RTOL)


@given(case=cases(betas=(0.2, 0.5, 0.8, 0.95)), seed=st.integers(0, 2**31 - 1))
def test_tolerances_only_shrink_regions(case, seed):
    """Accepted => in the exact W_n (eps, not the tolerance-shifted bounds); rejected => not in
    it by more than the tolerances. The one exception to "accepted => exact" is the documented
    zero-facet relaxation (Family.acceptance), by at most ``TOL.zero_facet_slack * scale``."""
    fam = case.family
    pos, nor = candidates(case, 96, seed)
    scale = fam.hull.scale
    slack = float(np.max(np.maximum(fam.epsilon - fam.acceptance, 0.0)))
    assert slack <= TOL.zero_facet_slack * scale
    lp_slack = 10 * TOL.lp * scale  # HiGHS' own feasibility tolerance, on O(scale) entries
    for n in range(fam.n_contacts):
        inside = fam.contains(n, pos, nor)
        y = fam.candidate_wrenches(n, pos, nor)
        for s in range(0, len(pos), 8):
            m = exact_margin(fam, n, y[s], fam.epsilon)
            if inside[s]:
                assert m >= -slack - lp_slack
            else:
                assert m <= TOL.membership * scale + lp_slack


# --------------------------------------------------------------------------- invariances


def decisions(fam: Family, pos: np.ndarray, nor: np.ndarray) -> np.ndarray:
    return np.array([fam.contains(n, pos, nor) for n in range(fam.n_contacts)])


def assert_same_decisions(fam_a: Family, a: np.ndarray, fam_b: Family, b: np.ndarray,
                          pos: np.ndarray, nor: np.ndarray, order=None) -> None:
    """Decisions equal, except for candidates within BOUNDARY of the boundary (by LP)."""
    order = list(range(fam_a.n_contacts)) if order is None else order
    note(f"members per region: {a.sum(axis=1)}")
    # regions can be empty (e.g. non-force-closure examples with the closure or any-task goal:
    # contacts on facets through the origin need a strictly positive margin there)
    assume(a.any())
    for n in range(fam_a.n_contacts):
        differ = np.flatnonzero(a[order[n]] != b[n])
        if len(differ) == 0:
            continue
        y = fam_a.candidate_wrenches(order[n], pos[differ], nor[differ])
        margin = fam_a.margin(order[n], y)
        note(f"contact {n}: {len(differ)} decisions differ, margins {margin}")
        assert np.all(np.abs(margin) <= BOUNDARY * fam_a.hull.scale)


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def moved_task(task: Task, rot: np.ndarray) -> Task:
    if task.kind == "ball":
        return task
    big = np.kron(np.eye(2), rot)  # [f, tau] -> [R f, R tau]
    return polytope_task(task.points @ big.T)


def build(example, task, goal, beta) -> Family:  # noqa: ANN001
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Family.build(example, task, goal, beta)


@settings(max_examples=max(5, settings().max_examples // 2))
@given(case=cases(tasks=("ball", "gravity", "polytope"), betas=(0.2, 0.5, 0.8), home_only=True),
       seed=st.integers(0, 2**31 - 1),
       angle=st.floats(-np.pi, np.pi), shift=st.tuples(*[st.floats(-1, 1)] * 3))
def test_invariant_under_rigid_motions(case, seed, angle, shift):
    g = case.example
    frictionless = all(m.type == "frictionless" for m in g.models)
    axis = np.random.default_rng(seed).normal(size=3) if frictionless else np.array([1.0, 0, 0])
    if not frictionless and np.any(np.abs(g.normals[:, 0]) >= 0.85):
        angle = 0.0  # the tangent rule uses the y axis there, which turning about x moves
    rot = rotation_about(axis, angle)
    t = np.asarray(shift)
    moved = Grasp(g.positions @ rot.T + t, g.normals @ rot.T, g.models, rot @ g.center_of_mass + t,
                  g.torque_scale)
    fam_b = build(moved, moved_task(case.task, rot), case.goal, case.beta)
    fam_a = case.family
    assert_allclose(fam_b.example_quality, fam_a.example_quality, rtol=1e-7)
    assert_allclose(fam_b.guaranteed_quality, fam_a.guaranteed_quality, rtol=1e-7)
    pos, nor = candidates(case, 300, seed)
    if not frictionless:
        keep = np.abs(nor[:, 0]) < 0.85
        pos, nor = pos[keep], nor[keep]
    a = decisions(fam_a, pos, nor)
    b = decisions(fam_b, pos @ rot.T + t, nor @ rot.T)
    assert_same_decisions(fam_a, a, fam_b, b, pos, nor)


@settings(max_examples=max(5, settings().max_examples // 2))
@given(case=cases(tasks=("ball", "gravity", "polytope"), betas=(0.2, 0.5, 0.8), home_only=True),
       seed=st.integers(0, 2**31 - 1),
       factor=st.sampled_from([1e-3, 0.01, 10.0, 1000.0]))
def test_invariant_under_scaling_with_torque_scale(case, seed, factor):
    """Lengths in mm instead of m (factor 1000) with torque_scale in mm: the same family."""
    g = case.example
    models = tuple(ContactModel(m.type, m.friction, m.edges, m.torsion * factor) for m in g.models)
    scaled = Grasp(g.positions * factor, g.normals, models, g.center_of_mass * factor,
                   g.torque_scale * factor)  # torsion is a length too
    fam_b = build(scaled, case.task, case.goal, case.beta)
    fam_a = case.family
    assert_allclose(fam_b.example_quality, fam_a.example_quality, rtol=1e-7)
    assert_allclose(fam_b.guaranteed_quality, fam_a.guaranteed_quality, rtol=1e-7)
    pos, nor = candidates(case, 300, seed)
    a = decisions(fam_a, pos, nor)
    b = decisions(fam_b, pos * factor, nor)
    assert_same_decisions(fam_a, a, fam_b, b, pos, nor)


@settings(max_examples=max(5, settings().max_examples // 2))
@given(case=cases(tasks=("ball", "gravity", "polytope"), betas=(0.2, 0.5, 0.8), home_only=True),
       seed=st.integers(0, 2**31 - 1),
       data=st.data())
def test_regions_permute_with_the_contacts(case, seed, data):
    g = case.example
    order = data.draw(st.permutations(range(g.n_contacts)))
    permuted = Grasp(g.positions[order], g.normals[order], tuple(g.models[i] for i in order),
                     g.center_of_mass, g.torque_scale)
    fam_b = build(permuted, case.task, case.goal, case.beta)
    fam_a = case.family
    assert_allclose(fam_b.example_quality, fam_a.example_quality, rtol=1e-7)
    pos, nor = candidates(case, 300, seed)
    a = decisions(fam_a, pos, nor)
    b = decisions(fam_b, pos, nor)
    assert_same_decisions(fam_a, a, fam_b, b, pos, nor, order=list(order))


class EdgesRolled:
    """A grasp whose extremes come in a different order within each contact (cone edges rotated
    by ``shift`` places); everything a family needs of a grasp."""

    def __init__(self, grasp: Grasp, shift: int) -> None:
        self.grasp = grasp
        self.shift = shift
        self.models = grasp.models
        self.n_contacts = grasp.n_contacts
        self.center_of_mass = grasp.center_of_mass

    def extremes(self):
        blocks = [np.roll(self.grasp.contact_extremes(n), self.shift, axis=0)
                  for n in range(self.n_contacts)]
        w = np.concatenate(blocks)
        contact = np.concatenate([np.full(len(b), n) for n, b in enumerate(blocks)])
        extreme = np.concatenate([np.arange(len(b)) for b in blocks])
        return w, contact.astype(np.int64), extreme.astype(np.int64)

    def candidate_wrenches(self, n, positions, normals):
        return np.roll(self.grasp.candidate_wrenches(n, positions, normals), self.shift, axis=1)


@settings(max_examples=max(5, settings().max_examples // 2))
@given(case=cases(tasks=("ball", "gravity", "polytope"), betas=(0.2, 0.5, 0.8), home_only=True),
       seed=st.integers(0, 2**31 - 1),
       shift=st.integers(1, 5))
def test_invariant_under_the_order_of_cone_edges(case, seed, shift):
    fam_a = case.family
    fam_b = build(EdgesRolled(case.example, shift), case.task, case.goal, case.beta)
    assert_allclose(fam_b.example_quality, fam_a.example_quality, rtol=1e-7)
    pos, nor = candidates(case, 300, seed)
    assert_same_decisions(fam_a, decisions(fam_a, pos, nor), fam_b, decisions(fam_b, pos, nor),
                          pos, nor)


# --------------------------------------------------------------------------- fixed checks


def test_gauges_agree_with_gauge_lp():
    rng = np.random.default_rng(3)
    g = random_example(rng, "sphere")
    w = g.extremes()[0]
    targets = rng.normal(size=(5, 6)) * 0.1
    assert_allclose(gauges(w, targets), gauge_lp(w, targets), rtol=1e-7)


def test_ball_check_on_a_known_case():
    """The octahedron's 8 frictionless contacts with the ball task: CH_eps inside CH_new(G)."""
    g = builtin_example("octahedron-8-frictionless")
    fam = build(g, ball_task(1.0), "quality", 0.5)
    vertices = eps_vertices(fam.hull.normals, fam.epsilon)
    g_max = gauges(g.extremes()[0], vertices).max()
    assert_allclose(g_max, 0.5, rtol=1e-7)  # CH_eps = 0.5 CH_orig for a ball and eps = beta Q sigma

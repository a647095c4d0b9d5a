"""The compiled kernel (numba) decides exactly as the numpy path and the LP do."""

import os
import subprocess
import sys

import numpy as np
import pytest

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.decide import MembershipStats, decide_membership
from exgrasp.core.membership.game import lp_margins
from exgrasp.core.membership.kernel import (
    HAVE_NUMBA,
    GameCache,
    decide_candidates,
    solve_games,
    use_kernel,
)
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import place_object

from ...helpers import independent_quality, random_example

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the numpy path is the one in use and is tested elsewhere")

BAND = 1e-9  # decisions are compared with HiGHS outside this band around the threshold
MODELS = [ContactModel("hard", 0.5, 6), ContactModel("hard", 0.8, 4), ContactModel("soft", 0.6, 6)]


def _family_and_candidates(seed, obj, model, task, size=1500):
    rng = np.random.default_rng(seed)
    g = random_example(rng, obj, 5, model, force_closure=True)
    fam = Family.build(g, task, "any-task" if seed % 2 else "quality", 0.5)
    o = place_object(builtin_object(obj), fam)
    pos, nor, _ = sample_surface(o, size, seed=seed + 100)
    # the example's own contacts are members: make sure some members are decided
    return fam, np.vstack([pos, g.positions]), np.vstack([nor, g.normals])


def _both(fam, n, y):
    u, groups = fam.constraints(n)
    args = (y, fam.hull.normals[u], fam.acceptance[u], groups, 0.0)
    st_k, st_n = MembershipStats(), MembershipStats()
    with use_kernel(True):
        k = decide_membership(*args, stats=st_k)
    with use_kernel(False):
        p = decide_membership(*args, stats=st_n)
    return k, p, st_k, st_n


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("obj", ["box", "cylinder"])
def test_kernel_and_numpy_paths_decide_alike(seed, obj):
    model = MODELS[seed % len(MODELS)]
    task = gravity_task() if seed % 3 else ball_task()
    fam, pos, nor = _family_and_candidates(seed, obj, model, task)
    for n in range(fam.n_contacts):
        y = fam.candidate_wrenches(n, pos, nor)
        k, p, st_k, st_n = _both(fam, n, y)
        assert np.array_equal(k, p)
        assert st_k.candidates == st_n.candidates == len(y)
        assert st_k.candidates == st_k.rejected_fast + st_k.accepted_fast + st_k.lp
        assert k[-fam.n_contacts + n]  # the example contact itself is in its region


@pytest.mark.parametrize("example,obj,task,beta", [
    ("octahedron-8-hard", "octahedron", "ball", 0.4),
    ("octahedron-8-hard", "bowl", "gravity", 0.8),
    ("mug-5-hard", "mug", "gravity", 0.8),
    ("octahedron-12-frictionless", "octahedron", "gravity", 0.8),
])
@pytest.mark.parametrize("kernel", [True, False])
def test_decisions_equal_one_lp_per_candidate(example, obj, task, beta, kernel):
    """Both paths against ``Family.margin`` (one HiGHS LP per candidate and group)."""
    g = builtin_example(example)
    fam = Family.build(g, ball_task() if task == "ball" else gravity_task(), "quality", beta)
    o = place_object(builtin_object(obj), fam)
    pos, nor, _ = sample_surface(o, 2000, seed=9)
    for n in (0, g.n_contacts - 1):
        y = fam.candidate_wrenches(n, pos, nor)
        with use_kernel(kernel):
            got = fam.contains_wrenches(n, y)
        u, _ = fam.constraints(n)
        p = np.matmul(y, fam.hull.normals[u].T) - fam.acceptance[u]
        fast_reject = (p.max(axis=1) < 0).any(axis=1)  # exact rejects, cheap to check
        assert not got[fast_reject].any()
        check = np.flatnonzero(~fast_reject)
        margin = fam.margin(n, y[check])
        clear = np.abs(margin) > BAND
        assert clear.sum() > 0
        assert np.array_equal(got[check][clear], (margin >= 0)[clear])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_grasps_of_kernel_members_meet_the_guarantee(seed):
    """Q(C) >= beta Q(G) by the LP of Definition 5 (shares nothing with the hull code)."""
    rng = np.random.default_rng(seed)
    model = ContactModel("hard", 0.6, 5)
    g = random_example(rng, "box", 4, model, force_closure=True)
    task = gravity_task()
    fam = Family.build(g, task, "quality", 0.7)
    o = place_object(builtin_object("box"), fam)
    pos, nor, _ = sample_surface(o, 3000, seed=seed)
    members = []
    with use_kernel(True):
        for n in range(g.n_contacts):
            ok = np.flatnonzero(fam.contains(n, pos, nor))
            members.append(np.concatenate([ok, [-1]]))  # -1: the example's own contact
    allp = np.vstack([pos, np.zeros((1, 3))])
    alln = np.vstack([nor, np.zeros((1, 3))])
    checked = 0
    for _ in range(25):
        pick = [int(rng.choice(m)) for m in members]
        p = np.array([allp[i] if i >= 0 else g.positions[n] for n, i in enumerate(pick)])
        q = np.array([alln[i] if i >= 0 else g.normals[n] for n, i in enumerate(pick)])
        c = Grasp(p, q, g.models, g.center_of_mass, g.torque_scale)
        assert independent_quality(c, task) >= fam.guaranteed_quality * (1 - 1e-7)  # LP tol
        checked += int(any(i >= 0 for i in pick))
    assert checked > 0  # at least one grasp used sampled (not example) contacts


def _random_group(rng, r, big_l=6, dim=6, s=400):
    normals = rng.normal(size=(r, dim))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    yt = rng.normal(size=(dim, big_l, s))
    return normals, yt


def _blocks(yt, normals, bounds):
    """``A[s, j, h] = n_h . Y_j(c_s) - b_h`` in numpy (B, L, R)."""
    return np.einsum("hd,djs->sjh", normals, yt) - bounds[None, None, :]


@pytest.mark.parametrize("r", [8, 40, 150])
@pytest.mark.parametrize("near_zero", [False, True])
def test_compiled_games_are_certified(r, near_zero):
    rng = np.random.default_rng(r + 7 * near_zero)
    normals, yt = _random_group(rng, r)
    s = yt.shape[2]
    bounds = np.full(r, -0.3)
    a = _blocks(yt, normals, bounds)
    value = lp_margins(a)
    if near_zero:  # one group per candidate, so shift each candidate's game by its own bound
        offs = value + rng.choice([-1.0, 1.0], size=s) * 10 ** rng.uniform(-8, -3, size=s)
        dec = np.array([solve_games(yt[:, :, [i]], np.array([0]), np.array([0]), normals,
                                    bounds + offs[i], np.array([0]), np.array([r]))[0]
                        for i in range(s)])
        value = value - offs
    else:
        dec = solve_games(yt, np.arange(s), np.zeros(s, dtype=np.int64), normals, bounds,
                          np.array([0]), np.array([r]))
    # never wrong: an accept has value >= 0, a reject value < 0 (up to HiGHS's tolerance)
    assert np.all(value[dec == 1] >= -1e-9)
    assert np.all(value[dec == -1] <= 1e-9)
    clear = np.abs(value) > BAND
    assert np.all(dec[clear] != 0)
    assert np.array_equal(dec[clear] == 1, value[clear] >= 0)
    assert (dec == 1).any() and (dec == -1).any()


def _decide_case(seed=5, s=3000):
    rng = np.random.default_rng(seed)
    sizes = [30, 50, 20]
    normals, yt = _random_group(rng, sum(sizes), s=s)
    bounds = rng.uniform(-2.0, -0.5, size=sum(sizes))
    starts = np.array([0, 30, 80])
    return normals, yt, bounds, starts, starts + sizes


def test_decide_candidates_gives_the_numpy_certificates_and_the_lp_games():
    """Vertex certificates and facet rejects as numpy computes them; every game decision
    (status 2 / -2) as HiGHS decides the games (``lp_margins``), open ones near 0 only."""
    normals, yt, bounds, starts, ends = _decide_case()
    hint = np.zeros(3, dtype=np.int64)
    recent = np.full(4, -1, dtype=np.int64)
    screen = np.array([3, 60])
    status, need = decide_candidates(yt, np.arange(yt.shape[2]), normals[screen], bounds[screen],
                                     normals, bounds, starts, ends, hint, recent)
    p = np.einsum("hd,djs->hjs", normals, yt) - bounds[:, None, None]  # (R, L, S)
    dead = (p.max(axis=1) < 0).any(axis=0)
    vert = np.stack([p[a:b].min(axis=0).max(axis=0) >= 0 for a, b in zip(starts, ends, strict=True)])
    assert np.array_equal(status == 1, ~dead & vert.all(axis=0))
    assert not (dead & (status >= 0)).any()  # a facet that rejects is never overruled
    # games: the candidate's value is the smallest of its groups' game values
    value = np.stack([lp_margins(np.transpose(p[a:b], (2, 1, 0))) for a, b in zip(starts, ends,
                                                                                 strict=True)])
    worst = np.where(vert, np.inf, value).min(axis=0)
    games = (status == 2) | (status == -2)
    assert games.sum() > 50 and (status == 2).any() and (status == -2).any()
    assert np.all(worst[status == 2] >= -1e-9)
    assert np.all(worst[status == -2] <= 1e-9)
    clear = np.abs(worst) > BAND
    assert np.array_equal((status > 0)[clear & ~dead], worst[clear & ~dead] >= 0)
    assert np.all(np.abs(worst[status == 0]) <= BAND)
    assert not need[status != 0].any()


def test_decide_candidates_answers_do_not_depend_on_what_the_cache_learnt():
    """The guesses carried between calls (last certifying mixtures, kept facet mixtures)
    change the work, never the answer: deciding in small calls with one cache, or all at
    once with a fresh one, gives the same members."""
    normals, yt, bounds, starts, ends = _decide_case(seed=11, s=2000)
    none = np.zeros((0, yt.shape[0]))

    def run(chunks):
        hint = np.zeros(3, dtype=np.int64)
        recent = np.full(8, -1, dtype=np.int64)
        cache = GameCache.empty(3, yt.shape[1], yt.shape[0])
        parts = [decide_candidates(yt, rows, none, np.zeros(0), normals, bounds, starts, ends,
                                   hint, recent, cache)[0] for rows in chunks]
        return np.concatenate(parts), cache

    whole, _ = run([np.arange(2000)])
    split, cache = run(np.array_split(np.arange(2000)[::-1], 40))
    split = split[np.argsort(np.arange(2000)[::-1])]
    assert np.array_equal(whole > 0, split > 0)
    assert cache.warm_set.any() and cache.cut_next[1] > 0  # both guesses were used


def test_environment_switch_selects_the_numpy_path():
    code = "from exgrasp.core.membership.kernel import kernel_enabled; print(kernel_enabled())"
    env = {**os.environ, "EXGRASP_KERNEL": "numpy"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def _sum_loop(a):  # a module-level loop for compiled_loop (numba caches by file)
    s = 0.0
    for v in a:
        s += v
    return s


def test_compiled_loop_is_one_dispatcher_per_function_and_names_what_needs_numba(monkeypatch):
    from exgrasp.core.membership import kernel

    if kernel.HAVE_NUMBA:
        fn = kernel.compiled_loop(_sum_loop, "test loop")
        assert fn is kernel.compiled_loop(_sum_loop, "test loop")
        assert fn(np.arange(5.0)) == 10.0
    monkeypatch.setattr(kernel, "HAVE_NUMBA", False)
    monkeypatch.setattr(kernel, "_loops", {})
    with pytest.raises(RuntimeError, match="the compiled test loop needs numba"):
        kernel.compiled_loop(_sum_loop, "test loop")


def _component_order(normals, y):
    """``sum_k n_k y_k`` in float64, one term after another (the kernel's order)."""
    v = np.zeros((len(normals), len(y)))
    for k in range(normals.shape[1]):
        v = v + normals[:, k, None] * y[None, :, k]
    return v


@pytest.mark.parametrize("seed", range(3))
def test_float32_test_leaves_every_tie_to_float64(seed):
    """The vertex test's float32 pass certifies only what float64 certifies: with bounds set
    at, just above and just below each candidate's float64 products (far inside float32's
    rounding), every decision is the float64 one (component order), facet by facet."""
    from exgrasp.core.membership.kernel import bounds_up, low_precision

    if not HAVE_NUMBA:
        pytest.skip("numba (the fast extra) is not installed: the float32 test is compiled")
    rng = np.random.default_rng(seed)
    r, s = 70, 400
    normals = rng.normal(size=(r, 6))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    y = rng.normal(size=(s, 6)) * rng.choice([1e-3, 1.0, 30.0], size=(s, 1))
    v = _component_order(normals, y)  # (R, S)
    for shift in ("at", "above", "below"):
        # per candidate one facet with its bound at, or one float64 step above or below, the
        # candidate's product; the others met with a margin (so only that one is a tie)
        status = np.zeros(s, dtype=np.int8)
        want = np.zeros(s, dtype=bool)
        for c in range(s):
            b = v[:, c] - np.abs(v[:, c]) * 1e-3 - 1e-3
            h = int(rng.integers(r))
            b[h] = {"at": v[h, c], "above": np.nextafter(v[h, c], np.inf),
                    "below": np.nextafter(v[h, c], -np.inf)}[shift]
            st, _ = decide_candidates(y[c][:, None, None].copy(), np.array([0]), np.zeros((0, 6)),
                                      np.zeros(0), normals, b, np.array([0]), np.array([r]),
                                      np.zeros(1, dtype=np.int64), np.full(4, -1, dtype=np.int64))
            status[c] = st[0]
            want[c] = bool(np.all(v[:, c] >= b))
            assert np.all(bounds_up(b, normals.T).astype(np.float64) >= b)
        assert np.array_equal(status == 1, want), shift
        assert np.all((status == 1) | (status == -1))  # one extreme: a vertex test or a reject
        assert want.all() if shift != "above" else not want.any()
    # a normal longer than the slack covers is never certified in float32
    long_ = np.ascontiguousarray((normals * 2.0).T)
    assert np.all(np.isinf(bounds_up(np.zeros(r), long_)))
    assert low_precision(normals.T).dtype == np.float32

"""The quality goal's compiled pass (:mod:`exgrasp.core.epsilon_kernel`) against the public
numpy functions: Q(G), eps, the guaranteed quality and the facets of eq. 28, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from exgrasp.core.epsilon_kernel import epsilon_compiled, quality_goal
from exgrasp.core.family import Family, epsilon_from_support
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.quality import quality_from_support
from exgrasp.core.task import ball_task, gravity_task, rotation_task
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example
from exgrasp.tol import TOL

from ..helpers import random_example, random_polytope_task

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the compiled quality pass is not available to test")


def _want(offsets, sigma, task_scale, hull_scale, beta):
    q = quality_from_support(offsets, sigma, task_scale)
    eps = epsilon_from_support(sigma, task_scale, beta, q)
    g = quality_from_support(eps, sigma, task_scale)
    blocked = (offsets <= TOL.zero_offset * hull_scale) & (sigma > TOL.zero_offset * task_scale)
    return q, eps, g, int(blocked.sum()), float(sigma[blocked].max()) if blocked.any() else -np.inf


@pytest.mark.parametrize("seed", range(20))
def test_quality_goal_is_the_public_functions(seed):
    """Random offsets (zeros among them: facets through the origin) and supports of both
    signs (zeros and values at the threshold among them)."""
    rng = np.random.default_rng(seed)
    h = int(rng.integers(1, 300))
    offsets = np.abs(rng.normal(size=h)) * 10.0 ** rng.uniform(-3, 3)
    offsets[rng.random(h) < 0.2] = 0.0
    task_scale, hull_scale = 10.0 ** rng.uniform(-2, 2), 10.0 ** rng.uniform(-2, 2)
    sigma = rng.normal(size=h) * task_scale
    sigma[rng.random(h) < 0.1] = 0.0
    sigma[rng.random(h) < 0.1] = TOL.zero_offset * task_scale  # not above: not pushing
    beta = float(rng.uniform(0.1, 1.5))
    got = quality_goal(offsets, sigma, TOL.zero_offset * task_scale,
                       TOL.zero_offset * hull_scale, beta)
    want = _want(offsets, sigma, task_scale, hull_scale, beta)
    assert got is not None
    q, eps, g, blocked, blocked_max = got
    assert q == want[0] and g == want[2] and blocked == want[3] and blocked_max == want[4]
    if np.isfinite(q):  # with nothing pushing, eps is never used (the build refuses)
        assert np.array_equal(eps, want[1]) and np.array_equal(np.signbit(eps), np.signbit(want[1]))


def test_quality_goal_hands_negative_zero_and_nan_offsets_back():
    sigma = np.array([1.0, 2.0, -1.0])
    for bad in (-0.0, -1e-300, np.nan):
        assert quality_goal(np.array([1.0, bad, 3.0]), sigma, 1e-10, 1e-10, 0.5) is None
    assert quality_goal(np.array([1.0, 0.0, 3.0]), sigma, 1e-10, 1e-10, 0.5) is not None


def test_no_facet_pushed_gives_an_infinite_quality():
    q, _, g, blocked, _ = quality_goal(np.ones(4), -np.ones(4), 1e-10, 1e-10, 0.8)
    assert q == np.inf and g == np.inf and blocked == 0


def _build_both(grasp, task, beta=0.8):
    out = []
    for kernel in (True, False):
        with use_kernel(kernel):
            assert epsilon_compiled() == kernel
            try:
                out.append(Family.build(grasp, task, "quality", beta))
            except (DegenerateExampleError, InputError) as exc:
                out.append((type(exc).__name__, str(exc)))
    return out


def test_families_of_the_quality_goal_are_the_same_on_both_paths():
    rng = np.random.default_rng(5)
    cases = [(builtin_example(n), t) for n in sorted(BUILTIN_EXAMPLES)
             for t in (gravity_task(), ball_task(), rotation_task())]
    cases += [(random_example(rng, ("mug", "box")[k % 2], 4), random_polytope_task(rng))
              for k in range(10)]
    built = refused = 0
    for grasp, task in cases:
        a, b = _build_both(grasp, task)
        if isinstance(a, tuple):
            assert a == b  # the same refusal, word for word
            refused += 1
            continue
        built += 1
        for x, y in ((a.epsilon, b.epsilon), (a.acceptance, b.acceptance),
                     (a.task_support, b.task_support)):
            assert np.array_equal(x, y)
        assert a.example_quality == b.example_quality
        assert a.guaranteed_quality == b.guaranteed_quality
        assert not a.epsilon.flags.writeable
    assert built >= 20 and refused >= 1  # both outcomes were compared


def test_a_task_of_zero_wrenches_is_refused_alike():
    from exgrasp.core.task import polytope_task

    a, b = _build_both(builtin_example("octahedron-8-hard"), polytope_task(np.zeros((2, 6))))
    assert a == b and a[0] == "InputError"

"""The reported Q(C) by one block LP (``hands.quality``) against the hull (eq. 15) and the
per-vertex gauge LPs (``quality_lp``): the same number on seeded random grasps."""

from __future__ import annotations

import numpy as np
import pytest

from exgrasp.core.quality import quality, quality_lp
from exgrasp.core.task import Task
from exgrasp.errors import InputError
from exgrasp.hands.quality import quality_block_lp


def _task(rng: np.random.Generator, k: int) -> Task:
    return Task("polytope", 6, points=rng.normal(scale=0.2, size=(k, 6)))


@pytest.mark.parametrize("seed", range(12))
def test_block_lp_matches_the_hull_and_the_gauge_lps(seed):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(int(rng.integers(14, 60)), 6))  # spans R^6 around the origin
    task = _task(rng, int(rng.integers(1, 9)))
    q = quality_block_lp(w, task.points)
    np.testing.assert_allclose(q, quality(w, task), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(q, quality_lp(w, task.points), rtol=1e-6, atol=1e-9)
    assert q > 0.0


@pytest.mark.parametrize("seed", range(6))
def test_no_force_closure_gives_zero(seed):
    rng = np.random.default_rng(seed)
    w = np.abs(rng.normal(size=(30, 6)))  # every wrench in the positive orthant
    task = Task("polytope", 6, points=-np.abs(rng.normal(size=(3, 6))))
    assert quality_block_lp(w, task.points) == pytest.approx(0.0, abs=1e-9)
    assert quality_lp(w, task.points) == pytest.approx(0.0, abs=1e-9)


def test_more_wrenches_never_lower_q():
    rng = np.random.default_rng(7)
    w = rng.normal(size=(20, 6))
    t = rng.normal(scale=0.2, size=(4, 6))
    q = quality_block_lp(w, t)
    q_more = quality_block_lp(np.vstack([w, rng.normal(size=(10, 6))]), t)
    assert q_more >= q * (1 - 1e-7)


def test_zero_task_and_bad_shapes():
    w = np.random.default_rng(0).normal(size=(12, 6))
    assert quality_block_lp(w, np.zeros((2, 6))) == float("inf")
    with pytest.raises(InputError, match="task_points"):
        quality_block_lp(w, np.zeros((2, 3)))
    with pytest.raises(InputError, match="wrenches"):
        quality_block_lp(np.zeros((0, 6)), np.ones((1, 6)))


@pytest.mark.parametrize("seed", range(6))
def test_fast_first_try_equals_the_plain_highs_call(seed, monkeypatch):
    """FIRST_TRY (dual simplex, no presolve) gives the optimum of ``method="highs"`` with
    presolve, the fallback it uses when it fails (forced here by monkeypatching)."""
    import exgrasp.hands.quality as hq

    rng = np.random.default_rng(100 + seed)
    w = rng.normal(size=(int(rng.integers(14, 90)), 6))
    t = _task(rng, int(rng.integers(1, 9))).points
    fast = quality_block_lp(w, t)
    monkeypatch.setattr(hq, "FIRST_TRY", ("highs", True))
    np.testing.assert_allclose(fast, quality_block_lp(w, t), rtol=1e-9, atol=1e-12)

"""The quality of many grasps at once (exgrasp.core.quality_many): grouped wrench extremes, in input order."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp import assess, qualities
from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality, quality_lp
from exgrasp.core.quality_many import assess_many, grasp_extremes
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.errors import DegenerateExampleError, InputError

from ..helpers import random_example, random_polytope_task

FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
HARD = ContactModel("hard", 0.5, 6)
X_PAIR = Grasp([[0.05, 0, 0], [-0.05, 0, 0]], [[1, 0, 0], [-1, 0, 0]], (FRICTIONLESS,))
"""Two opposed frictionless fingers on the x axis (rank 1: evaluated in its span)."""


def test_qualities_of_mixed_grasps_equal_one_by_one():
    """Grasps of different models, frames and sizes in one call: grouped, in input order."""
    rng = np.random.default_rng(5)
    grasps = []
    for i in range(12):
        n = 3 + i % 3
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        model = (HARD, FRICTIONLESS, ContactModel("soft", 1.0, 4, torsion=0.01))[i % 3]
        com = [0.0, 0.0, 0.0] if i % 2 else [0.01, -0.02, 0.0]
        grasps.append(Grasp(0.05 * d, d, (model,), com))
    grasps.append(X_PAIR)
    task = gravity_task()
    q = qualities(grasps, task)
    assert q.shape == (13,)
    assert_allclose(q, [quality(g.extremes()[0], task) for g in grasps], rtol=1e-12)
    assert_allclose(q, [quality_lp(g.extremes()[0], task.points) for g in grasps], rtol=1e-6,
                    atol=1e-12)


def _mixed(seed: int, count: int = 12) -> list[Grasp]:
    rng = np.random.default_rng(seed)
    grasps = []
    for i in range(count):
        n = 3 + i % 3
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        model = (HARD, FRICTIONLESS)[i % 2]
        grasps.append(Grasp(0.05 * d, d, (model,), [0.0, 0.0, 0.01 * (i % 3)]))
    return grasps


def test_grasp_extremes_equal_each_grasps_own_extremes_in_order():
    grasps = _mixed(7)
    got = grasp_extremes(grasps)
    assert len(got) == len(grasps)
    for g, w in zip(grasps, got, strict=True):
        assert_allclose(w, g.extremes()[0], rtol=1e-12, atol=1e-15)
    assert grasp_extremes([]) == []


def test_assess_many_equals_assess_and_reports_progress():
    grasps = [*_mixed(8, 6), X_PAIR]
    task = ball_task()
    done: list[int] = []
    reports = assess_many(grasps, task, progress=done.append)
    assert done == list(range(1, len(grasps) + 1))
    for g, r in zip(grasps, reports, strict=True):
        one = assess(g.extremes()[0], task)
        assert (r.rank, r.facets, r.force_closure) == (one.rank, one.facets, one.force_closure)
        assert_allclose(r.quality, one.quality, rtol=1e-12, atol=0)
    assert reports[-1].quality == 0.0 and reports[-1].rank == 1  # X_PAIR: Q = 0 for the ball


@pytest.mark.parametrize("seed", range(3))
def test_qualities_equal_the_lp_form_for_polytope_tasks(seed):
    """The product: each Q of the batch equals Definition 5 by HiGHS (quality_lp)."""
    rng = np.random.default_rng(40 + seed)
    task = random_polytope_task(rng)
    grasps = [random_example(rng, "box", 5, HARD) for _ in range(5)]
    assert_allclose(qualities(grasps, task), [quality_lp(g.extremes()[0], task.points)
                                             for g in grasps], rtol=1e-6, atol=1e-12)


def test_errors_name_the_grasp():
    grasps = _mixed(9, 3)
    with pytest.raises(InputError, match=r"^grasp 0: task: wrench dimension 3 does not match "
                                         r"the grasp's 6$"):
        assess_many(grasps, ball_task(dim=3))
    with pytest.raises(InputError, match=r"^grasps.jsonl line 1: task: "):
        assess_many(grasps, ball_task(dim=3), names=["grasps.jsonl line 1", "b", "c"])
    huge = Grasp(grasps[1].positions * 1e200, grasps[1].normals, grasps[1].models,
                 torque_scale=1e-200)
    with np.errstate(over="ignore"), pytest.raises(
            DegenerateExampleError, match=r"^grasp 1: the grasp's wrenches are not finite"):
        assess_many([grasps[0], huge], ball_task())


def test_qualities_of_planar_grasps_equal_one_by_one():
    from exgrasp.planar.model import PlanarContactModel, PlanarGrasp, planar_ball_task

    rng = np.random.default_rng(10)
    grasps = []
    for i in range(6):
        a = rng.uniform(0, 2 * np.pi, size=3 + i % 2)
        d = np.stack([np.cos(a), np.sin(a)], axis=1)
        grasps.append(PlanarGrasp(0.05 * d, d, (PlanarContactModel("hard", 0.4),)))
    task = planar_ball_task()
    assert_allclose(qualities(grasps, task), [quality(g.extremes()[0], task) for g in grasps],
                    rtol=1e-12, atol=0)

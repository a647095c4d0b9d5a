"""Every combination of region points on small cases meets the guarantee (eq. 17).

For each region the candidates with the smallest certified margins (nearest the
boundary, where rounding matters most) are taken, then every grasp with one of
them per contact is checked with the LP of Definition 5 (:func:`quality_lp`),
independent of the hull: ``Q(C) >= Q_guaranteed (1 - 1e-9)``. The hull-based
quality of :mod:`exgrasp.regions.draw` must agree with the LP on every grasp.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import Task, gravity_task, rotation_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions.draw import grasp_quality

RTOL = 1e-9


def box_example() -> Grasp:
    """Four hard contacts pinching the box from +-x and +-y, a little below the centre."""
    obj = builtin_object("box")
    pos = np.array([[0.05, 0.01, -0.01], [-0.05, -0.01, -0.01], [0.012, 0.04, -0.015],
                    [-0.012, -0.04, -0.015]])
    nor = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
    return Grasp(pos, nor, (ContactModel("hard", 0.6, 4),), obj.center_of_mass)


def nearest_boundary(fam: Family, obj_name: str, per_region: int, samples: int,
                     seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each contact, the ``per_region`` members with the smallest certified margin."""
    obj = builtin_object(obj_name)
    obj = obj.translated(fam.example.center_of_mass - obj.center_of_mass)
    pos, nor, _ = sample_surface(obj, samples, seed)
    picked = []
    for n in range(fam.n_contacts):
        inside = np.flatnonzero(fam.contains(n, pos, nor))
        assert len(inside) >= per_region, f"region {n} has only {len(inside)} samples"
        margin = fam.margin(n, fam.candidate_wrenches(n, pos[inside], nor[inside]))
        assert np.all(margin >= 0)  # certified members
        best = inside[np.argsort(margin)[:per_region]]
        picked.append((pos[best], nor[best]))
    return picked


def qualities_lp(wrench_sets: list[np.ndarray], task_points: np.ndarray) -> np.ndarray:
    """Definition 5 for many grasps at once: ``1 / max_k gauge(s_k)`` with every gauge
    ``min sum(alpha) : W alpha = s_k, alpha >= 0`` a block of one block-diagonal HiGHS LP (the
    blocks are independent, so the joint optimum is each one's). The same LP as
    :func:`quality_lp`, which checks a sample of the grasps."""
    from scipy import sparse
    from scipy.optimize import linprog

    k = len(task_points)
    blocks = [w.T for w in wrench_sets for _ in range(k)]
    a_eq = sparse.block_diag(blocks, format="csr")
    b_eq = np.concatenate([s for _ in wrench_sets for s in task_points])
    res = linprog(np.ones(a_eq.shape[1]), A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs",
                  options={"primal_feasibility_tolerance": 1e-9, "dual_feasibility_tolerance": 1e-9})
    assert res.status == 0, res.message  # every grasp of a family can do the task
    sizes = np.repeat([len(w) for w in wrench_sets], k)
    gauge = np.add.reduceat(res.x, np.concatenate([[0], np.cumsum(sizes)[:-1]]))
    return 1.0 / gauge.reshape(len(wrench_sets), k).max(axis=1)


def check_all_combinations(fam: Family, task: Task, picked) -> tuple[int, float]:
    """Check every grasp; returns (count, smallest Q(C) / guarantee)."""
    choices = list(itertools.product(*(range(len(p)) for p, _ in picked)))
    worst = np.inf
    for start in range(0, len(choices), 256):
        grasps = []
        for choice in choices[start : start + 256]:
            pos = np.array([picked[n][0][i] for n, i in enumerate(choice)])
            nor = np.array([picked[n][1][i] for n, i in enumerate(choice)])
            grasps.append(fam.example.with_contacts(pos, nor))
        q = qualities_lp([g.extremes()[0] for g in grasps], task.points)
        bad = np.flatnonzero(q < fam.guaranteed_quality * (1 - RTOL))
        assert len(bad) == 0, (choices[start + bad[0]], q[bad[0]], fam.guaranteed_quality)
        for i in range(0, len(grasps), 61):  # the batch agrees with quality_lp and the hull
            assert_allclose(quality_lp(grasps[i].extremes()[0], task.points), q[i], rtol=1e-7)
            assert_allclose(grasp_quality(grasps[i], task), q[i], rtol=1e-6)
        worst = min(worst, float(q.min()) / fam.guaranteed_quality)
    return len(choices), worst


def build(example, task, goal, beta):  # noqa: ANN001
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Family.build(example, task, goal, beta)


def test_box_4_contacts_6_points_each():
    """6^4 = 1296 grasps of a four-contact hard grasp, gravity task, beta 0.5."""
    task = gravity_task((0, 0, 1), 20.0, 1.0, 4)
    fam = build(box_example(), task, "quality", 0.5)
    picked = nearest_boundary(fam, "box", 6, 4000, seed=1)
    count, worst = check_all_combinations(fam, task, picked)
    assert count == 6**4
    assert worst >= 1 - RTOL


def test_octahedron_8_frictionless_2_points_each():
    """2^8 = 256 grasps of the symmetric (non-simplicial-facet) frictionless octahedron grasp."""
    task = rotation_task((0, 0, 1), (1, 0, 0), 45.0, 2, 10.0, 1.0, 4)
    fam = build(builtin_example("octahedron-8-frictionless"), task, "quality", 0.5)
    picked = nearest_boundary(fam, "octahedron", 2, 3000, seed=2)
    count, worst = check_all_combinations(fam, task, picked)
    assert count == 2**8
    assert worst >= 1 - RTOL


def test_partial_closure_12_frictionless_2_points_on_4_contacts():
    """Fig. 14's example (not force-closure): 2^4 = 16 combinations on four of its contacts,
    the example's own contacts on the others; gravity task, beta 0.8."""
    task = gravity_task((0, 0, 1), 10.0, 1.0, 4)
    example = builtin_example("octahedron-12-frictionless")
    fam = build(example, task, "quality", 0.8)
    picked = nearest_boundary(fam, "octahedron", 2, 6000, seed=3)
    own = [(example.positions[n : n + 1], example.normals[n : n + 1]) for n in range(12)]
    mixed = [picked[n] if n in (0, 4, 7, 11) else own[n] for n in range(12)]
    count, worst = check_all_combinations(fam, task, mixed)
    assert count == 16
    assert worst >= 1 - RTOL


@pytest.mark.slow
def test_box_4_contacts_9_points_each_long():
    """9^4 = 6561 grasps (make test-long)."""
    task = gravity_task((0, 0, 1), 20.0, 1.0, 4)
    fam = build(box_example(), task, "quality", 0.3)
    picked = nearest_boundary(fam, "box", 9, 8000, seed=4)
    count, worst = check_all_combinations(fam, task, picked)
    assert count == 9**4 and worst >= 1 - RTOL

"""Drawing grasps from regions and verifying them (section 9: one point per region)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.quality import quality_lp
from exgrasp.core.task import gravity_task, polytope_task
from exgrasp.errors import InputError
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions.draw import (
    RegionPoints,
    VerifyReport,
    draw_contacts,
    draw_grasps,
    grasp_quality,
    verify_grasps,
)


def _region(seed: int, k: int) -> RegionPoints:
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(k, 3))
    return RegionPoints(rng.normal(size=(k, 3)), normals / np.linalg.norm(normals, axis=1)[:, None])


def test_each_drawn_contact_is_a_point_of_its_region() -> None:
    regions = [_region(1, 5), _region(2, 9), _region(3, 1)]
    pos, nor = draw_contacts(regions, 40, seed=4)
    assert pos.shape == nor.shape == (40, 3, 3)
    for n, r in enumerate(regions):
        for p, q in zip(pos[:, n], nor[:, n], strict=True):
            i = int(np.argmin(np.linalg.norm(r.positions - p, axis=1)))
            assert_allclose(r.positions[i], p, atol=0)
            assert_allclose(r.normals[i], q, atol=0)  # position and normal stay paired


def test_the_same_seed_draws_the_same_grasps() -> None:
    regions = [_region(5, 30), _region(6, 30)]
    a = draw_contacts(regions, 10, seed=123)
    b = draw_contacts(regions, 10, seed=123)
    c = draw_contacts(regions, 10, seed=124)
    assert_allclose(a[0], b[0], atol=0)
    assert not np.array_equal(a[0], c[0])


def test_weights_steer_the_draw_and_zero_weight_is_never_drawn() -> None:
    r = _region(7, 3)
    weighted = RegionPoints(r.positions, r.normals, np.array([0.0, 1.0, 3.0]))
    pos, _ = draw_contacts([weighted], 4000, seed=8)
    hits = [int(np.sum(np.all(pos[:, 0] == r.positions[i], axis=1))) for i in range(3)]
    assert hits[0] == 0 and sum(hits) == 4000
    # seeded, so deterministic; 3:1 within a binomial 5-sigma band (sigma ~ 27)
    assert abs(hits[2] - 3000) < 140


@pytest.mark.parametrize("count", [0, -1, 1.5, True])
def test_count_must_be_a_positive_integer(count) -> None:  # noqa: ANN001
    with pytest.raises(InputError, match="count"):
        draw_contacts([_region(9, 2)], count)


def test_an_empty_region_is_refused_naming_it() -> None:
    empty = RegionPoints(np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(InputError, match=r"\[1\] is empty"):
        draw_contacts([_region(10, 2), empty], 3)


def test_drawn_grasps_keep_the_examples_models() -> None:
    example = builtin_example("octahedron-8-hard")
    regions = [RegionPoints(example.positions[n : n + 1], example.normals[n : n + 1])
               for n in range(example.n_contacts)]
    grasps = draw_grasps(example, regions, 3, seed=0)
    assert len(grasps) == 3
    for g in grasps:
        assert g.models == example.models
        assert_allclose(g.positions, example.positions, atol=0)


def test_grasp_quality_agrees_with_the_lp_form() -> None:
    """Hull-based Q(C) against the LP of Definition 5 (independent of the hull)."""
    example = builtin_example("octahedron-8-hard")
    w, _, _ = example.extremes()
    for task in (gravity_task(), polytope_task(np.random.default_rng(11).normal(size=(5, 6)))):
        assert_allclose(grasp_quality(example, task), quality_lp(w, task.points), rtol=1e-7)


def test_a_flat_grasp_does_a_task_in_its_span() -> None:
    """Two opposed frictionless fingers: Q = 1 for the task [[1,0,...], [-0.5,0,...]]."""
    from exgrasp.core.contact import ContactModel
    from exgrasp.core.grasp import Grasp

    g = Grasp([[1.0, 0, 0], [-1.0, 0, 0]], [[1.0, 0, 0], [-1.0, 0, 0]],
              (ContactModel("frictionless", 0.0, 1),))
    task = polytope_task([[1.0, 0, 0, 0, 0, 0], [-0.5, 0, 0, 0, 0, 0]])
    assert grasp_quality(g, task) == pytest.approx(1.0, rel=1e-9)


def test_verify_report_counts_failures_against_the_guarantee() -> None:
    rep = VerifyReport(np.array([0.5, 0.2, 0.3]), 0.25)
    assert rep.failures == 1 and not rep.all_pass
    assert rep.minimum == 0.2 and rep.median == 0.3
    assert rep.to_dict() == {"count": 3, "guaranteed_quality": 0.25, "min": 0.2, "median": 0.3,
                             "failures": 1, "all_pass": False}
    example = builtin_example("octahedron-8-hard")
    task = gravity_task()
    q = grasp_quality(example, task)
    seen = []
    report = verify_grasps([example, example], task, q, progress=seen.append)
    assert seen == [1, 2] and report.all_pass
    assert_allclose(report.qualities, [q, q], rtol=0)

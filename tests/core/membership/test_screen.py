"""Screening facets and the cascade: they change the speed of the decisions, never a decision."""

import numpy as np

from exgrasp.core.family import Family
from exgrasp.core.membership.decide import decide_membership
from exgrasp.core.membership.screen import Screen, screening_facets
from exgrasp.core.task import ball_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import sample_surface
from exgrasp.regions import place_object


def test_screens_change_speed_not_decisions():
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

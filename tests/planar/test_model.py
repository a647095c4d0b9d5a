"""Planar models, grasps and tasks (:mod:`exgrasp.planar.model`): wrenches in (fx, fy, tau) and (fx, fy)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.formats.planar import planar_task
from exgrasp.planar.model import (
    PlanarContactModel,
    PlanarGrasp,
    planar_ball_task,
    planar_contact_wrenches,
    planar_example,
    planar_gravity_task,
    planar_rotation_task,
)


def test_planar_wrench_conventions():
    hard = PlanarContactModel("hard", 0.5)
    # contact on the right side of the origin, outward normal +x: pushes along -x
    w = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 1.0, 3)[0]
    # t = (-d_y, d_x) = (0, -1); edges d + mu t = (-1, -0.5), d - mu t = (-1, 0.5)
    assert_allclose(w[:, :2], [[-1.0, -0.5], [-1.0, 0.5]], atol=1e-15)
    # tau = rx fy - ry fx
    assert_allclose(w[:, 2], [0.1 * -0.5 - 0.02 * -1.0, 0.1 * 0.5 - 0.02 * -1.0], atol=1e-15)
    scaled = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 0.1, 3)[0]
    assert_allclose(scaled[:, 2], w[:, 2] / 0.1, rtol=1e-12)
    forces = planar_contact_wrenches([[0.1, 0.02]], [[1.0, 0.0]], hard, (0.0, 0.0), 1.0, 2)[0]
    assert_allclose(forces, w[:, :2], atol=1e-15)
    fl = planar_contact_wrenches([[0.0, 1.0]], [[0.0, 1.0]], PlanarContactModel("frictionless"),
                                 (0.5, 0.0), 1.0, 3)[0]
    assert_allclose(fl, [[0.0, -1.0, 0.5]], atol=1e-15)


def test_planar_grasp_offers_what_a_family_needs():
    g = planar_example("square-3-hard")
    w, owner, extreme = g.extremes()
    assert w.shape == (6, 3)
    assert owner.tolist() == [0, 0, 1, 1, 2, 2]
    assert extreme.tolist() == [0, 1, 0, 1, 0, 1]
    y = g.candidate_wrenches(1, g.positions[1:2], g.normals[1:2])
    assert_allclose(y[0], w[2:4], atol=1e-15)
    moved = g.translated([0.3, -0.2])
    assert_allclose(moved.extremes()[0], w, atol=1e-15)  # torques about the moved centre of mass
    with pytest.raises(InputError, match="soft"):
        PlanarContactModel("soft", 0.5)
    with pytest.raises(InputError, match="dim"):
        PlanarGrasp(g.positions, g.normals, g.models, dim=6)


def test_planar_quality_matches_the_lp():
    """Eq. 15 on the planar hull agrees with Definition 5 by linear programming."""
    g = planar_example("square-3-hard")
    for task in (planar_gravity_task(), planar_rotation_task(), planar_gravity_task(cone_deg=35.0)):
        fam = Family.build(g, task, "quality", 0.8)
        assert fam.hull.dim == 3 and fam.hull.force_closure
        assert_allclose(fam.example_quality, quality_lp(g.extremes()[0], task.points), rtol=1e-7)


def test_flat_examples_are_refused():
    """Four frictionless contacts pushing through the centre cannot twist: tau is missing."""
    a = np.radians([0.0, 90.0, 180.0, 270.0])
    nor = np.stack([np.cos(a), np.sin(a)], axis=1)
    g = PlanarGrasp(0.05 * nor, nor, (PlanarContactModel("frictionless"),), dim=3)
    with pytest.raises(DegenerateExampleError, match="tau"):
        Family.build(g, planar_ball_task(1.0, 3))


def test_planar_tasks():
    grav = planar_gravity_task(dim=3)
    half = math.radians(20.0)
    # from up turned -20 degrees to up turned +20 degrees
    assert_allclose(grav.points, [[math.sin(half), math.cos(half), 0], [-math.sin(half), math.cos(half), 0]],
                    atol=1e-15)
    rot = planar_rotation_task(steps=2, dim=2)
    assert rot.points.shape == (6, 2)
    # the last axis position is +x (up turned 90 degrees toward +x)
    assert_allclose(rot.points[-2:].mean(axis=0) / np.linalg.norm(rot.points[-2:].mean(axis=0)), [1, 0],
                    atol=1e-12)
    assert planar_task("ball", 2).dim == 2
    assert planar_task({"type": "polytope", "wrenches": [[0, 1, 0]]}, 3).points.shape == (1, 3)
    with pytest.raises(InputError, match="dim"):
        planar_task({"type": "ball", "dim": 3}, 2)
    with pytest.raises(InputError, match="up"):
        planar_task({"type": "gravity", "up": [0, 0, 1]}, 3)

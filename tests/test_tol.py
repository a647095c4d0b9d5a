"""exgrasp.tol: the one home of tolerances; each positive and finite, and the relations the code relies on."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from exgrasp.core.hull import wrench_scale
from exgrasp.tol import TOL, Tolerances

FIELDS = [f.name for f in dataclasses.fields(Tolerances)]
EPS = float(np.finfo(np.float64).eps)


@pytest.mark.parametrize("name", FIELDS)
def test_every_tolerance_is_a_positive_finite_float(name):
    value = getattr(TOL, name)
    assert isinstance(value, float) and math.isfinite(value) and value > 0, (name, value)


def test_tol_is_the_default_and_frozen():
    assert Tolerances() == TOL
    with pytest.raises(dataclasses.FrozenInstanceError):
        TOL.membership = 0.0  # type: ignore[misc]


def test_relative_tolerances_are_small_and_above_rounding():
    """Relative tolerances sit between the rounding of a 6-D dot product and the data's size."""
    for name in ("incidence", "membership", "facet_merge", "zero_offset", "rank", "lp",
                 "zero_facet_slack", "plane_distance", "touch", "plane_angle"):
        value = getattr(TOL, name)
        assert 100 * 6 * EPS < value <= 1e-5, (name, value)


def test_membership_threshold_is_below_what_it_guards():
    """The membership margin shrinks regions by far less than the facets are resolved."""
    assert TOL.membership < TOL.incidence
    assert TOL.membership < TOL.zero_offset


def test_merged_facets_are_within_the_incidence_check():
    """hull.py refuses a merged facet whose vertices drift more than incidence / 2: merging
    facets that differ by facet_merge must pass that check."""
    assert TOL.facet_merge <= 0.5 * TOL.incidence


def test_distances_on_the_object_are_ordered():
    """On the object < reported off it < refused (relative to the bounding-box diagonal)."""
    assert TOL.touch < TOL.surface_distance <= TOL.landing_on < TOL.landing_far < 1.0
    assert TOL.plane_distance < TOL.surface_distance


def test_angles_and_unit_normal_are_in_range():
    assert 0 < TOL.normal_angle_deg < 90  # 180 - angle must point into the object
    assert TOL.plane_angle < math.radians(TOL.normal_angle_deg)
    assert TOL.unit_normal < 0.01
    # the docstring's hand-typed normals pass without a warning
    for n in ([0.577, 0.577, 0.577], [0.5, 0.866, 0.0]):
        assert abs(np.linalg.norm(n) - 1.0) <= TOL.unit_normal


def test_closure_margin_is_a_fraction():
    assert 0 < TOL.closure_margin < 1


def test_wrench_scale_is_the_largest_row_norm_and_never_zero():
    """The scale the relative tolerances multiply: max row norm, 1 for nothing or only zeros."""
    w = np.array([[3.0, 4.0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1.0]])
    assert wrench_scale(w) == 5.0
    assert wrench_scale(np.zeros((4, 6))) == 1.0
    assert wrench_scale(np.zeros((0, 6))) == 1.0
    rng = np.random.default_rng(0)
    x = rng.normal(size=(20, 6))
    for factor in (1e-6, 1.0, 1e6):  # scales with the data, so tolerances follow the units
        assert wrench_scale(factor * x) == pytest.approx(factor * wrench_scale(x), rel=1e-15)

"""The fast Qhull attempt (``Q0``, issue 14) gives the hull the exact ``Qx`` run gives, or is dropped."""

from __future__ import annotations

import numpy as np
import pytest

import exgrasp.core.hull as hull_module
from exgrasp.core.hull import hull_halfspaces
from exgrasp.mesh.examples import builtin_example
from tests.helpers import random_example


def _same_facets(one, other, atol=1e-9):
    """Every facet (normal, offset) of each hull is within ``atol`` of one of the other's."""
    a = np.hstack([one[0], one[1][:, None]])
    b = np.hstack([other[0], other[1][:, None]])
    d = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)
    return len(a) == len(b) and d.min(axis=1).max() <= atol and d.min(axis=0).max() <= atol


@pytest.mark.parametrize("seed", range(6))
def test_fast_options_give_the_exact_hull(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    g = random_example(rng, ["sphere", "box", "cylinder"][seed % 3], int(rng.integers(3, 7)))
    w = g.extremes()[0]
    fast = hull_halfspaces(w)
    monkeypatch.setattr(hull_module, "_FAST_OPTIONS", "Qx")  # the exact run only
    exact = hull_halfspaces(w)
    assert _same_facets(fast, exact)


def test_a_fast_hull_that_fails_certification_is_replaced(monkeypatch):
    w = builtin_example("octahedron-8-hard").extremes()[0]
    want = hull_halfspaces(w)
    real = hull_module._certified_facets
    seen = []

    def first_fails(hull, *args, **kwargs):
        seen.append(hull)
        return "refused for the test" if len(seen) == 1 else real(hull, *args, **kwargs)

    monkeypatch.setattr(hull_module, "_certified_facets", first_fails)
    got = hull_halfspaces(w)
    assert len(seen) == 2  # the Q0 hull was refused, the Qx one certified and used
    assert _same_facets(got, want)

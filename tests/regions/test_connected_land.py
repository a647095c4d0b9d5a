"""Landing by bounding-sphere pruning gives the closest points of the full search."""

import numpy as np
import pytest

from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_points
from exgrasp.regions.connected import land


@pytest.mark.parametrize("name", ["mug", "bowl", "octahedron", "cylinder"])
def test_landing_equals_the_search_over_every_triangle(name):
    obj = builtin_object(name)
    rng = np.random.default_rng(len(name))
    lo, hi = obj.bounds
    # points inside, on and just off the surface (landing refuses only far ones)
    pts = np.vstack([lo + rng.uniform(-0.01, 1.01, size=(40, 3)) * (hi - lo),
                     obj.vertices[rng.choice(len(obj.vertices), 5)]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)


@pytest.mark.parametrize("offset", [1e3, -2.5e4])
def test_landing_far_from_the_origin_keeps_every_triangle_that_can_win(offset):
    """The bounds come from ``|a|^2 - 2 a.c + |c|^2``, which cancels badly far from the
    origin; widened by its rounding bound, it must still keep the winning triangle."""
    from exgrasp.mesh.objects import ObjectMesh

    base = builtin_object("mug")
    shift = offset * np.array([1.0, -0.5, 0.3])
    obj = ObjectMesh(base.vertices + shift, base.faces, "mug shifted", base.center_of_mass + shift,
                     base.watertight)
    rng = np.random.default_rng(7)
    lo, hi = obj.bounds
    pts = np.vstack([lo + rng.uniform(-0.01, 1.01, size=(40, 3)) * (hi - lo),
                     obj.vertices[rng.choice(len(obj.vertices), 5)]])
    got = land(pts, obj)
    want, dist, _ = closest_points(obj.vertices, obj.faces, pts)
    np.testing.assert_array_equal(got.points, want)
    np.testing.assert_array_equal(got.distance, dist)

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

"""Issue 11 item 12: the vectorised rasteriser gives the z-buffer a brute-force scan gives."""

from __future__ import annotations

import numpy as np
import pytest

from exgrasp.pictures.render import rasterize


def _brute_force(screen: np.ndarray, depth: np.ndarray, width: int, height: int):
    """Every pixel centre against every triangle, barycentrics by cross products (no shared code)."""
    ys, xs = np.mgrid[0:height, 0:width]
    p = np.stack([xs + 0.5, ys + 0.5], axis=-1).reshape(-1, 2)
    best = np.full(len(p), np.inf)
    second = np.full(len(p), np.inf)
    owner = np.full(len(p), -1)
    for t, (tri, z) in enumerate(zip(screen, depth, strict=True)):
        a, b, c = tri

        def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
            return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

        total = cross(b - a, c - a)
        if abs(total) <= 1e-12:
            continue
        l0 = cross(c - b, p - b) / total
        l1 = cross(a - c, p - c) / total
        l2 = 1.0 - l0 - l1
        inside = (l0 >= -1e-9) & (l1 >= -1e-9) & (l2 >= -1e-9)
        zz = l0 * z[0] + l1 * z[1] + l2 * z[2]
        nearer = inside & (zz < best)
        second = np.where(nearer, best, np.where(inside, np.minimum(second, zz), second))
        best = np.where(nearer, zz, best)
        owner = np.where(nearer, t, owner)
    return best.reshape(height, width), owner.reshape(height, width), second.reshape(height, width)


@pytest.mark.parametrize("seed", range(6))
def test_item12_vectorised_rasteriser_matches_a_brute_force_scan(seed: int) -> None:
    rng = np.random.default_rng(seed)
    width, height = 61, 47
    n = 300
    centres = rng.uniform([-5, -5], [width + 5, height + 5], size=(n, 1, 2))
    # small, thin, one-pixel and large triangles (boxes from under 1 to over 40 pixels)
    sizes = rng.choice([0.4, 1.5, 4.0, 12.0, 45.0], size=(n, 1, 1))
    screen = centres + sizes * rng.normal(size=(n, 3, 2))
    depth = rng.uniform(0.0, 10.0, size=(n, 3))
    zbuf, ids, _ = rasterize(screen, depth, width, height)
    best, owner, second = _brute_force(screen, depth, width, height)
    covered = np.isfinite(best)
    assert np.array_equal(np.isfinite(zbuf), covered)
    np.testing.assert_allclose(zbuf[covered], best[covered], rtol=1e-5, atol=1e-5)  # float32 buffer
    clear = covered & (second - best > 1e-6)  # no near tie between two triangles
    assert clear.sum() > 0.3 * covered.sum()
    assert np.array_equal(ids[clear], owner[clear])
    assert np.all(ids[~covered] == -1)

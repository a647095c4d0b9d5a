"""The reported Q's contact subset (``quality_subset``): certified contacts kept, only near
duplicates of one link left out, so Q on it is a lower bound on Q of all contacts."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.hands.certify import QUALITY_MERGE, QUALITY_MERGE_COS, quality_subset  # noqa: E402
from exgrasp.hands.scene import Contacts  # noqa: E402


def _contacts(rng: np.random.Generator, n: int) -> Contacts:
    links = tuple(rng.choice(["palm", "index_tip", "thumb_tip"], size=n).tolist())
    pts = rng.normal(scale=0.004, size=(n, 3))
    nrm = rng.normal(size=(n, 3)) * 0.3 + np.array([0.0, 0.0, 1.0])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    dist = rng.uniform(-8e-4, 1e-4, n)
    return Contacts(links, pts, nrm, dist, pts + nrm * dist[:, None], np.zeros(n, dtype=np.int64))


@pytest.mark.parametrize("seed", range(20))
def test_subset_keeps_the_certified_and_drops_only_near_duplicates(seed):
    rng = np.random.default_rng(seed)
    c = _contacts(rng, int(rng.integers(1, 30)))
    first = rng.choice(len(c), size=min(3, len(c)), replace=False)
    kept = quality_subset(c, first)
    assert set(first.tolist()) <= set(kept.tolist())
    assert np.all(np.diff(kept) > 0) and kept.min() >= 0 and kept.max() < len(c)
    for i in sorted(set(range(len(c))) - set(kept.tolist())):
        same = [k for k in kept if c.links[k] == c.links[i]]
        near = np.linalg.norm(c.points[same] - c.points[i], axis=1) < QUALITY_MERGE
        alike = c.normals[same] @ c.normals[i] > QUALITY_MERGE_COS
        assert np.any(near & alike), f"contact {i} dropped with no kept near-duplicate"


def test_distinct_links_are_never_merged():
    pts = np.zeros((2, 3))
    nrm = np.tile([0.0, 0.0, 1.0], (2, 1))
    c = Contacts(("palm", "index_tip"), pts, nrm, np.zeros(2), pts, np.zeros(2, dtype=np.int64))
    np.testing.assert_array_equal(quality_subset(c, np.array([0])), [0, 1])


def test_duplicate_of_one_link_is_dropped():
    pts = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [0.02, 0.0, 0.0]])
    nrm = np.tile([0.0, 0.0, 1.0], (3, 1))
    c = Contacts(("palm",) * 3, pts, nrm, np.array([-1e-4, -2e-4, 0.0]), pts,
                 np.zeros(3, dtype=np.int64))
    np.testing.assert_array_equal(quality_subset(c, np.array([0])), [0, 2])

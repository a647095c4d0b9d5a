"""Certifying hand grasps (:mod:`exgrasp.hands.certify`).

The reported Q's contact subset (``quality_subset``): certified contacts kept, only near
duplicates of one link left out, so Q on it is a lower bound on Q of all contacts. The
certificate itself is checked against the independent LP of Definition 5 (``quality_lp``,
HiGHS) and the vertex bound against the family's LP margin.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.core.family import Family  # noqa: E402
from exgrasp.core.quality import quality_lp  # noqa: E402
from exgrasp.core.task import gravity_task  # noqa: E402
from exgrasp.hands.certify import (  # noqa: E402
    QUALITY_MERGE_COS,
    Certificate,
    certify,
    contact_wrench_set,
    quality_subset,
    vertex_margin,
)
from exgrasp.hands.scene import Contacts  # noqa: E402
from exgrasp.tol import PHYSICS  # noqa: E402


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
        near = np.linalg.norm(c.points[same] - c.points[i], axis=1) < PHYSICS.quality_merge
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


@pytest.fixture(scope="module")
def power(cylinder_example):
    """The power example's family (gravity, a polytope task) and its contacts as MuJoCo would
    report them: each example contact, touching (distance 0), on its own link."""
    g = cylinder_example.grasp
    fam = Family.build(g, gravity_task(), "quality", 0.3)
    n = g.n_contacts
    contacts = Contacts(g.links, g.positions.copy(), g.normals.copy(), np.zeros(n), g.positions.copy(),
                        np.zeros(n, dtype=np.int64))
    return fam, g.links, contacts


def _with(c: Contacts, **over) -> Contacts:
    f = {"links": c.links, "points": c.points, "normals": c.normals, "distances": c.distances,
         "hand_points": c.hand_points, "geoms": c.geoms}
    f.update(over)
    return Contacts(**f)


def test_the_example_s_own_contacts_are_certified_and_q_matches_the_lp(power) -> None:
    fam, links, contacts = power
    cert = certify(fam, links, contacts, exact_quality=True)
    assert isinstance(cert, Certificate), cert
    np.testing.assert_array_equal(cert.chosen, np.arange(len(links)))  # each contact in its region
    assert (cert.margins >= 0).all()
    # Q(C) by the LP of Definition 5 on the same wrench set, and the guarantee
    w = contact_wrench_set(fam, links, contacts)
    assert w.shape == (sum(m.edges for m in fam.example.models), 6)
    q_lp = quality_lp(w, fam.task.points)
    np.testing.assert_allclose(cert.quality, q_lp, rtol=1e-6)
    np.testing.assert_allclose(cert.quality, fam.example_quality, rtol=1e-6)
    assert cert.quality >= cert.guaranteed * (1 - 1e-9)
    np.testing.assert_allclose(cert.guaranteed, fam.guaranteed_quality, rtol=0)


def test_extra_touching_contacts_only_add_wrenches(power) -> None:
    """A near-duplicate of contact 0 on its link: certified the same, Q on the subset <= Q of all."""
    fam, links, c = power
    dup = _with(c, links=(*c.links, c.links[0]), points=np.vstack([c.points, c.points[:1] + 1e-3]),
                normals=np.vstack([c.normals, c.normals[:1]]), distances=np.append(c.distances, -1e-4),
                hand_points=np.vstack([c.hand_points, c.points[:1]]), geoms=np.append(c.geoms, 0))
    sub = certify(fam, links, dup)
    full = certify(fam, links, dup, exact_quality=True)
    assert isinstance(sub, Certificate) and isinstance(full, Certificate)
    assert sub.quality <= full.quality * (1 + 1e-9) and sub.quality >= sub.guaranteed * (1 - 1e-9)
    np.testing.assert_allclose(full.quality, quality_lp(contact_wrench_set(fam, links, dup),
                                                        fam.task.points), rtol=1e-6)


def test_no_certificate_says_why(power) -> None:
    fam, links, c = power
    far = c.distances.copy()
    far[1] = 2 * PHYSICS.touch  # not touching
    assert certify(fam, links, _with(c, distances=far)) == "a labelled link does not touch"
    flipped = c.normals.copy()
    flipped[2] = -flipped[2]  # pulls instead of pushing
    assert certify(fam, links, _with(c, normals=flipped)) == "a contact lies outside its region"


@pytest.mark.parametrize("seed", range(3))
def test_vertex_margin_never_exceeds_the_lp_margin(power, seed) -> None:
    fam, _, c = power
    rng = np.random.default_rng(seed)
    acc = fam.acceptance
    for n in range(fam.n_contacts):
        pos = c.points[n] + rng.normal(scale=0.004, size=(6, 3))
        nor = c.normals[n] + rng.normal(scale=0.1, size=(6, 3))
        nor /= np.linalg.norm(nor, axis=1, keepdims=True)
        y = fam.candidate_wrenches(n, pos, nor)
        lp = fam.margin(n, y)
        for k in range(len(y)):
            assert vertex_margin(fam, n, y[k], acc) <= lp[k] + 1e-9 * fam.hull.scale

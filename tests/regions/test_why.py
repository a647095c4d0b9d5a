"""Why a region is empty (:mod:`exgrasp.regions.why`): each sentence checked against the
quantities it states, recomputed here on all candidates at once (no chunks)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.core.task import ball_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.why import NEAREST, empty_reason, empty_reasons

MISSED = re.compile(r"no candidate's wrench(?P<among>.*?) reaches (?P<k>\d+) of the (?P<u>\d+) hull facets .*"
                    r"facet (?P<h>\d+) is missed by (?P<by>[0-9.e+-]+) \((?P<rel>[0-9.e+-]+) of the wrench "
                    r"scale\) by the best candidate; the nearest candidate normal is (?P<deg>\d+) deg")
APART = re.compile(r"every needed facet is reached by some candidate(?P<among>.*?), but none reaches all "
                   r"(?P<u>\d+) at once: the best candidate misses facet (?P<h>\d+) by (?P<by>[0-9.e+-]+) "
                   r"\((?P<rel>[0-9.e+-]+) of the wrench scale\); the nearest candidate normal is "
                   r"(?P<deg>\d+) deg")
MIXTURE = re.compile(r"the best candidate(?P<among>.*?) reaches each of the (?P<u>\d+) needed facets with "
                     r"some extreme, but no mixture .*; the nearest candidate normal is (?P<deg>\d+) deg")


@pytest.fixture(scope="module")
def octa_on_mug():
    """The octahedron's 8-contact grasp on the mug: every region is empty."""
    fam = Family.build(builtin_example("octahedron-8-hard"), ball_task(), "quality", 0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        regions = compute_regions(fam, builtin_object("mug"), samples=400, seed=0)
    assert regions.empty == list(range(8))
    return fam, regions


def _expected(fam: Family, n: int, pos: np.ndarray, nor: np.ndarray) -> dict:
    """The quantities the sentence states, from their definitions (module docstring)."""
    union, _ = fam.constraints(n)
    y = fam.candidate_wrenches(n, pos, nor)  # (S, L, D)
    s = np.einsum("sld,hd->slh", y, fam.hull.normals[union]).max(axis=1) - fam.acceptance[union]
    reach = s.max(axis=0)
    per_c = (-s).max(axis=1)
    best = int(np.argmin(per_c))
    deg = np.degrees(np.arccos(np.clip((nor @ fam.example.normals[n]).max(), -1, 1)))
    return {"union": union, "reach": reach, "missed": np.flatnonzero(reach < 0),
            "worst": float(per_c[best]), "worst_facet": int(union[int(np.argmax(-s[best]))]),
            "deg": deg, "scale": fam.hull.scale}


def _check(text: str, want: dict) -> str:
    """Which form the sentence takes, after checking every number it states."""
    assert round(want["deg"]) == int(re.search(r"(\d+) deg from the example's$", text).group(1))
    if m := MISSED.match(text):
        h = int(np.argmin(want["reach"]))
        assert int(m["k"]) == len(want["missed"]) > 0 and int(m["u"]) == len(want["union"])
        assert int(m["h"]) == int(want["union"][h])
        assert_allclose(float(m["by"]), -want["reach"][h], rtol=5e-3)
        assert_allclose(float(m["rel"]), -want["reach"][h] / want["scale"], rtol=5e-2)
        return "missed"
    if m := APART.match(text):
        assert len(want["missed"]) == 0 and want["worst"] > 0 and int(m["u"]) == len(want["union"])
        assert int(m["h"]) == want["worst_facet"]
        assert_allclose(float(m["by"]), want["worst"], rtol=5e-3)
        return "apart"
    m = MIXTURE.match(text)
    assert m, text
    assert len(want["missed"]) == 0 and want["worst"] <= 0 and int(m["u"]) == len(want["union"])
    return "mixture"


def test_empty_reasons_state_what_the_candidates_reach(octa_on_mug) -> None:
    fam, regions = octa_on_mug
    reasons = empty_reasons(regions)
    assert sorted(reasons) == regions.empty
    forms = set()
    for n, text in reasons.items():
        assert "\n" not in text
        forms.add(_check(text, _expected(fam, n, regions.positions, regions.normals)))
    assert forms >= {"apart", "mixture"}  # both forms occur in this case (checked above)
    # none of the candidates is a member: the sentences explain real empties
    for n in reasons:
        assert not fam.contains(n, regions.positions, regions.normals).any()


def test_candidates_facing_away_miss_facets(octa_on_mug) -> None:
    """One candidate at the example's contact with its normal flipped (it would pull, not push)."""
    fam, _ = octa_on_mug
    ex = fam.example
    for n in range(ex.n_contacts):
        pos, nor = ex.positions[n : n + 1], -ex.normals[n : n + 1]
        text = empty_reason(fam, n, pos, nor)
        assert _check(text, _expected(fam, n, pos, nor)) == "missed"
        assert "(of the" not in text and text.endswith("180 deg from the example's")


def test_only_the_nearest_candidates_are_examined(octa_on_mug) -> None:
    fam, regions = octa_on_mug
    nearest = 50
    keep = np.argsort(-(regions.normals @ fam.example.normals[0]), kind="stable")[:nearest]
    text = empty_reason(fam, 0, regions.positions, regions.normals, nearest=nearest)
    assert f"(of the {nearest} candidates whose normals are nearest the example's)" in text
    _check(text, _expected(fam, 0, regions.positions[keep], regions.normals[keep]))
    assert NEAREST == 2000 and len(regions.positions) < NEAREST
    assert "(of the" not in empty_reason(fam, 0, regions.positions, regions.normals)


def test_no_candidates_and_no_empty_regions() -> None:
    fam = Family.build(builtin_example("octahedron-8-hard"), ball_task(), "quality", 0.5)
    assert (empty_reason(fam, 0, np.zeros((0, 3)), np.zeros((0, 3)))
            == "there are no candidate contacts on the object")
    regions = compute_regions(fam, builtin_object("octahedron"), samples=400, seed=0)
    assert regions.empty == [] and empty_reasons(regions) == {}

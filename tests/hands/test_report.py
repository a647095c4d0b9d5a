"""The handgrasps.json document (:mod:`exgrasp.hands.report`): entries from certificates, the summary."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.hands.certify import Certificate  # noqa: E402
from exgrasp.hands.fit import FitResult, HandGrasp  # noqa: E402
from exgrasp.hands.report import HANDGRASPS_FORMAT, grasp_entry, handgrasps_to_dict  # noqa: E402
from exgrasp.hands.scene import Contacts, Pose  # noqa: E402


def _grasp(margins, kept=None) -> HandGrasp:
    pts = np.array([[0.0, 0, 0.03], [0.01, 0, 0.03], [0.02, 0, 0.03]])
    nor = np.tile([0.0, 0, 1], (3, 1))
    contacts = Contacts(("palm", "index_distal", "palm"), pts, nor, np.array([-1e-4, 0.0, -2e-4]),
                        pts, np.zeros(3, dtype=np.int64))
    cert = Certificate(np.array([2, 1]), np.array(margins), contacts, 0.25, 0.125, kept)
    return HandGrasp(Pose((0.0, 0.0, 0.1), (1.0, 0.0, 0.0, 0.0)), {"index_mcp": 0.5}, cert, 2e-4,
                     ik=None, simulation={"success": True})


def test_grasp_entry_names_the_region_and_margin_of_each_certified_contact() -> None:
    e = grasp_entry(_grasp([0.5, np.inf], kept=np.array([1, 2])))
    assert [c["region"] for c in e["contacts"]] == [None, 1, 0]
    assert [c["margin"] for c in e["contacts"]] == [None, None, 0.5]  # an infinite margin: null
    assert [c["in_quality"] for c in e["contacts"]] == [False, True, True]
    assert [c["link"] for c in e["contacts"]] == ["palm", "index_distal", "palm"]
    assert_allclose([c["distance"] for c in e["contacts"]], [-1e-4, 0.0, -2e-4], rtol=0)
    assert (e["certified_quality"], e["quality"], e["penetration"]) == (0.125, 0.25, 2e-4)
    assert e["wrist"] == {"position": [0.0, 0.0, 0.1], "quaternion": [1.0, 0.0, 0.0, 0.0]}
    assert e["joints"] == {"index_mcp": 0.5} and e["simulation"] == {"success": True}
    assert all(c["in_quality"] for c in grasp_entry(_grasp([0.5, 0.1]))["contacts"])  # kept None: all
    json.dumps(e, allow_nan=False)


def test_document_summary_and_object_frame() -> None:
    result = FitResult((_grasp([0.5, 0.1]),), requested=3, tried=9, rejected={"ik": 5, "outside": 3},
                       timings={"ik": 1.5})
    doc = handgrasps_to_dict(result, "builtin:exhand", {"source": "builtin:cylinder"},
                             np.array([0.001, 0.0, -0.002]), 0.125)
    assert doc["format"] == HANDGRASPS_FORMAT == "exgrasp.handgrasps/1"
    assert doc["object"] == {"source": "builtin:cylinder", "to_mesh": [0.001, 0.0, -0.002]}
    assert doc["summary"] == {"requested": 3, "found": 1, "tried": 9,
                              "rejected": {"ik": 5, "outside": 3}, "timings": {"ik": 1.5}}
    assert doc["guaranteed_quality"] == 0.125 and len(doc["grasps"]) == 1


def test_a_fitted_document_is_consistent(fitted, exhand) -> None:
    """The real hand fit's file: one contact per region with a margin >= 0, Q above the guarantee."""
    _, doc = fitted
    assert doc["format"] == HANDGRASPS_FORMAT and doc["hand"] == "builtin:exhand"
    assert len(doc["object"]["to_mesh"]) == 3
    gq = doc["guaranteed_quality"]
    n_regions = None
    for g in doc["grasps"]:
        regions = [c["region"] for c in g["contacts"] if c["region"] is not None]
        n_regions = n_regions or len(regions)
        assert sorted(regions) == list(range(n_regions))
        for c in g["contacts"]:
            if c["region"] is None:
                assert c["margin"] is None
            else:
                assert c["margin"] >= 0 and c["in_quality"]
            assert_allclose(np.linalg.norm(c["normal"]), 1.0, rtol=1e-9)
        assert g["certified_quality"] == gq and g["quality"] >= gq * (1 - 1e-9)
        assert_allclose(np.linalg.norm(g["wrist"]["quaternion"]), 1.0, rtol=1e-9)
        assert set(g["joints"]) == set(exhand.joint_names)

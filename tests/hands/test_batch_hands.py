"""Hand jobs in a batch manifest (issue 13): regions + hand fit per job, local engine, small K."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest

import exgrasp.apps.batch as B
from exgrasp.apps.batch.summary import read_summary
from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.errors import InputError
from exgrasp.regions.file import load_regions

COUNT = 2


def _manifest(folder, example, **hand) -> str:
    doc = {"format": "exgrasp.batch/1",
           "defaults": {"task": "gravity", "beta": 0.3, "samples": 3000, "seed": 5},
           "jobs": [{"example": str(example), "object": "builtin:cylinder",
                     "hand": {"model": "builtin:exhand", "count": COUNT, "tries": 40, **hand}},
                    {"example": str(example), "object": "builtin:cylinder"}]}
    path = folder / "manifest.json"
    path.write_text(json.dumps(doc))
    return str(path)


@pytest.fixture(scope="module")
def example_file(tmp_path_factory, cylinder_example):
    from exgrasp.io import dumps, grasp_to_dict

    path = tmp_path_factory.mktemp("bex") / "example.json"
    path.write_text(dumps(grasp_to_dict(cylinder_example.grasp)))
    return path


@pytest.fixture(scope="module")
def batch_run(tmp_path_factory, example_file):
    folder = tmp_path_factory.mktemp("bhands")
    manifest = _manifest(folder, example_file)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = B.run_batch(manifest, folder / "out", workers=1, engine="local")
    return manifest, folder / "out", report


def test_hand_job_writes_certified_handgrasps_and_summary_columns(batch_run):
    manifest, out, report = batch_run
    assert (report.total, report.ok, report.failed) == (2, 2, 0)
    rows = {r["job"]: r for r in read_summary(out / "summary.csv")}
    jobs = B.load_manifest(manifest).jobs
    hand_job, plain_job = jobs
    assert hand_job.hand is not None and plain_job.hand is None
    plain = rows[plain_job.id]
    assert (plain["hand"], plain["found"], plain["tried"], plain["certified"], plain["held"]) == (
        "", None, None, None, None)
    assert not os.path.exists(out / "jobs" / plain_job.id / "handgrasps.json")
    row = rows[hand_job.id]
    doc = json.loads((out / "jobs" / hand_job.id / "handgrasps.json").read_text())
    assert row["hand"] == "builtin:exhand"
    assert row["found"] == len(doc["grasps"]) == COUNT  # seeded: the cylinder case is reachable
    assert row["tried"] == doc["summary"]["tried"] >= COUNT
    assert row["certified"] == row["found"]
    assert row["held"] == sum(g["simulation"]["success"] for g in doc["grasps"])
    # every returned grasp certified, checked by the LP of Definition 5 (not the membership code)
    rf = load_regions(str(out / "jobs" / hand_job.id / "regions.json"))
    beta_q = rf.beta * quality_lp(rf.example.extremes()[0], rf.task.points)
    assert doc["guaranteed_quality"] == pytest.approx(beta_q, rel=1e-6)
    family = Family.build(rf.example, rf.task, rf.goal, rf.beta)
    for g in doc["grasps"]:
        chosen = sorted((c for c in g["contacts"] if c["region"] is not None), key=lambda c: c["region"])
        assert [c["region"] for c in chosen] == list(range(family.example.n_contacts))
        w = rf.example.with_contacts(np.array([c["point"] for c in chosen]),
                                     np.array([c["normal"] for c in chosen])).extremes()[0]
        assert quality_lp(w, rf.task.points) >= beta_q * (1 - 1e-7)
        assert g["penetration"] <= 1e-3


def test_hand_job_is_resumed_and_a_changed_hand_part_is_a_new_job(batch_run, example_file, tmp_path):
    manifest, out, _ = batch_run
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = B.run_batch(manifest, out, workers=1, engine="local", resume=True)
    assert (again.resumed, again.ok, again.failed) == (2, 2, 0)
    ids = [j.id for j in B.load_manifest(manifest).jobs]
    other = [j.id for j in B.load_manifest(_manifest(tmp_path, example_file, count=3)).jobs]
    assert other[0] != ids[0] and other[1] == ids[1]  # the regions-only job keeps its id


def test_hand_job_with_a_missing_result_file_is_not_resumed(batch_run, tmp_path):
    import shutil

    manifest, out, _ = batch_run
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    hand_job = B.load_manifest(manifest).jobs[0]
    os.unlink(copy / "jobs" / hand_job.id / "handgrasps.json")
    from exgrasp.apps.batch.summary import check_result

    assert check_result(hand_job, str(copy / "jobs" / hand_job.id)) is None
    assert check_result(hand_job, str(out / "jobs" / hand_job.id)) is not None


@pytest.mark.parametrize("hand,match", [
    ({"model": "no/such/hand.urdf"}, r"jobs\[0\]\.hand\.model.*no/such/hand\.urdf"),
    ({"model": "builtin:nohand"}, r"jobs\[0\]\.hand\.model.*builtin:nohand"),
    ({"model": "builtin:exhand", "count": 0}, r"jobs\[0\]\.hand\.count"),
    ({"model": "builtin:exhand", "simulate": "yes"}, r"jobs\[0\]\.hand\.simulate"),
    ({"model": "builtin:exhand", "speed": 1}, r"jobs\[0\]\.hand\.speed"),
])
def test_bad_hand_part_is_one_line_naming_the_field(tmp_path, example_file, hand, match):
    doc = {"format": "exgrasp.batch/1",
           "jobs": [{"example": str(example_file), "object": "builtin:cylinder", "hand": hand}]}
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=match) as err:
        B.load_manifest(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_product_hands_axis(tmp_path, example_file):
    doc = {"format": "exgrasp.batch/1",
           "product": {"objects": ["builtin:cylinder", "builtin:box"], "examples": [str(example_file)],
                       "hands": ["builtin:exhand", {"model": "builtin:exhand", "count": 3}]}}
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    jobs = B.load_manifest(path).jobs
    assert len(jobs) == 4 and len({j.id for j in jobs}) == 4
    assert sorted(j.hand["count"] for j in jobs) == [3, 3, 10, 10]

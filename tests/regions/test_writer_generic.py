"""One writer and reader for both regions files (issue 10): ``exgrasp.regions/1`` and
``exgrasp.regions2d/1`` share their provenance, family, run and contact blocks, and the
planar reader uses the 3-D field validators.

``tests/data/regions/`` holds files written by exgrasp before this change (main at
af82e36): ``octahedron-sample.regions.json`` (octahedron-8-hard, gravity, quality 0.8,
sample, 80 samples, seed 3) and ``square-3-hard.regions2d.json`` (square-3-hard, planar
gravity, quality 0.8, 200 samples on the square). They must load, and what is written
today must have their layout, key for key.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.core.task import gravity_task
from exgrasp.errors import InputError
from exgrasp.formats.jsonfile import dumps
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.planar.model import planar_example, planar_gravity_task
from exgrasp.planar.outline import builtin_outline
from exgrasp.regions import compute_regions
from exgrasp.regions.file import (
    MEMBERSHIP_FIELDS,
    PLANAR_MEMBERSHIP_FIELDS,
    contact_head,
    family_fields,
    input_provenance,
    load_regions,
    membership_fields,
    regions_from_dict,
    regions_to_dict,
)
from exgrasp.regions.planar import (
    compute_planar_regions,
    load_planar_regions,
    planar_regions_from_dict,
    planar_regions_to_dict,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "regions"
OLD_3D = DATA / "octahedron-sample.regions.json"
OLD_2D = DATA / "square-3-hard.regions2d.json"
RUN_DEPENDENT = {"timings", "versions", "exgrasp_version", "tolerances"}
"""Left out of the comparisons: what the run, the machine and ``tol.py`` (which may gain
tolerances) decide."""
HOW_DECIDED = {"membership"}
"""Counters of how candidates were decided (speed work may change them, never the decisions):
their layout is compared, not their values."""


@pytest.fixture(scope="module")
def spatial():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    return compute_regions(fam, builtin_object("octahedron"), method="sample", samples=80, seed=3)


@pytest.fixture(scope="module")
def planar():
    fam = Family.build(planar_example("square-3-hard"), planar_gravity_task(), "quality", 0.8)
    return compute_planar_regions(fam, builtin_outline("square"), 200)


def _layout(doc, path=""):
    """Every key path in document order (lists: their first item), run-dependent ones left out."""
    out = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            if k in RUN_DEPENDENT:
                continue
            out.append(f"{path}.{k}")
            out.extend(_layout(v, f"{path}.{k}"))
    elif isinstance(doc, list) and doc and isinstance(doc[0], (dict, list)):
        out.extend(_layout(doc[0], f"{path}[]"))
    return out


def _numbers_close(new, old, where=""):
    if isinstance(old, dict):
        for k in old:
            if k not in RUN_DEPENDENT | HOW_DECIDED:
                _numbers_close(new[k], old[k], f"{where}.{k}")
    elif isinstance(old, list):
        assert len(new) == len(old), where
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            _numbers_close(a, b, f"{where}[{i}]")
    elif isinstance(old, float):
        assert new == pytest.approx(old, rel=1e-9, abs=1e-12), where
    else:
        assert new == old, where


def test_old_3d_file_loads():
    doc = json.loads(OLD_3D.read_text())
    rf = load_regions(str(OLD_3D))
    assert rf.goal == "quality" and rf.beta == 0.8
    assert rf.guaranteed_quality == doc["guaranteed_quality"]
    assert len(rf.regions) == 8
    for r, c in zip(rf.regions, doc["contacts"], strict=True):
        rows = np.array(c["samples"]).reshape(-1, 6)
        assert_allclose(r.positions, rows[:, :3], atol=0)
        assert_allclose(r.normals, rows[:, 3:], rtol=1e-15, atol=1e-15)


def test_old_planar_file_loads():
    doc = json.loads(OLD_2D.read_text())
    rf = load_planar_regions(str(OLD_2D))
    assert rf.goal == "quality" and rf.beta == 0.8 and rf.example.dim == 3
    assert rf.example_quality == doc["example_quality"]
    for r, a, c in zip(rf.regions, rf.arcs, doc["contacts"], strict=True):
        rows = np.array(c["samples"])
        assert_allclose(r.positions, rows[:, :2], atol=0)
        assert_allclose(r.normals, rows[:, 2:4], rtol=1e-12, atol=1e-12)
        assert_allclose(np.linalg.norm(r.normals, axis=1), 1.0, rtol=1e-15)
        assert_allclose(a, [[x["start"], x["length"]] for x in c["arcs"]], atol=0)


def test_3d_file_written_today_has_the_old_layout_and_values(spatial):
    old = json.loads(OLD_3D.read_text())
    new = json.loads(dumps(regions_to_dict(spatial, example_source="builtin:octahedron-8-hard",
                                           task_source="gravity", object_source="builtin:octahedron")))
    assert _layout(new) == _layout(old)
    _numbers_close(new, old)


def test_planar_file_written_today_has_the_old_layout_and_values(planar):
    old = json.loads(OLD_2D.read_text())
    new = json.loads(dumps(planar_regions_to_dict(planar, example_source="builtin:square-3-hard",
                                                  task_source="gravity",
                                                  object_source="builtin:square")))
    assert _layout(new) == _layout(old)
    _numbers_close(new, old)


def test_both_files_write_the_shared_blocks_the_same_way(spatial, planar):
    doc3 = regions_to_dict(spatial)
    doc2 = planar_regions_to_dict(planar)
    for doc, regions, eps in ((doc3, spatial, False), (doc2, planar, True)):
        block = family_fields(regions.family, doc["example"], epsilon=eps)
        assert {k: doc[k] for k in block} == block
        assert list(block) == [k for k in doc if k in block]  # same order in the file
    assert list(doc3["membership"]) == list(MEMBERSHIP_FIELDS)
    assert list(doc2["membership"]) == list(PLANAR_MEMBERSHIP_FIELDS)
    assert doc2["membership"] == membership_fields(planar.stats, PLANAR_MEMBERSHIP_FIELDS)
    shared = input_provenance("", "", "builtin:square", object_name=False)
    assert {k: v for k, v in doc2["provenance"].items() if k != "exgrasp_version"} == {
        k: v for k, v in shared.items() if k != "exgrasp_version"}
    planar_keys = list(doc2["provenance"])
    assert planar_keys == [k for k in doc3["provenance"] if k in planar_keys]  # a subset, in order
    assert doc3["contacts"][0].items() >= contact_head(0, "area", spatial.areas[0],
                                                       spatial.fractions[0]).items()
    assert list(doc2["contacts"][1])[:3] == ["index", "length", "fraction"]


def test_input_provenance_hashes_files_and_not_builtins(tmp_path):
    f = tmp_path / "g.json"
    f.write_bytes(b"{}")
    out = input_provenance(str(f), "gravity", "builtin:cube",
                           {"example": "e", "object": "o", "task": "t"})
    assert list(out) == ["exgrasp_version", "example", "example_sha256", "example_content_sha256",
                         "object", "object_sha256", "object_content_sha256", "task", "task_sha256",
                         "task_content_sha256"]
    # sha256 of b"{}", computed independently
    assert out["example_sha256"] == "44136fa355b3678a1146ad16f7e8649e94fb4fc21fe77e8310c060f61caaff8a"
    assert out["object_sha256"] is None and out["task_sha256"] is None


# --------------------------------------------------------------------------- one set of validators


def _planar_doc():
    return json.loads(OLD_2D.read_text())


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.update(goal="best"), r"goal: expected one of quality, any-task, closure, got \"best\""),
    (lambda d: d.update(guaranteed_quality=-1), r"guaranteed_quality: expected a number >= 0"),
    (lambda d: d.pop("beta"), r"beta: expected a value \(required field\)"),
    (lambda d: d.update(empty_regions=[7]), r"empty_regions\[0\]"),
    (lambda d: d["contacts"][1].update(index=0), r"contacts\[1\]\.index: expected 1"),
    (lambda d: d["contacts"][0].update(length="long"), r"contacts\[0\]\.length: expected a number"),
    (lambda d: d["contacts"][2]["samples"][3].pop(), r"contacts\[2\]\.samples\[3\]: expected "
                                                     r"\[x, y, nx, ny, s\]: 5 finite numbers"),
    (lambda d: d["contacts"][0]["samples"][0].__setitem__(slice(2, 4), [0, 0]),
     r"contacts\[0\]\.samples\[0\]: expected a nonzero normal \(numbers 3 to 4\)"),
    (lambda d: d["contacts"].pop(), r"contacts: expected 3 regions \(one per example contact\), got"),
])
def test_planar_reader_uses_the_regions_validators(edit, message):
    doc = _planar_doc()
    edit(doc)
    with pytest.raises(InputError, match=r"^<regions2d>: " + message):
        planar_regions_from_dict(doc)


def test_the_same_fault_reads_the_same_in_both_files():
    doc3 = json.loads(OLD_3D.read_text())
    doc2 = _planar_doc()
    errors = []
    for doc, read in ((doc3, regions_from_dict), (doc2, planar_regions_from_dict)):
        bad = copy.deepcopy(doc)
        bad["beta"] = 0
        with pytest.raises(InputError) as info:
            read(bad, "f.json")
        errors.append(str(info.value))
    assert errors[0] == errors[1] == "f.json: beta: expected a finite number > 0, got 0"

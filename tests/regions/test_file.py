"""The regions file (``exgrasp.regions/1``): what is written reads back, and drawing agrees."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.family import Family
from exgrasp.core.task import gravity_task
from exgrasp.errors import InputError
from exgrasp.formats.atomic import write_atomic
from exgrasp.formats.jsonfile import dumps
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import compute_regions
from exgrasp.regions.file import (
    file_sha256,
    finite_or_none,
    load_regions,
    regions_from_dict,
    regions_to_dict,
)


@pytest.fixture(scope="module")
def regions():
    fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
    return compute_regions(fam, builtin_object("octahedron"), method="sample", samples=600, seed=3)


def test_written_regions_read_back_point_for_point(regions, tmp_path) -> None:
    doc = regions_to_dict(regions, example_source="builtin:octahedron-8-hard", task_source="gravity",
                          object_source="builtin:octahedron")
    write_atomic(tmp_path / "regions.json", dumps(doc))
    back = load_regions(str(tmp_path))  # a directory means its regions.json
    assert back.goal == "quality" and back.beta == 0.8
    assert back.guaranteed_quality == pytest.approx(regions.family.guaranteed_quality, rel=1e-15)
    assert len(back.regions) == regions.n_contacts
    for n, r in enumerate(back.regions):
        pos, nor = regions.points(n)
        assert_allclose(r.positions, pos, atol=0)  # not rounded: exactly the certified contacts
        assert_allclose(r.normals, nor, rtol=1e-15, atol=1e-15)
    assert_allclose(back.example.positions, regions.family.example.positions, atol=0)
    assert_allclose(back.task.points, regions.family.task.points, atol=0)
    assert doc["provenance"]["object"] == doc["object"]["source"] == "builtin:octahedron"
    assert doc["provenance"]["parameters"]["samples"] == 600


def test_areas_and_fractions_are_per_contact(regions) -> None:
    doc = regions_to_dict(regions)
    assert [c["index"] for c in doc["contacts"]] == list(range(regions.n_contacts))
    assert_allclose([c["area"] for c in doc["contacts"]], regions.areas, rtol=0)
    assert all(0.0 <= c["fraction"] <= 1.0 for c in doc["contacts"])
    assert doc["force_closure"] is True and doc["facets"] == regions.family.hull.n_facets


def test_a_damaged_file_is_refused_naming_the_field(regions) -> None:
    doc = json.loads(dumps(regions_to_dict(regions)))
    doc["contacts"][1]["samples"][0] = [0, 0, 0, 0, 0, 0]
    with pytest.raises(InputError, match=r"contacts\[1\]\.samples\[0\]: .*nonzero normal"):
        regions_from_dict(doc, "damaged.json")
    doc = json.loads(dumps(regions_to_dict(regions)))
    del doc["contacts"][0]
    with pytest.raises(InputError, match="damaged.json"):
        regions_from_dict(doc, "damaged.json")


def test_helpers(tmp_path) -> None:
    assert finite_or_none(float("inf")) is None and finite_or_none(np.float64(2.5)) == 2.5
    p = tmp_path / "x.bin"
    p.write_bytes(b"abc")
    assert file_sha256(str(p)) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    assert file_sha256(str(tmp_path / "missing")) is None

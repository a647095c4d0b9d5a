"""Regions by sampling (:mod:`exgrasp.regions.sample`): candidates, weights, decisions vs the LP."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.membership.screen import component_major
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import vertex_candidates
from exgrasp.regions.base import place_object
from exgrasp.regions.sample import (
    candidate_components,
    contact_classes,
    sample_regions,
    vertex_areas,
)


@pytest.fixture(scope="module")
def mug():
    fam = Family.build(builtin_example("mug-5-hard"), gravity_task(), "quality", 0.8)
    return fam, place_object(builtin_object("mug"), fam)


def test_vertex_areas_share_out_the_surface() -> None:
    obj = builtin_object("octahedron")
    areas = vertex_areas(obj)
    assert_allclose(areas.sum(), obj.area, rtol=1e-12)
    assert_allclose(areas, obj.area / 6, rtol=1e-12)  # six equal vertices, four faces each


@pytest.mark.parametrize("name", ["mug", "bowl", "octahedron"])
def test_vertex_areas_are_np_add_at_bit_for_bit_kept_and_shared_by_translated(name) -> None:
    """The bincount adds the thirds in np.add.at's order: the same numbers; computed once per
    mesh, read-only, and the translated copies (which keep the face areas) share them."""
    from exgrasp.mesh.objects import ObjectMesh

    base = builtin_object(name)
    obj = ObjectMesh(base.vertices, base.faces, base.source, base.center_of_mass,
                     base.watertight)
    want = np.zeros(len(obj.vertices))
    np.add.at(want, obj.faces.reshape(-1), np.repeat(obj.face_areas / 3.0, 3))
    got = vertex_areas(obj)
    assert np.array_equal(got, want) and not got.flags.writeable
    assert vertex_areas(obj) is got and vertex_areas(obj.translated([0.5, 0.0, 0.0])) is got


def test_contact_classes_group_equal_models() -> None:
    hard, soft = ContactModel("hard", 0.5, 6), ContactModel("soft", 0.5, 6, torsion=0.01)
    pos = np.eye(3) * 0.05
    fam = Family.build(builtin_example("mug-5-hard"), gravity_task(), "quality", 0.8)
    assert contact_classes(fam) == [[0, 1, 2, 3, 4]]
    g = Grasp(np.vstack([pos, -pos]), np.vstack([np.eye(3), -np.eye(3)]),
              (hard, soft, hard, soft, hard, soft))
    fam = Family.build(g, ball_task(), "quality", 0.5)
    assert contact_classes(fam) == [[0, 2, 4], [1, 3, 5]]


def test_members_agree_with_the_lp_margin(mug) -> None:
    """Each decision against ``Family.margin`` (one LP per candidate), away from the boundary."""
    fam, obj = mug
    r = sample_regions(fam, obj, 50, 9)
    band = 1e-9 * fam.hull.scale
    compared = 0
    for n in range(fam.n_contacts):
        margin = fam.margin(n, fam.candidate_wrenches(n, r["positions"], r["normals"]))
        clear = np.abs(margin) > band
        np.testing.assert_array_equal(r["members"][n][clear], margin[clear] >= 0)
        compared += int(clear.sum())
    assert compared > 0.9 * 50 * fam.n_contacts
    assert 0 < r["members"].sum() < r["members"].size  # both answers occur


def test_cells_and_plain_decisions_agree_and_progress_counts_every_decision(mug) -> None:
    fam, obj = mug
    seen = []
    plain = sample_regions(fam, obj, 800, 1, progress=seen.append)
    cells = sample_regions(fam, obj, 800, 1, cells=True)
    np.testing.assert_array_equal(plain["members"], cells["members"])
    assert seen[-1] == 800 * fam.n_contacts and seen == sorted(seen)


@pytest.mark.skipif(not HAVE_NUMBA, reason="the face-level rejection runs on the compiled kernel "
                    "(the fast extra); make test installs it")
@pytest.mark.parametrize("example,name,task", [
    ("octahedron-8-hard", "bowl", gravity_task()),
    ("mug-5-hard", "mug", gravity_task()),
    ("octahedron-8-hard", "octahedron", ball_task()),
])
def test_faces_rejected_whole_give_the_sample_by_sample_answer(example, name, task,
                                                               monkeypatch) -> None:
    """Area samples whose face one facet rejects at its corners are not decided one by one;
    the answer is still the one of each sample's own test (the numpy path, no face test)."""
    import exgrasp.regions.sample as sample

    fam = Family.build(builtin_example(example), task, "quality", 0.8)
    obj = place_object(builtin_object(name), fam)
    decided = []
    real = sample.decide_prepared

    def spy(yt, *args, **kwargs):
        decided.append(yt.shape[2])
        return real(yt, *args, **kwargs)

    monkeypatch.setattr(sample, "decide_prepared", spy)
    with use_kernel(True):
        fast = sample_regions(fam, obj, 4000, 3)
    with use_kernel(False):
        plain = sample_regions(fam, obj, 4000, 3)
    np.testing.assert_array_equal(fast["members"], plain["members"])
    assert fast["stats"].candidates == plain["stats"].candidates == 4000 * fam.n_contacts
    assert fast["members"].any()
    per_sample = sum(decided[: len(decided) - fam.n_contacts])  # the kernel run's calls
    assert per_sample < 0.5 * 4000 * fam.n_contacts  # most samples lie on faces rejected whole


def test_vertex_candidates_and_their_weights(mug) -> None:
    fam, obj = mug
    r = sample_regions(fam, obj, 1, 0, at="vertices")
    pos, nor = vertex_candidates(obj)
    assert_allclose(r["positions"], pos, rtol=0)
    assert_allclose(r["normals"], nor, rtol=0)
    assert_allclose(r["weights"], vertex_areas(obj), rtol=0)
    assert r["params"] == {"samples": len(obj.vertices), "seed": 0, "at": "vertices"}


def test_results_are_read_only(mug) -> None:
    fam, obj = mug
    r = sample_regions(fam, obj, 50, 0)
    for key in ("positions", "normals", "weights", "members"):
        with pytest.raises(ValueError):
            r[key][0] = 0


class _ShiftedGrasp(Grasp):
    """A grasp whose candidates' wrenches are its own (a subclass's override)."""

    def candidate_wrenches(self, n, positions, normals):
        return 2.0 * super().candidate_wrenches(n, positions, normals)


def test_candidate_components_are_the_family_s_wrenches_component_major(mug) -> None:
    """Bit for bit what ``component_major(family.candidate_wrenches(...))`` gives, for a plain
    grasp (computed directly) and for one that overrides its wrenches (asked for them)."""
    fam, obj = mug
    pos, nor = vertex_candidates(obj)
    for n in range(fam.n_contacts):
        got = candidate_components(fam, n, pos, nor)
        want = component_major(fam.candidate_wrenches(n, pos, nor))
        assert got.flags.c_contiguous and np.array_equal(got.view(np.uint64),
                                                         want.view(np.uint64))
    ex = fam.example
    other = _ShiftedGrasp(ex.positions, ex.normals, ex.models, ex.center_of_mass,
                          ex.torque_scale)
    fam2 = Family.build(other, gravity_task(), "quality", 0.8)
    got = candidate_components(fam2, 0, pos, nor)
    assert np.array_equal(got, component_major(other.candidate_wrenches(0, pos, nor)))
    assert np.array_equal(got, 2.0 * candidate_components(fam, 0, pos, nor))


@pytest.mark.parametrize("kernel", [False, True] if HAVE_NUMBA else [False])
def test_grown_regions_of_interleaved_models_keep_each_contacts_seed_and_members(kernel) -> None:
    """An example whose contact models interleave (mu 0.5, 0.7, 0.5, 0.7, ...: two classes,
    each grown in turn) gives every contact its own seed, reason and members, in contact
    order: the same as deciding everything and then taking the components (grow=False)."""
    g0 = builtin_example("octahedron-8-hard")
    hard = g0.models[0]
    other = ContactModel("hard", 0.7, 6)  # another model: another class of candidates
    models = tuple(hard if i % 2 == 0 else other for i in range(g0.n_contacts))
    g = Grasp(g0.positions, g0.normals, models, g0.center_of_mass, g0.torque_scale)
    fam = Family.build(g, gravity_task(), "quality", 0.3)
    obj = place_object(builtin_object("octahedron"), fam)
    with use_kernel(kernel):
        grown = sample_regions(fam, obj, 3000, 0, connected=True)
        every = sample_regions(fam, obj, 3000, 0, connected=True, grow=False)
    assert len(contact_classes(fam)) == 2
    a, b = grown["params"]["connected"], every["params"]["connected"]
    assert a["seeds"] == b["seeds"] and a["empty_reasons"] == b["empty_reasons"]
    assert len(set(a["seeds"])) == fam.n_contacts  # one seed per face: the order matters
    assert np.array_equal(grown["members"], every["members"])
    assert grown["members"].any(axis=1).sum() >= 4

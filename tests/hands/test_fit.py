"""hand fit: every returned grasp is certified, checked here by code the fit does not use.

Independent checks of each returned configuration, rebuilt from its JSON entry in a fresh
MuJoCo model (wrist fixed, not the fit's free-wrist model):

* the contacts MuJoCo reports there are the ones reported (link, point, normal);
* penetration at most 1 mm, no self-collision, joints within limits;
* the LP of Definition 5 (``quality_lp``, HiGHS; shares nothing with the hull or the
  membership code): Q of the certified contacts (one per region) and of all contacts is at
  least beta Q(G) (the guarantee), and Q of all contacts matches the reported quality.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.mesh.builtin import builtin_object
from exgrasp.regions.file import load_regions


@pytest.fixture(scope="module")
def mug_regions(tmp_path_factory, cylinder_example):
    """The cross-object case (the paper's fig. 15): the cylinder example's regions on the mug."""
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.io import dumps, grasp_to_dict

    out = tmp_path_factory.mktemp("mug")
    ex = out / "example.json"
    ex.write_text(dumps(grasp_to_dict(cylinder_example.grasp)))
    run_regions(str(ex), "builtin:mug", "gravity", "quality", 0.3, "sample", 4000, 0, str(out),
                render=False)
    return out / "regions.json"


@pytest.fixture(scope="module")
def cross_fitted(tmp_path_factory, mug_regions):
    from exgrasp.hands.app import run_fit

    out = tmp_path_factory.mktemp("fitmug")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = run_fit(str(mug_regions), "builtin:exhand", 3, str(out), seed=1, tries=60,
                          simulate=False)
    return summary, json.loads((out / "handgrasps.json").read_text())


CASES = [("fitted", "cylinder_regions", "cylinder"), ("cross_fitted", "mug_regions", "mug")]


def test_summary_counts_add_up(fitted):
    summary, doc = fitted
    assert doc["format"] == "exgrasp.handgrasps/1"
    s = doc["summary"]
    assert s["found"] == len(doc["grasps"]) == summary["found"]
    assert s["found"] + sum(s["rejected"].values()) == s["tried"]
    assert s["found"] == 4  # seeded: the cylinder power example refits its own regions
    assert summary["message"].startswith(f"4 of 4 found in {s['tried']} tries")


def _rebuild(entry, hand, obj_name="cylinder", to_mesh=(0.0, 0.0, 0.0)):
    """The entry's configuration in a fresh model, wrist fixed; its contacts (the object gets a
    free joint: MuJoCo skips collisions between two bodies welded to the world)."""
    import mujoco

    from exgrasp.hands.scene import Pose, build_scene, read_contacts, rest_self_pairs

    w = entry["wrist"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = builtin_object(obj_name).translated(-np.asarray(to_mesh))  # into the regions frame
        scene = build_scene(hand, obj,
                            wrist=Pose(tuple(w["position"]), tuple(w["quaternion"])),
                            margin=2e-3, excludes=rest_self_pairs(hand), object_free=True)
    scene.data.qpos[scene.qadr] = [entry["joints"][j.name] for j in hand.joints]
    mujoco.mj_forward(scene.model, scene.data)
    return read_contacts(scene)


@pytest.mark.parametrize("fit_name,regions_name,obj_name", CASES)
def test_every_grasp_is_certified_by_an_independent_lp(request, fit_name, regions_name, obj_name):
    summary, doc = request.getfixturevalue(fit_name)
    assert summary["found"] == len(doc["grasps"]) >= 2  # seeded runs: the case is reachable
    rf = load_regions(str(request.getfixturevalue(regions_name)))
    task_points = rf.task.points
    assert task_points is not None  # the gravity task is a polytope: Definition 5 as an LP
    example = rf.example
    family = Family.build(example, rf.task, rf.goal, rf.beta)
    beta_q = rf.beta * quality_lp(example.extremes()[0], task_points)
    np.testing.assert_allclose(doc["guaranteed_quality"], beta_q, rtol=1e-6)
    for entry in doc["grasps"]:
        contacts = entry["contacts"]
        regions = sorted(c["region"] for c in contacts if c["region"] is not None)
        assert regions == list(range(example.n_contacts))
        chosen = sorted((c for c in contacts if c["region"] is not None), key=lambda c: c["region"])
        for c in chosen:
            n = c["region"]
            assert c["link"] == example.links[n]
            y = family.candidate_wrenches(n, np.array([c["point"]]), np.array([c["normal"]]))
            lp_margin = float(family.margin(n, y)[0])  # the LP's (a vertex bound is below it)
            assert c["margin"] is None or 0 <= c["margin"] <= lp_margin + 1e-12
        pos = np.array([c["point"] for c in chosen])
        nor = np.array([c["normal"] for c in chosen])
        w = example.with_contacts(pos, nor).extremes()[0]
        q_chosen = quality_lp(w, task_points)
        assert q_chosen >= beta_q * (1 - 1e-7)
        links = list(example.links)
        blocks = [example.candidate_wrenches(links.index(c["link"]) if c["link"] in links else 0,
                                             np.array([c["point"]]), np.array([c["normal"]]))[0]
                  for c in contacts]
        q_all = quality_lp(np.concatenate(blocks), task_points)
        assert q_all >= q_chosen * (1 - 1e-7)  # more contacts only grow the hull
        assert all(c["in_quality"] for c in chosen)  # the reported Q's subset holds the certified
        kept = [b for b, c in zip(blocks, contacts, strict=True) if c["in_quality"]]
        q_kept = quality_lp(np.concatenate(kept), task_points)
        np.testing.assert_allclose(entry["quality"], q_kept, rtol=1e-5)
        assert q_chosen * (1 - 1e-7) <= q_kept <= q_all * (1 + 1e-7)  # a lower bound on Q(all)
        assert entry["certified_quality"] == pytest.approx(doc["guaranteed_quality"], rel=1e-12)


@pytest.mark.parametrize("fit_name,regions_name,obj_name", CASES)
def test_every_grasp_is_physically_valid_when_rebuilt(request, exhand, fit_name, regions_name,
                                                      obj_name):
    _, doc = request.getfixturevalue(fit_name)
    for entry in doc["grasps"]:
        q = np.array([entry["joints"][j.name] for j in exhand.joints])
        assert np.all(q >= exhand.lower) and np.all(q <= exhand.upper)
        contacts, self_pen = _rebuild(entry, exhand, obj_name, doc["object"]["to_mesh"])
        assert self_pen <= 1e-4
        assert -contacts.distances.min() <= 1e-3 + 1e-9
        assert entry["penetration"] <= 1e-3
        reported = {(c["link"], tuple(np.round(c["point"], 6))) for c in entry["contacts"]}
        touching = contacts.select(contacts.distances <= 1e-4)
        found = {(lk, tuple(np.round(p, 6))) for lk, p in zip(touching.links, touching.points,
                                                             strict=True)}
        assert reported == found


def test_fitted_grasps_hold_in_simulation(fitted):
    _, doc = fitted
    results = [g["simulation"] for g in doc["grasps"]]
    assert all(r is not None for r in results)
    for r in results:
        assert set(r["directions"]) == {"+x", "-x", "+y", "-y", "+z", "-z"}
        assert r["success"] == all(v["held"] for v in r["directions"].values())
    assert sum(r["success"] for r in results) >= 3  # seeded run: 4 of 4 held when written


def test_regions_without_links_are_refused_with_the_way_out(tmp_path):
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.errors import InputError
    from exgrasp.hands.app import run_fit

    run_regions("builtin:mug-5-hard", "builtin:mug", "ball", "quality", 0.5, "sample", 500, 0,
                str(tmp_path), render=False)
    with pytest.raises(InputError, match=r"no link labels; make a hand example with `exgrasp hand "
                                         r"example"):
        run_fit(str(tmp_path / "regions.json"), "builtin:exhand", 2, str(tmp_path / "o"))


@pytest.fixture(scope="module")
def big_cylinder(tmp_path_factory):
    """The built-in cylinder ten times larger (0.8 m across), as an OBJ file."""
    path = tmp_path_factory.mktemp("big") / "big.obj"
    builtin_object("cylinder").to_trimesh().apply_scale(10.0).export(path)
    return path


def test_empty_regions_report_zero_found_without_trying(tmp_path, cylinder_example, big_cylinder):
    """The cylinder example's regions on the big cylinder are empty for some contacts (its
    torques there exceed what the example can match); the object also triggers the scale
    warning."""
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.errors import ExgraspWarning
    from exgrasp.hands.app import run_fit
    from exgrasp.io import dumps, grasp_to_dict

    ex = tmp_path / "example.json"
    ex.write_text(dumps(grasp_to_dict(cylinder_example.grasp)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_regions(str(ex), str(big_cylinder), "ball", "quality", 0.3, "sample", 2000, 0,
                    str(tmp_path), render=False)
    with pytest.warns(ExgraspWarning) as record:
        summary = run_fit(str(tmp_path / "regions.json"), "builtin:exhand", 3, str(tmp_path / "o"),
                          tries=6, simulate=False)
    assert any("is the object in metres" in str(w.message) for w in record)
    assert summary["found"] == 0 and summary["tried"] == 0
    assert summary["empty_regions"]
    assert summary["message"].startswith("0 of 3 found in 0 tries: region(s) ")


def test_unreachable_regions_report_zero_found_with_the_dominant_reason(tmp_path, cylinder_regions,
                                                                        big_cylinder):
    """The cylinder's regions with the big cylinder as the object: every target lies inside it."""
    from exgrasp.errors import ExgraspWarning
    from exgrasp.hands.app import run_fit

    with pytest.warns(ExgraspWarning) as record:
        summary = run_fit(str(cylinder_regions), "builtin:exhand", 3, str(tmp_path / "o"),
                          tries=6, simulate=False, object_spec=str(big_cylinder))
    messages = [str(w.message) for w in record]
    assert any("is the object in metres" in m for m in messages)
    assert summary["found"] == 0 and summary["tried"] == 6
    top_reason, top = max(summary["rejected"].items(), key=lambda kv: kv[1])
    assert summary["message"] == f"0 of 3 found in 6 tries; most rejected: {top_reason} ({top})"
    assert any(summary["message"] in m for m in messages)

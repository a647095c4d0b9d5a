"""The fast paths of the fit and the certificate, each against the slow code it replaces:

* simplex-point margin bounds (``certify.simplex_margins``) never exceed the LP margin
  (``Family.margin``) and a bound >= 0 implies membership (``Family.contains``);
* ``fit.sample_depth`` ranks region samples by that bound; ``fit.fill_depths`` (one wrench
  call per contact model) gives the same depths;
* ``ik.penetration_depth`` is the deepest penetration ``read_contacts`` reports, and
  ``solve_ik(stop_depth=...)`` stops on a configuration that shallow;
* repaired and pushed-out tries return only grasps whose contacts pass the exact test;
* ``certify.contact_wrench_set`` (grouped by contact model) equals one call per contact;
* ``ik.contact_rows`` (one read of MuJoCo's contact arrays) equals the rows built from
  ``read_contacts``, ``self_contacts`` and ``point_jacobian``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from exgrasp.core.family import Family
from exgrasp.mesh.builtin import builtin_object
from exgrasp.regions.file import load_regions
from exgrasp.tol import PHYSICS


@pytest.fixture(scope="module")
def cyl_family(cylinder_regions):
    rf = load_regions(str(cylinder_regions))
    return rf, Family.build(rf.example, rf.task, rf.goal, rf.beta)


def _candidates(rf, n, rng, count=40):
    """Region samples of contact n and nearby perturbed copies (members and non-members)."""
    r = rf.regions[n]
    k = rng.choice(len(r.positions), size=min(count, len(r.positions)), replace=False)
    pts = r.positions[k] + rng.normal(scale=0.01, size=(len(k), 3))
    nrm = r.normals[k] + rng.normal(scale=0.3, size=(len(k), 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    return np.vstack([r.positions[k], pts]), np.vstack([r.normals[k], nrm])


def test_simplex_points_lie_on_the_simplex():
    from exgrasp.hands.certify import simplex_points

    p = simplex_points(6)
    assert p.shape == (6 + 15 + 1, 6)
    assert np.all(p >= 0)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_simplex_bounds_are_certified_lower_bounds_of_the_lp_margin(cyl_family, seed):
    from exgrasp.hands.certify import simplex_margins, simplex_points, vertex_margin

    rf, fam = cyl_family
    rng = np.random.default_rng(seed)
    acc = fam.acceptance
    for n in range(fam.example.n_contacts):
        pts, nrm = _candidates(rf, n, rng)
        y = fam.candidate_wrenches(n, pts, nrm)
        lp = fam.margin(n, y)
        vert = simplex_margins(fam, n, y, acc)
        mid = simplex_margins(fam, n, y, acc, simplex_points(y.shape[1]))
        assert np.all(vert <= mid + 1e-12)  # the vertices are among the simplex points
        assert np.all(mid <= lp + 1e-9)  # every simplex point is feasible in the LP
        single = np.array([vertex_margin(fam, n, yk, acc) for yk in y])
        np.testing.assert_allclose(single, mid, rtol=0, atol=1e-12)
        inside = fam.contains(n, pts, nrm)
        assert np.all(inside[mid >= 0])  # a certified bound >= 0 is a member
        assert np.any(inside) and np.any(~inside)  # the case separates


def test_sample_depth_ranks_region_samples(cyl_family):
    from exgrasp.hands.certify import simplex_margins
    from exgrasp.hands.fit import sample_depth

    rf, fam = cyl_family
    acc = fam.acceptance
    for n, region in enumerate(rf.regions):
        depth = sample_depth(fam, n, region, acc)
        assert depth.shape == (len(region.positions),)
        y = fam.candidate_wrenches(n, region.positions, region.normals)
        np.testing.assert_allclose(depth, simplex_margins(fam, n, y, acc), rtol=0, atol=0)
        best = int(np.argmax(depth))
        lp = fam.margin(n, y[best : best + 1])[0]
        assert depth[best] <= lp + 1e-9


def _scene_in_contact(exhand, cylinder_example):
    """The power example's configuration pushed 2 mm toward the cylinder: penetrating contacts."""
    import mujoco

    from exgrasp.hands.pose import check_posture
    from exgrasp.hands.scene import build_scene, rest_self_pairs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = builtin_object("cylinder")
        scene = build_scene(exhand, obj, margin=PHYSICS.detect_margin, excludes=rest_self_pairs(exhand))
    wrist, joints = check_posture(dict(cylinder_example.grasp.hand), exhand, "example")
    q = scene.joint_vector(joints)
    scene.set_configuration(wrist, q + 0.15 * (exhand.upper > 0))  # fingers closed further
    mujoco.mj_forward(scene.model, scene.data)
    return scene


def test_contact_rows_match_the_rows_from_read_contacts(exhand, cylinder_example):
    from exgrasp.hands.ik import PENETRATION_WEIGHT, TARGET_DEPTH, contact_rows
    from exgrasp.hands.kinematics import point_jacobian
    from exgrasp.hands.scene import read_contacts, self_contacts

    scene = _scene_in_contact(exhand, cylinder_example)
    m = scene.model
    rows, res = [], []
    contacts, _ = read_contacts(scene)
    for k in np.flatnonzero(contacts.distances < -(TARGET_DEPTH + 2e-4)):
        body = int(m.geom_bodyid[contacts.geoms[k]])
        rows.append(contacts.normals[k] @ point_jacobian(scene, contacts.hand_points[k], body))
        res.append(contacts.distances[k] + TARGET_DEPTH)
    for b1, b2, pos, normal, dist in self_contacts(scene):
        rows.append(normal @ (point_jacobian(scene, pos, b2) - point_jacobian(scene, pos, b1)))
        res.append(dist - PHYSICS.self_clearance)
    assert len(res) >= 2  # the case has penetrating contacts
    jac, r = contact_rows(scene)
    old = np.array(rows) * PENETRATION_WEIGHT
    old_r = np.array(res) * PENETRATION_WEIGHT
    # same rows, possibly in another order: compare as sorted by residual
    order_new, order_old = np.argsort(r, kind="stable"), np.argsort(old_r, kind="stable")
    np.testing.assert_allclose(r[order_new], old_r[order_old], rtol=0, atol=1e-12)
    np.testing.assert_allclose(jac[order_new], old[order_old], rtol=1e-10, atol=1e-12)


def test_contact_wrench_set_equals_one_call_per_contact(cyl_family, exhand, cylinder_example):
    from exgrasp.hands.certify import contact_wrench_set
    from exgrasp.hands.scene import read_contacts

    _, fam = cyl_family
    scene = _scene_in_contact(exhand, cylinder_example)
    contacts, _ = read_contacts(scene)
    links = fam.example.links
    assert len(contacts) >= 3 and len(set(contacts.links)) >= 2
    got = contact_wrench_set(fam, links, contacts)
    want = np.concatenate([
        fam.candidate_wrenches(links.index(lk) if lk in links else 0, contacts.points[k : k + 1],
                               contacts.normals[k : k + 1])[0]
        for k, lk in enumerate(contacts.links)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_touch_rows_pull_each_link_that_does_not_touch(exhand, cylinder_example):
    """With ``touch_bodies``, one extra row per such body whose deepest contact is shallower
    than TARGET_DEPTH: residual TOUCH_WEIGHT (dist + TARGET_DEPTH) > 0 of that contact."""
    import mujoco

    from exgrasp.hands.ik import TARGET_DEPTH, TOUCH_WEIGHT, contact_rows
    from exgrasp.hands.scene import read_contacts

    scene = _scene_in_contact(exhand, cylinder_example)
    m = scene.model
    mujoco.mj_forward(m, scene.data)
    contacts, _ = read_contacts(scene)
    bodies = np.array(sorted({mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, lk)
                              for lk in contacts.links}), dtype=np.int64)
    deepest = {}
    for lk, dist in zip(contacts.links, contacts.distances, strict=True):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, lk)
        deepest[b] = min(deepest.get(b, np.inf), dist)
    shallow = sorted(TOUCH_WEIGHT * (dist + TARGET_DEPTH) for dist in deepest.values()
                     if dist > -TARGET_DEPTH)
    assert shallow  # the case has a link near the object that does not press into it
    _, base = contact_rows(scene)
    _, with_touch = contact_rows(scene, bodies)
    extra = sorted(set(np.round(with_touch, 15)) - set(np.round(base, 15)))
    assert len(with_touch) == len(base) + len(shallow)
    np.testing.assert_allclose(extra, shallow, rtol=0, atol=1e-12)
    assert all(e > 0 for e in extra)


def test_prepared_tables_decide_as_family_contains(cyl_family):
    """certify's membership on its prepared tables is the family's exact test."""
    from exgrasp.core.membership.decide import decide_membership
    from exgrasp.hands.certify import contact_tables

    rf, fam = cyl_family
    tables = contact_tables(fam)
    rng = np.random.default_rng(5)
    for n, t in enumerate(tables):
        pts, nrm = _candidates(rf, n, rng)
        y = fam.candidate_wrenches(n, pts, nrm)
        got = decide_membership(np.ascontiguousarray(y), t.normals, t.bounds, list(t.groups), 0.0)
        np.testing.assert_array_equal(got, fam.contains(n, pts, nrm))


def test_sample_depth_of_a_subset_is_the_subset_of_all(cyl_family):
    from exgrasp.hands.fit import sample_depth

    rf, fam = cyl_family
    acc = fam.acceptance
    rng = np.random.default_rng(3)
    for n, region in enumerate(rf.regions):
        every = sample_depth(fam, n, region, acc)
        idx = rng.choice(len(region.positions), size=min(8, len(region.positions)), replace=False)
        np.testing.assert_allclose(sample_depth(fam, n, region, acc, index=idx), every[idx],
                                   rtol=0, atol=1e-12)


def test_wrench_table_rows_equal_one_call_per_region(cyl_family, exhand, cylinder_example):
    """certify's shared table (one candidate_wrenches call per contact model, all touching
    contacts) gives, sliced, exactly the per-region calls it replaced."""
    from exgrasp.hands.certify import model_groups, wrench_table
    from exgrasp.hands.scene import Contacts

    rf, fam = cyl_family
    rng = np.random.default_rng(4)
    pts, nrm = _candidates(rf, 0, rng, count=20)
    contacts = Contacts(("x",) * len(pts), pts, nrm, np.zeros(len(pts)), pts,
                        np.zeros(len(pts), dtype=np.int64))
    groups = model_groups(fam)
    table = wrench_table(fam, contacts, groups)
    for n in range(fam.n_contacts):
        idx = rng.choice(len(pts), size=7, replace=False)
        direct = fam.candidate_wrenches(n, pts[idx], nrm[idx])
        np.testing.assert_array_equal(table[int(groups[n])][idx], direct)


def test_repaired_tries_return_only_grasps_whose_contacts_pass_the_exact_test(
        cyl_family, exhand, monkeypatch):
    """Tries repaired after a contact left its region (timings["repairs"] > 0) are checked from
    scratch: every returned grasp, rebuilt with its wrist fixed, has for each example contact
    a touching contact of its link inside W_n by ``Family.contains`` (the core test, not the
    fit's tables), and those contacts give Q >= beta Q(G) by ``quality_lp``. With
    REPAIR_ITERATIONS = 0 no try is repaired."""
    import exgrasp.hands.fit as fit

    rf, fam = cyl_family
    obj = _fit_object(rf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit.fit_hand_grasps(fam, rf.regions, exhand, obj, 6, seed=1, max_tries=60)
    assert res.timings.get("repairs", 0) > 0 and len(res.grasps) == 6
    _recheck_independently(res, rf, fam, exhand, obj)
    monkeypatch.setattr(fit, "REPAIR_ITERATIONS", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = fit.fit_hand_grasps(fam, rf.regions, exhand, obj, 6, seed=1, max_tries=60)
    assert "repairs" not in plain.timings


def _fit_object(rf):
    obj = builtin_object("cylinder")
    return obj.translated(np.asarray(rf.data["object"]["center_of_mass"]) - obj.center_of_mass)


def _recheck_independently(res, rf, fam, exhand, obj):
    """Every grasp of ``res`` rebuilt with its wrist fixed: penetration at most
    ``PHYSICS.penetration``, each example contact has a touching contact of its link inside
    W_n by ``Family.contains``, and those give Q >= beta Q(G) by ``quality_lp``."""
    import mujoco

    from exgrasp.core.quality import quality_lp
    from exgrasp.hands.scene import build_scene, read_contacts, rest_self_pairs

    beta_q = fam.guaranteed_quality
    ex = rf.example
    for g in res.grasps:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = build_scene(exhand, obj, wrist=g.wrist, margin=PHYSICS.detect_margin,
                                excludes=rest_self_pairs(exhand), object_free=True)
        scene.data.qpos[scene.qadr] = [g.joints[j.name] for j in exhand.joints]
        mujoco.mj_forward(scene.model, scene.data)
        contacts, _ = read_contacts(scene)
        touching = contacts.select(contacts.distances <= PHYSICS.touch)
        picked_p, picked_n = [], []
        for n, link in enumerate(ex.links):
            mine = np.flatnonzero(np.array(touching.links) == link)
            inside = fam.contains(n, touching.points[mine], touching.normals[mine])
            assert inside.any(), (n, link)
            k = mine[np.flatnonzero(inside)[0]]
            picked_p.append(touching.points[k])
            picked_n.append(touching.normals[k])
        w = ex.with_contacts(np.array(picked_p), np.array(picked_n)).extremes()[0]
        assert quality_lp(w, rf.task.points) >= beta_q * (1 - 1e-7)
        assert -contacts.distances.min() <= PHYSICS.penetration


def test_pushed_out_tries_return_only_grasps_whose_contacts_pass_the_exact_test(
        cyl_family, exhand, monkeypatch):
    """Tries pushed out after a penetration over the limit (timings["pushes"] > 0) are checked
    from scratch: the same independent re-check as the repaired ones. With PUSH_ITERATIONS = 0
    none is, and more tries end as "penetration over 1 mm"."""
    import exgrasp.hands.fit as fit

    rf, fam = cyl_family
    obj = _fit_object(rf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit.fit_hand_grasps(fam, rf.regions, exhand, obj, 8, seed=2, max_tries=80)
    assert res.timings.get("pushes", 0) > 0 and len(res.grasps) == 8
    _recheck_independently(res, rf, fam, exhand, obj)
    monkeypatch.setattr(fit, "PUSH_ITERATIONS", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = fit.fit_hand_grasps(fam, rf.regions, exhand, obj, 8, seed=2, max_tries=80)
    assert "pushes" not in plain.timings
    assert plain.rejected.get(fit.REASONS[0], 0) > res.rejected.get(fit.REASONS[0], 0)


def test_fill_depths_equals_sample_depth_per_contact(cyl_family, exhand):
    """One wrench call per contact model over several contacts' samples gives each sample
    the depth ``sample_depth`` gives it alone; samples not asked for stay NaN."""
    import exgrasp.hands.fit as fit

    rf, fam = cyl_family
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = fit.prepare_fit(fam, rf.regions, exhand, _fit_object(rf))
    acc = fam.acceptance
    rng = np.random.default_rng(6)
    todo = [rng.choice(len(r.positions), size=min(12, len(r.positions)), replace=False)
            for r in rf.regions]
    todo[-1] = todo[-1][:0]  # one contact with nothing to do
    fit.fill_depths(setup, todo, acc)
    for n, region in enumerate(rf.regions):
        want = fit.sample_depth(fam, n, region, acc, index=todo[n]) if len(todo[n]) else np.zeros(0)
        np.testing.assert_allclose(setup.depth[n][todo[n]], want, rtol=0, atol=1e-12)
        rest = np.setdiff1d(np.arange(len(region.positions)), todo[n])
        assert np.all(np.isnan(setup.depth[n][rest]))
    assert len(np.unique(setup.groups)) < fam.n_contacts  # the case shares a contact model


def test_penetration_depth_is_the_deepest_read_contact(exhand, cylinder_example):
    from exgrasp.hands.ik import penetration_depth
    from exgrasp.hands.scene import read_contacts

    scene = _scene_in_contact(exhand, cylinder_example)
    contacts, _ = read_contacts(scene)
    assert -contacts.distances.min() > 1e-3  # the case penetrates
    np.testing.assert_allclose(penetration_depth(scene), -contacts.distances.min(), rtol=0,
                               atol=1e-15)


@pytest.mark.parametrize("stop", [2e-3, 8e-4])
def test_solve_ik_stops_at_the_first_configuration_shallow_enough(exhand, cylinder_example, stop):
    """From a penetrating configuration with no targets, the IK pushes out and stops, without
    a further step, on the first configuration (after the first step) that penetrates at most
    ``stop``: its own collision says so."""
    from exgrasp.hands.ik import PENETRATION_WEIGHT, penetration_depth, position_pass, solve_ik

    scene = _scene_in_contact(exhand, cylinder_example)
    start = penetration_depth(scene)
    q_ref = scene.data.qpos[scene.qadr].copy()
    ik = solve_ik(scene, [], q_ref, iterations=20, penetration_weight=3 * PENETRATION_WEIGHT,
                  stop_depth=stop)
    assert 1 <= ik.iterations < 20
    position_pass(scene.model, scene.data)
    assert penetration_depth(scene) <= stop < start

"""Inverse kinematics reaches targets that a known configuration reaches."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from exgrasp.mesh.builtin import builtin_object
from exgrasp.tol import PHYSICS


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ik_reaches_fingertip_targets_of_a_known_configuration(exhand, seed):
    """Targets: the distal tips of all four digits (point and surface normal) at a random
    configuration q*; IK starts 0.15 rad and 1 cm away and must put every tip within
    PHYSICS.ik_depth of its aimed depth and 1 mm of the target along the surface, joints in limits."""
    import mujoco

    from exgrasp.hands.ik import Target, solve_ik, target_errors
    from exgrasp.hands.scene import build_scene

    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(exhand, builtin_object("box"))
    m, d = scene.model, scene.data
    lo, hi = exhand.lower, exhand.upper
    q_star = lo + (hi - lo) * rng.uniform(0.2, 0.6, len(lo))
    a = scene.wrist_qadr
    d.qpos[a : a + 7] = [0.3, 0.2, 0.4, 1, 0, 0, 0]  # far from the box: no contact rows
    d.qpos[scene.qadr] = q_star
    mujoco.mj_forward(m, d)
    targets = []
    for f in ("index", "middle", "ring", "thumb"):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{f}_distal")
        g = m.body_geomadr[b]
        half = m.geom_size[g][1]
        radius = m.geom_size[g][0]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        tip = d.geom_xpos[g] + axis * (half + radius)  # the capsule's end point
        local = d.xmat[b].reshape(3, 3).T @ (tip - d.xpos[b])
        u_local = d.xmat[b].reshape(3, 3).T @ axis
        # the target surface touches the tip, its outward normal facing the tip (-axis)
        targets.append(Target(b, local, u_local, tip, -axis))
    d.qpos[a : a + 3] += rng.uniform(-0.01, 0.01, 3)
    d.qpos[scene.qadr] = np.clip(q_star + rng.uniform(-0.15, 0.15, len(lo)), lo, hi)
    result = solve_ik(scene, targets, q_star, iterations=150, avoid_penetration=False)
    depth, slide, angle = target_errors(scene, targets)
    assert result.reached
    assert depth.max() <= PHYSICS.ik_depth
    assert slide.max() <= 1e-3
    assert angle.max() <= 0.05
    q = d.qpos[scene.qadr]
    assert np.all(q >= lo) and np.all(q <= hi)


def _contact_rows_reference(scene, touch):
    """contact_rows as first written: one ``mj_jac`` at each contact's own point."""
    import mujoco

    from exgrasp.hands.ik import PENETRATION_WEIGHT, TARGET_DEPTH, TOUCH_WEIGHT

    m, d = scene.model, scene.data
    rows = []
    hand_obj = []
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if scene.is_hand[g1] and scene.is_hand[g2] and c.dist < 0:
            rows.append(("clash", i))
        elif (scene.is_object[g1] and scene.is_hand[g2]) or (scene.is_object[g2] and scene.is_hand[g1]):
            hand_obj.append(i)
    deep = {i: PENETRATION_WEIGHT for i in hand_obj
            if d.contact[i].dist < -(TARGET_DEPTH + PHYSICS.ik_deep)}
    for b in touch:
        mine = [i for i in hand_obj if m.geom_bodyid[d.contact[i].geom2 if scene.is_object[
            d.contact[i].geom1] else d.contact[i].geom1] == b]
        if mine:
            k = min(mine, key=lambda i: d.contact[i].dist)
            if d.contact[k].dist > -TARGET_DEPTH:
                deep[k] = TOUCH_WEIGHT
    out_j, out_r = [], []
    jp, jq = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for i in sorted(set(deep) | {i for _, i in rows}):
        c = d.contact[i]
        n = np.array(c.frame[:3])
        if i in deep:
            o1 = scene.is_object[c.geom1]
            out = n if o1 else -n
            hg = c.geom2 if o1 else c.geom1
            mujoco.mj_jac(m, d, jp, None, np.array(c.pos) + out * c.dist / 2, int(m.geom_bodyid[hg]))
            out_j.append(deep[i] * (out @ jp))
            out_r.append(deep[i] * (c.dist + TARGET_DEPTH))
        else:
            mujoco.mj_jac(m, d, jp, None, np.array(c.pos), int(m.geom_bodyid[c.geom1]))
            mujoco.mj_jac(m, d, jq, None, np.array(c.pos), int(m.geom_bodyid[c.geom2]))
            out_j.append(PENETRATION_WEIGHT * (n @ (jq - jp)))
            out_r.append(PENETRATION_WEIGHT * (c.dist - PHYSICS.self_clearance))
    return np.array(out_j).reshape(-1, m.nv), np.array(out_r)


def test_contact_rows_match_mj_jac_at_each_contact_point(exhand):
    """The vectorised rows (one mj_jac per body, the lever arm added) equal the rows of one
    mj_jac at every contact point, on seeded random configurations pressed into the mug
    (hand-object penetrations, touch rows and finger-finger clashes all occur)."""
    import mujoco

    from exgrasp.hands.ik import contact_rows
    from exgrasp.hands.scene import build_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from exgrasp.hands.app import builtin_hand_example

        ex = builtin_hand_example("exhand-cylinder-power")[0]
        scene = build_scene(exhand, builtin_object("mug"), margin=PHYSICS.detect_margin)
    m, d = scene.model, scene.data
    wrist = ex.wrist
    lo, hi = exhand.lower, exhand.upper
    rng = np.random.default_rng(3)
    touch = np.unique([m.body(n).id for n in ("index_distal", "thumb_distal")]).astype(np.int64)
    kinds = {"rows": 0, "clash": 0}
    for _ in range(40):
        scene.set_configuration(wrist, lo + (hi - lo) * rng.uniform(0, 1, len(lo)))
        a = scene.wrist_qadr
        d.qpos[a : a + 3] += rng.uniform(-0.02, 0.02, 3)
        mujoco.mj_forward(m, d)
        jac, res = contact_rows(scene, touch)
        ref_j, ref_r = _contact_rows_reference(scene, touch)
        np.testing.assert_allclose(jac, ref_j, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(res, ref_r, rtol=1e-12, atol=1e-15)
        g = np.asarray(d.contact.geom).reshape(-1, 2)
        kinds["clash"] += int(np.sum(scene.is_hand[g[:, 0]] & scene.is_hand[g[:, 1]]
                                     & (np.asarray(d.contact.dist) < 0)))
        kinds["rows"] += len(res)
    assert kinds["clash"] > 0 and kinds["rows"] > kinds["clash"], kinds

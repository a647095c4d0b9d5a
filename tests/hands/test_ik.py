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

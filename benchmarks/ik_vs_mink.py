"""exgrasp's IK (damped least squares) against mink (QP per step, daqp), on one problem.

The built-in hand with a free wrist; targets: the four distal tips of a known seeded
configuration; both start 0.15 rad and 1 cm away. Prints the median time per solve and
the worst residual. Not part of ``make bench`` (mink is not a dependency of exgrasp):
``pip install mink`` then ``python benchmarks/ik_vs_mink.py``.
"""
# ruff: noqa
import sys
import time
import warnings

import numpy as np

try:
    import mink
    import mujoco
except ImportError:
    sys.exit("ik_vs_mink: needs mujoco and mink (pip install mink)")
warnings.simplefilter("ignore")
from exgrasp.hands.model import load_hand
from exgrasp.hands.scene import build_scene
from exgrasp.hands.ik import Target, solve_ik, target_errors
from exgrasp.mesh.builtin import builtin_object
h = load_hand("builtin:exhand")
def setup(seed):
    rng = np.random.default_rng(seed)
    sc = build_scene(h, builtin_object("box"))
    m, d = sc.model, sc.data
    lo, hi = h.lower, h.upper
    q_star = lo + (hi - lo) * rng.uniform(0.2, 0.6, len(lo))
    a = sc.wrist_qadr
    d.qpos[a:a+7] = [0.3, 0.2, 0.4, 1, 0, 0, 0]; d.qpos[sc.qadr] = q_star
    mujoco.mj_forward(m, d)
    tg = []
    for f in ("index", "middle", "ring", "thumb"):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{f}_distal"); g = m.body_geomadr[b]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        tip = d.geom_xpos[g] + axis * (m.geom_size[g][1] + m.geom_size[g][0])
        tg.append(Target(b, d.xmat[b].reshape(3,3).T @ (tip - d.xpos[b]), d.xmat[b].reshape(3,3).T @ axis, tip, -axis))
    d.qpos[a:a+3] += rng.uniform(-0.01, 0.01, 3)
    d.qpos[sc.qadr] = np.clip(q_star + rng.uniform(-0.15, 0.15, len(lo)), lo, hi)
    return sc, tg, q_star
# ours
ts, errs = [], []
for s in range(10):
    sc, tg, q = setup(s)
    t = time.perf_counter(); r = solve_ik(sc, tg, q, iterations=150, avoid_penetration=False); ts.append(time.perf_counter() - t)
    errs.append(target_errors(sc, tg)[0].max())
print("own DLS: median %.1f ms per solve, worst depth error %.2e m" % (1e3*np.median(ts), max(errs)))
# mink: a site per fingertip, FrameTask position only + posture task, solve_ik with daqp
ts, errs, its = [], [], []
for s in range(10):
    sc, tg, q = setup(s)
    spec = None
    m, d = sc.model, sc.data
    cfg = mink.Configuration(m, q=d.qpos.copy())
    tasks = []
    # mink frame tasks need frames: use the distal bodies and targets on their origin offsets
    for t_ in tg:
        ft = mink.FrameTask(frame_name=m.body(t_.body).name, frame_type="body", position_cost=1.0, orientation_cost=0.0)
        # target: body origin such that the local point lands on the target (orientation from q*)
        d2 = mujoco.MjData(m); d2.qpos[:] = d.qpos; mujoco.mj_forward(m, d2)
        tasks.append((ft, t_))
    post = mink.PostureTask(m, cost=1e-3); post.set_target_from_configuration(cfg)
    limits = [mink.ConfigurationLimit(m)]
    t0 = time.perf_counter(); n = 0
    for it in range(150):
        for ft, t_ in tasks:
            # desired body origin = point - R_now @ local (keeps the current orientation)
            R = cfg.data.xmat[t_.body].reshape(3,3)
            pos = t_.point - R @ t_.local_point
            ft.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R), pos))
        v = mink.solve_ik(cfg, [ft for ft, _ in tasks] + [post], dt=1.0, solver="daqp", damping=1e-5, limits=limits)
        cfg.integrate_inplace(v, 1.0); n += 1
        if np.linalg.norm(v) < 1e-4: break
    ts.append(time.perf_counter() - t0); its.append(n)
    d.qpos[:] = cfg.q; mujoco.mj_forward(m, d)
    errs.append(max(np.linalg.norm(d.xpos[t_.body] + d.xmat[t_.body].reshape(3,3) @ t_.local_point - t_.point) for t_ in tg))
print("mink + daqp: median %.1f ms per solve, iterations median %d, worst position err %.2e m" % (1e3*np.median(ts), int(np.median(its)), max(errs)))

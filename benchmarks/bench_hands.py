"""Hand grasps (issue 13): certified hand grasps per second, simulated success, penetration.

For each hand (the built-in hand, from its power example on the cylinder, and from its
fingertip example on the box for the box; the Allegro URDF, from its closed example on the
mug, and for the box from the shipped pinch ``exgrasp/hands/data/allegro-box-pinch.json``)
and each of three built-in objects (cylinder, box, mug): regions of the example on the object
(gravity task, beta 0.3, 4000 samples), then ``fit_hand_grasps`` for K = 10 grasps (at most
200 tries), each simulated with the protocol of :mod:`exgrasp.hands.simulate`. Columns:

* ``found``/``tried``, ``grasps_per_s``: found over the fit's wall time (set-up, IK,
  collision, certification; regions and simulation excluded), ``grasps_per_cpu_s`` the
  same over its CPU time (this process; steadier on a shared machine), ``ms_ik`` ... per try;
  medians of RUNS fits, one process and WORKERS worker processes alternately
  (``fit_with_workers``); ``*_w2`` the same with two workers (wall time includes starting
  them; CPU time adds the workers' own, set-up and every try they ran, counted or not;
  ``tries_run_w2``: tries the workers ran, ``found_tried_w2`` those counted). The first
  row is the one-off start of the workers' forkserver;
* ``certified_lp``: fraction of returned grasps whose certified contacts pass the LP of
  Definition 5 (``quality_lp``, independent of the hull and membership code) at beta Q(G);
* ``max_pen_mm``: deepest hand-object penetration of a returned grasp;
* ``sim_success``: returned grasps that hold in all six directions;
* ``random_success``: the same IK and physical checks with targets drawn anywhere on
  the surface instead of from the regions (no certificate), simulated alike;
* ``example_success``: the example's own grasp on its object, simulated;
* ``repairs``: tries of the first fit repaired after a contact slid out of its region
  (:data:`exgrasp.hands.fit.REPAIR_ITERATIONS`); ``pushes``: those pushed out after a
  penetration over the limit (:data:`exgrasp.hands.fit.PUSH_ITERATIONS`).

``python benchmarks/bench_hands.py --only allegro:box`` runs that row alone (``exhand`` or
``allegro``, then the object). ``python benchmarks/bench_hands.py --fits``: the fit alone,
seeds 0-4 per case (:func:`fits`), for comparing the fit's code before and after a change
(put the older ``src`` first on ``PYTHONPATH``).

Needs the ``sim`` extra; without MuJoCo one row says so.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from exgrasp.tol import PHYSICS

ROOT = Path(__file__).resolve().parents[1]
ALLEGRO = ROOT.parent / "shared" / "hands" / "allegro" / "allegro_right.urdf"
OBJECTS = ("cylinder", "box", "mug")
COUNT = 10
TRIES = 200
BETA = 0.3
RUNS = 3
"""Fits per case and worker count (one and WORKERS workers alternately); rates are medians."""
WORKERS = 2


def _median(values: list[float]) -> float | None:
    return round(float(np.median(values)), 2) if values else None


def _example(hand_spec: str, target: str):
    """The example a hand's fits on ``target`` start from."""
    from exgrasp.hands.app import builtin_hand_example
    from exgrasp.hands.example import hand_example
    from exgrasp.hands.model import load_hand
    from exgrasp.mesh.builtin import builtin_object

    if hand_spec == "builtin:exhand":
        name = "exhand-box-fingertip" if target == "box" else "exhand-cylinder-power"
        ex, obj = builtin_hand_example(name)
        return load_hand(hand_spec), ex, obj
    hand = load_hand(hand_spec)
    if target == "box":  # the mug example's regions are empty on the box: the shipped pinch
        from exgrasp.hands.pinch import ALLEGRO_BOX_PINCH  # (not in older code: see fits())
        from exgrasp.hands.pose import load_pose

        wrist, joints = load_pose(str(ALLEGRO_BOX_PINCH), hand)
        return hand, hand_example(hand, builtin_object("box"), wrist=wrist, joints=joints), "builtin:box"
    return hand, hand_example(hand, builtin_object("mug"), close=True), "builtin:mug"


def _random_targets(hand, family, obj, tries: int, seed: int = 1) -> list:
    """Configurations from targets anywhere on the surface that pass the physical checks."""
    import mujoco
    from scipy.spatial.transform import Rotation

    from exgrasp.hands.fit import MAX_SHIFT, MAX_TURN, NEAREST, kabsch, link_targets
    from exgrasp.hands.ik import Target, solve_ik
    from exgrasp.hands.pose import check_posture, compose
    from exgrasp.hands.scene import build_scene, read_contacts, rest_self_pairs
    from exgrasp.mesh.objects import sample_surface

    ex = family.example
    wrist0, joints0 = check_posture(dict(ex.hand), hand, "example")
    scene = build_scene(hand, obj, margin=PHYSICS.detect_margin, excludes=rest_self_pairs(hand))
    q_ref = scene.joint_vector(joints0)
    scene.set_configuration(wrist0, q_ref)
    per = link_targets(scene, ex, ex.links)
    pts, nrm = sample_surface(obj, 4000, seed=seed)[:2]
    rng = np.random.default_rng(seed)
    com = obj.center_of_mass
    out = []
    for _ in range(tries):
        turn = Rotation.from_rotvec(rng.normal(size=3) / np.sqrt(3) * rng.uniform(0, MAX_TURN))
        moved = (ex.positions - com) @ turn.as_matrix().T + com + rng.uniform(-MAX_SHIFT, MAX_SHIFT, 3)
        targets, tp = [], []
        for n, (b, a, u) in enumerate(per):
            near = np.argsort(np.linalg.norm(pts - moved[n], axis=1))[:NEAREST]
            k = int(rng.choice(near))
            targets.append(Target(b, a, u, pts[k], nrm[k]))
            tp.append(pts[k])
        r, t = kabsch(ex.positions, np.array(tp))
        scene.set_configuration(compose(r, t, wrist0), q_ref)
        solve_ik(scene, targets, q_ref)
        mujoco.mj_forward(scene.model, scene.data)
        contacts, self_pen = read_contacts(scene)
        if (not len(contacts) or -contacts.distances.min() > PHYSICS.penetration
                or self_pen > PHYSICS.self_penetration):
            continue
        touching = {lk for lk, d in zip(contacts.links, contacts.distances, strict=True)
                    if d <= PHYSICS.touch}
        if set(ex.links) <= touching:
            out.append((scene.wrist(), scene.joints()))
    return out


def _case_regions(ex, target: str, folder: Path) -> Path:
    """regions.json of the example on ``target`` (gravity task, beta BETA, 4000 samples)."""
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.io import dumps, grasp_to_dict

    path = folder / "example.json"
    path.write_text(dumps(grasp_to_dict(ex.grasp)))
    out = folder / target
    run_regions(str(path), f"builtin:{target}", "gravity", "quality", BETA, "sample", 4000, 0, str(out),
                render=False)
    return out


def _case(hand, ex, ex_obj: str, target: str, folder: Path) -> dict:
    from exgrasp.core.family import Family
    from exgrasp.core.quality import quality_lp
    from exgrasp.hands.parallel import fit_with_workers
    from exgrasp.hands.simulate import simulate_grasp
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.regions.file import load_regions
    from exgrasp.sim.scene import convex_pieces

    out = _case_regions(ex, target, folder)
    rf = load_regions(str(out / "regions.json"))
    fam = Family.build(rf.example, rf.task, rf.goal, rf.beta)
    obj = builtin_object(target)
    obj = obj.translated(np.asarray(rf.data["object"]["center_of_mass"]) - obj.center_of_mass)
    pieces = convex_pieces(obj)
    fits = {1: [], WORKERS: []}
    for _ in range(RUNS):  # one and two workers back to back, RUNS times
        for n in fits:
            cpu0 = time.process_time()
            r = fit_with_workers(fam, rf.regions, hand, obj, COUNT, max_tries=TRIES, workers=n)
            # this process, and for workers their own CPU (set-up and every try they ran)
            fits[n].append((r, time.process_time() - cpu0 + r.timings.get("cpu", 0.0)))
    res = fits[1][0][0]
    rates = {n: (_median([len(r.grasps) / r.timings["total"] for r, _ in runs if r.grasps]),
                 _median([len(r.grasps) / c for r, c in runs if r.grasps and c > 0]))
             for n, runs in fits.items()}
    par = fits[WORKERS][0][0]
    beta_q = rf.beta * quality_lp(rf.example.extremes()[0], rf.task.points)

    def lp_ok(grasps) -> int:
        ok = 0
        for g in grasps:
            c = g.certificate
            w = rf.example.with_contacts(c.contacts.points[c.chosen], c.contacts.normals[c.chosen])
            ok += quality_lp(w.extremes()[0], rf.task.points) >= beta_q * (1 - 1e-7)
        return ok

    t0 = time.perf_counter()
    sims = [simulate_grasp(hand, obj, g.wrist, g.joints, pieces=pieces)["success"] for g in res.grasps]
    sim_s = time.perf_counter() - t0
    rand = _random_targets(hand, fam, obj, tries=40)[:COUNT]
    rand_ok = [simulate_grasp(hand, obj, w, j, pieces=pieces)["success"] for w, j in rand]
    tried = max(res.tried, 1)
    row = {
        "bench": "hands", "hand": hand.source.split("/")[-1], "example_on": ex_obj.split(":")[-1],
        "object": target, "found": len(res.grasps), "tried": res.tried,
        "empty_regions": list(res.empty),
        "grasps_per_s": rates[1][0],
        "grasps_per_cpu_s": rates[1][1],
        f"found_tried_w{WORKERS}": f"{len(par.grasps)}/{par.tried}",
        f"grasps_per_s_w{WORKERS}": rates[WORKERS][0],
        f"grasps_per_cpu_s_w{WORKERS}": rates[WORKERS][1],
        f"tries_run_w{WORKERS}": int(par.timings.get("computed", 0)),
        "ms_ik": round(1e3 * res.timings.get("ik", 0.0) / tried, 1),
        "ms_collision": round(1e3 * res.timings.get("collision", 0.0) / tried, 2),
        "ms_certify": round(1e3 * res.timings.get("certify", 0.0) / tried, 1),
        "ms_sim_per_grasp": round(1e3 * sim_s / max(len(sims), 1), 1),
        "certified_lp": f"{lp_ok(res.grasps)}/{len(res.grasps)}",
        "max_pen_mm": round(1e3 * max((g.penetration for g in res.grasps), default=0.0), 3),
        f"certified_lp_w{WORKERS}": f"{lp_ok(par.grasps)}/{len(par.grasps)}",
        f"max_pen_mm_w{WORKERS}": round(1e3 * max((g.penetration for g in par.grasps), default=0.0), 3),
        "sim_success": f"{sum(sims)}/{len(sims)}",
        "random_success": f"{sum(rand_ok)}/{len(rand_ok)}",
        "rejected": res.rejected,
        "repairs": int(res.timings.get("repairs", 0)),
        "pushes": int(res.timings.get("pushes", 0)),
    }
    return row


def _warm_up(folder: Path) -> dict:
    """Start the worker processes' forkserver once (it imports numpy, scipy, MuJoCo and
    exgrasp, once per process); the rows' fits then start their workers from it."""
    from exgrasp.core.family import Family
    from exgrasp.hands.parallel import fit_with_workers
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.regions.file import load_regions

    hand, ex, _ = _example("builtin:exhand", "cylinder")
    rf = load_regions(str(_case_regions(ex, "cylinder", folder) / "regions.json"))
    fam = Family.build(rf.example, rf.task, rf.goal, rf.beta)
    t0 = time.perf_counter()
    fit_with_workers(fam, rf.regions, hand, builtin_object("cylinder"), 1, max_tries=TRIES,
                     workers=WORKERS)
    return {"bench": "hands", "note": "first fit with workers in this process (starts the "
            "forkserver)", "s": round(time.perf_counter() - t0, 3)}


def run(only: str | None = None) -> list[dict]:
    """One row per hand and object (see the module docstring); ``only``: ``HAND:OBJECT`` (``exhand``
    or ``allegro``) for that row alone."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return [{"bench": "hands", "note": "skipped: pip install -e '.[sim]' (in the exgrasp checkout)"}]
    from exgrasp.hands.simulate import simulate_grasp
    from exgrasp.mesh.load import load_object

    rows = []
    with warnings.catch_warnings(), tempfile.TemporaryDirectory(prefix="exgrasp-bench-hands-") as tmp:
        warnings.simplefilter("ignore")
        rows.append(_warm_up(Path(tmp)))
        for spec in ("builtin:exhand", str(ALLEGRO)):
            for target in OBJECTS:
                name = f"{'exhand' if spec == 'builtin:exhand' else 'allegro'}:{target}"
                if only is not None and only != name:
                    continue
                hand, ex, ex_obj = _example(spec, target)
                own = simulate_grasp(hand, load_object(ex_obj), ex.wrist, ex.joints)["success"]
                folder = Path(tmp) / f"{len(rows)}"
                folder.mkdir()
                row = _case(hand, ex, ex_obj, target, folder)
                row["example_success"] = bool(own)
                rows.append(row)
    return rows


FIT_SEEDS = 5
"""``--fits``: seeds 0 .. FIT_SEEDS - 1 per case."""


def fits() -> list[dict]:
    """``--fits``: the fit alone, for before/after comparisons of its code. Per case (the rows
    of :func:`run` whose regions are not empty), one warm-up fit (seed 99), then K = 10 fits for
    seeds 0 .. FIT_SEEDS - 1 in this process: found and tried summed, grasps per wall and per
    CPU second (this process) and the fit's own timers (set-up ms, IK, collision, certify ms
    per try), medians over the seeds. Only public calls that the fit has had since issue 13
    (``fit_hand_grasps`` and its ``timings``), so the same script times older code put first
    on ``PYTHONPATH``."""
    from exgrasp.core.family import Family
    from exgrasp.hands.fit import fit_hand_grasps
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.regions.file import load_regions

    rows = []
    with warnings.catch_warnings(), tempfile.TemporaryDirectory(prefix="exgrasp-bench-fits-") as tmp:
        warnings.simplefilter("ignore")
        for spec, target in (("builtin:exhand", "cylinder"), ("builtin:exhand", "box"),
                             ("builtin:exhand", "mug"), (str(ALLEGRO), "cylinder"),
                             (str(ALLEGRO), "mug")):
            hand, ex, ex_obj = _example(spec, target)
            folder = Path(tmp) / f"{len(rows)}"
            folder.mkdir()
            rf = load_regions(str(_case_regions(ex, target, folder) / "regions.json"))
            fam = Family.build(rf.example, rf.task, rf.goal, rf.beta)
            obj = builtin_object(target)
            obj = obj.translated(np.asarray(rf.data["object"]["center_of_mass"]) - obj.center_of_mass)
            fit_hand_grasps(fam, rf.regions, hand, obj, COUNT, max_tries=TRIES, seed=99)
            per = []
            for seed in range(FIT_SEEDS):
                cpu0, t0 = time.process_time(), time.perf_counter()
                r = fit_hand_grasps(fam, rf.regions, hand, obj, COUNT, max_tries=TRIES, seed=seed)
                wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
                t, n = r.timings, max(r.tried, 1)
                per.append((len(r.grasps), r.tried, len(r.grasps) / wall, len(r.grasps) / cpu,
                            1e3 * t.get("setup", 0.0), 1e3 * t.get("ik", 0.0) / n,
                            1e3 * t.get("collision", 0.0) / n, 1e3 * t.get("certify", 0.0) / n))
            a = np.array(per)
            med = np.median(a, axis=0)
            rows.append({"bench": "hands-fits", "hand": hand.source.split("/")[-1],
                         "example_on": ex_obj.split(":")[-1], "object": target,
                         "found": int(a[:, 0].sum()), "tried": int(a[:, 1].sum()),
                         "grasps_per_s": round(float(med[2]), 1),
                         "grasps_per_cpu_s": round(float(med[3]), 1),
                         "ms_setup": round(float(med[4]), 1), "ms_ik": round(float(med[5]), 2),
                         "ms_collision": round(float(med[6]), 2),
                         "ms_certify": round(float(med[7]), 2)})
    return rows


if __name__ == "__main__":
    import sys

    args = sys.argv[1:]
    only = args[args.index("--only") + 1] if "--only" in args else None
    for r in fits() if "--fits" in args else run(only):
        print(r, flush=True)

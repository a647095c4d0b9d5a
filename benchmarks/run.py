"""``make bench``: every speed target of issue 3, the paper's figures beside them, a table.

Writes ``benchmarks/results.json``. Each case is run several times in this
process (imports and first-call set-up excluded by one warm-up run); the table
gives the median, min and max wall time, the peak memory of one extra run
(``tracemalloc``, or the peak RSS of a child process for the 10^6-sample case),
the paper's figure, the ratio paper / median and whether the target is met.
Benchmarks are not tests: nothing here asserts a timing.

Every ``benchmarks/bench_*.py`` module with ``run() -> list[dict]`` is run too
and its rows are printed and stored under ``modules``.

Wall times on a shared machine include waiting for the CPU; the ``cpu med``
column (process CPU time, median) is what the code itself costs. The load
average at the start is stored with the results.

Options: ``--quick`` (fewer repeats, smaller growth sweep), ``--only NAME``
(cases whose name contains NAME), ``--out PATH``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))

from exgrasp.core.contact import ContactModel  # noqa: E402
from exgrasp.core.family import Family  # noqa: E402
from exgrasp.core.grasp import Grasp  # noqa: E402
from exgrasp.core.membership.blas import single_threaded_blas  # noqa: E402
from exgrasp.core.membership.kernel import kernel_enabled, use_kernel  # noqa: E402
from exgrasp.core.task import ball_task, gravity_task  # noqa: E402
from exgrasp.mesh.builtin import builtin_object  # noqa: E402
from exgrasp.mesh.examples import builtin_example  # noqa: E402
from exgrasp.mesh.objects import ObjectMesh, sample_surface  # noqa: E402
from exgrasp.regions import compute_regions  # noqa: E402
from exgrasp.regions.draw import draw_grasps, grasp_quality  # noqa: E402

HARD = ContactModel("hard", 0.5, 6)


# --------------------------------------------------------------------------- helpers


def _measure(fn, repeats: int, memory: bool = True, reference=None) -> dict:
    """Median / min / max seconds of ``fn()`` over ``repeats`` runs (after one warm-up).

    With ``reference`` (a function), it is timed once after every run of ``fn``, and its
    median is returned as ``reference_median``: the same moments of the same run, so a
    row slowed by the machine shows a slowed reference beside it.
    """
    info = fn()
    times, cpu, ref = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        c0 = time.process_time()
        info = fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        if reference is not None:
            t0 = time.perf_counter()
            reference()
            ref.append(time.perf_counter() - t0)
    peak = None
    if memory:
        tracemalloc.start()
        fn()
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return {"median": float(np.median(times)), "min": float(min(times)),
            "max": float(max(times)), "runs": repeats, "peak_mb": peak,
            "cpu_median": float(np.median(cpu)),
            "info": info if isinstance(info, dict) else {},
            **({"reference_median": float(np.median(ref))} if ref else {})}


def _fibonacci(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5**0.5) * i
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)


def sphere_example(n: int, radius: float = 0.05) -> Grasp:
    """``n`` hard contacts (mu 0.5, L 6) spread evenly over a sphere about the origin."""
    d = _fibonacci(n)
    return Grasp(d * radius, d, (HARD,))


def torus(major: float = 0.07, minor: float = 0.03) -> ObjectMesh:
    """A torus about z (trimesh, 64 x 32 sections: 2,048 vertices), for issue 14's sampling row."""
    import trimesh

    m = trimesh.creation.torus(major_radius=major, minor_radius=minor, major_sections=64,
                               minor_sections=32)
    return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64),
                      f"torus({major}, {minor})", np.asarray(m.center_mass), True)


def icosphere(subdivisions: int, radius: float = 0.05) -> ObjectMesh:
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64),
                      f"icosphere({subdivisions})", np.zeros(3), True)


def _row(name, metric, m, paper=None, target=None, unit="s", note="", value=None):
    value = m["median"] if value is None else value
    ratio = (paper / value) if (paper is not None and value) else None
    met = None if target is None else bool(value <= target)
    return {"case": name, "metric": metric, "unit": unit, "median": value, "min": m.get("min"),
            "max": m.get("max"), "runs": m.get("runs"), "peak_mb": m.get("peak_mb"),
            "cpu_median": m.get("cpu_median"),
            "paper": paper, "ratio": ratio, "target": target, "met": met, "note": note,
            "info": m.get("info", {}),
            **({"reference_median": m["reference_median"]} if "reference_median" in m else {})}


def bare_convex_hull(example):
    """A function running scipy's ``ConvexHull`` (Qhull ``Q0 Qt``, icrcpp's options; plus the
    volume and area it always computes) of the example's wrenches and the origin, the points
    ``Family.build`` gives Qhull: an uncertified hull as a scipy user gets it, run beside
    the rows as a reference for the machine's speed at that moment."""
    from scipy.spatial import ConvexHull

    w = example.extremes()[0]
    points = np.vstack([w, np.zeros((1, w.shape[1]))])
    return lambda: ConvexHull(points, qhull_options="Q0")


# --------------------------------------------------------------------------- cases


def case_projection(repeats: int) -> list[dict]:
    """Footnote 3: 8 hard contacts, mu 0.5, L 6, gravity K 4; hull + epsilon + projection."""
    g = builtin_example("octahedron-8-hard")
    rows = []
    for obj_name, paper, target in (("octahedron", 50.0, 0.05), ("bowl", 660.0, 1.0)):
        obj = builtin_object(obj_name)
        for construction in ("certified", "hull"):
            def run(obj=obj, construction=construction):
                with single_threaded_blas():
                    fam = Family.build(g, gravity_task(), "quality", 0.8)
                    r = compute_regions(fam, obj, method="project", construction=construction,
                                        samples=200)
                return {"hull_s": fam.timings["hull"], "regions_s": r.timings["regions"],
                        "facets": fam.hull.n_facets, "faces": r.params["faces"],
                        "area_cm2": [round(a * 1e4, 4) for a in r.extra["areas"]],
                        "hull_area_cm2": [round(a * 1e4, 4) for a in r.extra["hull_areas"]]}
            m = _measure(run, repeats)
            note = ("every patch point certified (default)" if construction == "certified"
                    else "eqs. 38-39 as printed; leaks with friction")
            rows.append(_row(f"projection {obj_name} ({construction})", "total s (hull incl.)", m,
                             paper, target, note=note))
    return rows


def fine_cylinder(sections: int = 1024, radius: float = 0.03, height: float = 0.1) -> ObjectMesh:
    """A cylinder whose side trimesh merges into one facet (issue 9)."""
    import trimesh

    from exgrasp.mesh.geometry import volume_centroid

    m = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    v, f = np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
    return ObjectMesh(v, f, f"cylinder-{sections}", volume_centroid(v, f)[1], True)


def cylinder_example(contacts: int, radius: float = 0.03, height: float = 0.1) -> Grasp:
    """Side contacts (radial normals) and, from 6 on, one on each cap; hard, mu 0.5."""
    side = contacts - 2 if contacts >= 6 else contacts
    t = np.radians(np.arange(side) * 360.0 / side + 7.0)
    z = 0.25 * height * np.sin(np.arange(side) * 2.1)
    pos = np.column_stack([radius * np.cos(t), radius * np.sin(t), z])
    nor = np.column_stack([np.cos(t), np.sin(t), np.zeros(side)])
    if side < contacts:
        pos = np.vstack([pos, [[0.01, 0.0, height / 2], [-0.01, 0.005, -height / 2]]])
        nor = np.vstack([nor, [[0, 0, 1.0], [0, 0, -1.0]]])
    return Grasp(pos, nor, (ContactModel("hard", 0.5, 6),), np.zeros(3), radius)


def case_fine_cylinder(repeats: int) -> list[dict]:
    """Issue 9: --method project on a 1024-section cylinder (was 17.7 min, all side regions empty)."""
    obj = fine_cylinder(1024)
    rows = []
    for contacts in (4, 8):
        g = cylinder_example(contacts)

        def run(g=g):
            with single_threaded_blas():
                fam = Family.build(g, gravity_task(), "quality", 0.5)
                r = compute_regions(fam, obj, method="project", samples=200)
            return {"hull_s": fam.timings["hull"], "regions_s": r.timings["regions"],
                    "faces": r.params["faces"], "faces_split": r.params["faces_split"],
                    "area_cm2": [round(a * 1e4, 4) for a in r.extra["areas"]]}
        m = _measure(run, repeats)
        rows.append(_row(f"projection cylinder-1024, {contacts} contacts", "total s (hull incl.)",
                         m, None, 30.0, note="side split into 1024 planar faces (issue 9)"))
    return rows


def case_sampling(repeats: int) -> list[dict]:
    """Decisions per second, N 8, L 6: 100,000 area samples x 8 contacts."""
    g = builtin_example("octahedron-8-hard")
    rows = []
    for obj_name in ("octahedron", "bowl", "torus"):
        obj = torus() if obj_name == "torus" else builtin_object(obj_name)
        fam = Family.build(g, gravity_task(), "quality", 0.8)

        def run(obj=obj, fam=fam):
            with single_threaded_blas():
                r = compute_regions(fam, obj, samples=100_000)
            return {"stats": vars(r.stats).copy()}
        m = _measure(run, repeats)
        rate = 800_000 / m["median"]
        seconds = dict(m)
        m = {**m, "min": 800_000 / seconds["max"], "max": 800_000 / seconds["min"],
             "cpu_median": 800_000 / seconds["cpu_median"]}
        rows.append(_row(f"sampling {obj_name} 1e5 x 8", "decisions / s (higher wins)", m,
                         None, None, unit="1/s", value=rate,
                         note=f"median {seconds['median']:.3f} s; target >= 2e6 / s (issue 14)") | {
            "target": 2e6, "met": bool(rate >= 2e6), "ratio": None})
    # peak memory for 10^6 samples, in a child process (peak RSS of the whole process)
    # Peak RSS of this process's own memory: /proc/self/status VmHWM. ru_maxrss is not it
    # on Linux: it keeps the high-water mark of the parent at fork across exec, so it
    # reported the bench's own size (289 MB or 549 MB, depending on what ran before).
    code = ("import resource,time;from exgrasp.core.membership.blas import single_threaded_blas;"
            "\ndef peak_rss_mb():\n"
            " try:\n"
            "  for line in open('/proc/self/status'):\n"
            "   if line.startswith('VmHWM:'): return int(line.split()[1])/1024\n"
            " except OSError: pass\n"
            " return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss/1024\n"
            "from exgrasp.mesh.examples import builtin_example;from exgrasp.core.family import Family;"
            "from exgrasp.core.task import gravity_task;from exgrasp.mesh.builtin import builtin_object;"
            "from exgrasp.regions import compute_regions;"
            "fam=Family.build(builtin_example('octahedron-8-hard'),gravity_task(),'quality',0.8);"
            "t=time.perf_counter()\nwith single_threaded_blas():\n"
            " r=compute_regions(fam,builtin_object('octahedron'),samples=1_000_000)\n"
            "print(time.perf_counter()-t, peak_rss_mb())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT / "src"),
                              **({} if kernel_enabled() else {"EXGRASP_KERNEL": "numpy"})},
                         timeout=900)
    if out.returncode == 0:
        secs, rss = (float(x) for x in out.stdout.split())
        rows.append(_row("sampling octahedron 1e6 x 8", "peak RSS MB", {"runs": 1}, None, 1024.0,
                         unit="MB", value=rss,
                         note=f"{secs:.2f} s, {8e6 / secs:.3g} decisions / s (one run)"))
    else:
        rows.append(_row("sampling octahedron 1e6 x 8", "peak RSS MB", {"runs": 0}, None, 1024.0,
                         unit="MB", value=float("nan"), note=out.stderr.strip()[-200:]))
    return rows


def case_hull(repeats: int) -> list[dict]:
    """Hull + epsilon (``Family.build``) of footnote 3: 8 hard contacts, gravity, beta 0.8."""
    g = builtin_example("octahedron-8-hard")

    def run():
        with single_threaded_blas():
            fam = Family.build(g, gravity_task(), "quality", 0.8)
        return {"facets": fam.hull.n_facets, "hull_s": fam.timings["hull"],
                "epsilon_s": fam.timings["epsilon"]}
    # milliseconds on a shared VM: many runs, median, and scipy's bare hull beside each
    m = _measure(run, max(repeats, 31), reference=bare_convex_hull(g))
    return [_row("hull + epsilon octahedron 8 hard", "s", m, 0.0045, 0.005,
                 note="Qhull Q0 first, certified; paper column = icrcpp's hull (4.5 ms, "
                      f"2,400 facets); scipy ConvexHull alone {m['reference_median'] * 1e3:.2f} "
                      "ms beside it")]


def case_vertices(repeats: int) -> list[dict]:
    """icrcpp's setup: 8 contacts, a 2,562-vertex icosphere, every vertex decided, hull included."""
    g = sphere_example(8)
    obj = icosphere(4)

    def run():
        with single_threaded_blas():
            t0 = time.perf_counter()
            fam = Family.build(g, ball_task(), "quality", 0.5)
            t1 = time.perf_counter()
            r = compute_regions(fam, obj, at="vertices", samples=1)
            t2 = time.perf_counter()
        return {"hull_s": t1 - t0, "regions_s": t2 - t1, "vertices": len(obj.vertices),
                "facets": fam.hull.n_facets, "members": int(r.members.sum())}
    hull_alone = bare_convex_hull(g)
    m = _measure(run, max(repeats, 21), reference=hull_alone)  # ms on a shared VM: median

    def run_connected():
        with single_threaded_blas():
            t0 = time.perf_counter()
            fam = Family.build(g, ball_task(), "quality", 0.5)
            t1 = time.perf_counter()
            r = compute_regions(fam, obj, at="vertices", samples=1, connected=True)
            t2 = time.perf_counter()
        return {"hull_s": t1 - t0, "regions_s": t2 - t1, "vertices": len(obj.vertices),
                "decided": r.stats.candidates, "members": int(r.members.sum())}
    mc = _measure(run_connected, max(repeats, 21), reference=hull_alone)
    alone = f"; scipy ConvexHull alone {mc['reference_median'] * 1e3:.2f} ms beside it"
    return [_row("vertices 8 x 2562 (hull incl.)", "total s", m, 0.009, 0.030,
                 note="every vertex decided; icrcpp (C++, region growth from the prototype) "
                      "~9 ms on this machine (hull 4.5 ms); paper column = icrcpp"),
            _row("vertices 8 x 2562 --connected (hull incl.)", "total s", mc, 0.009, 0.009,
                 note="grown from the example's contacts, only the frontier decided; "
                      "paper column = icrcpp" + alone)]


def case_rejection(repeats: int, budget_s: float) -> list[dict]:
    """1000 grasps that meet beta Q(G) on the mug (gravity): regions vs random contact sets."""
    g = builtin_example("mug-5-hard")
    mug = builtin_object("mug")
    beta = 0.8

    def regions_way():
        with single_threaded_blas():
            fam = Family.build(g, gravity_task(), "quality", beta)
            r = compute_regions(fam, mug, samples=20000)
            from exgrasp.regions.draw import RegionPoints

            pts = [RegionPoints(*r.points(n)) for n in range(r.n_contacts)]
            grasps = draw_grasps(g, pts, 1000, seed=1)
        return {"grasps": len(grasps), "guarantee": fam.guaranteed_quality}
    m = _measure(regions_way, repeats, memory=False)
    fam = Family.build(g, gravity_task(), "quality", beta)
    bound = fam.guaranteed_quality
    task = fam.task
    rng = np.random.default_rng(0)
    tried = accepted = 0
    t0 = time.perf_counter()
    while accepted < 1000 and time.perf_counter() - t0 < budget_s:
        pos, nor, _ = sample_surface(mug, g.n_contacts, seed=rng)
        cand = Grasp(pos, nor, g.models, mug.center_of_mass, g.torque_scale)
        tried += 1
        if grasp_quality(cand, task) >= bound:
            accepted += 1
    elapsed = time.perf_counter() - t0
    rate = accepted / tried
    per_grasp = elapsed / accepted if accepted else float("inf")
    projected = per_grasp * 1000 if accepted else elapsed / (1.0 / tried) * 1000
    ratio = projected / m["median"]
    note = (f"random sets: {tried} tried, {accepted} accepted (rate {rate:.2e}) in {elapsed:.1f} s;"
            f" 1000 grasps would take {projected:.3g} s"
            + ("" if accepted >= 1000 else " (extrapolated)" if accepted else " (lower bound)"))
    row = _row("rejection vs regions, mug gravity", "regions s for 1000 grasps", m, None, None,
               note=note)
    row.update({"ratio": ratio, "target": 10.0, "met": bool(ratio >= 10.0),
                "info": {"acceptance_rate": rate, "tried": tried, "accepted": accepted,
                         "rejection_seconds_for_1000": projected, "speedup": ratio}})
    return [row]


def case_growth(quick: bool) -> list[dict]:
    """Time of each stage against N contacts on a sphere, fitted as c N^k."""
    ns = [4, 8, 16] if quick else [4, 6, 8, 12, 16, 24, 32]
    nproj = [4, 6, 8] if quick else [4, 6, 8, 12]
    sphere = builtin_object("sphere")
    coarse = icosphere(2)
    stages: dict[str, list[tuple[int, float]]] = {"hull+epsilon": [], "sampling 10k": [],
                                                  "projection (320 faces)": []}
    for n in ns:
        g = sphere_example(n)
        with single_threaded_blas():
            t0 = time.perf_counter()
            fam = Family.build(g, ball_task(), "quality", 0.5)
            t1 = time.perf_counter()
            compute_regions(fam, sphere, samples=10_000)
            t2 = time.perf_counter()
            stages["hull+epsilon"].append((n, t1 - t0))
            stages["sampling 10k"].append((n, t2 - t1))
            if n in nproj:
                t3 = time.perf_counter()
                compute_regions(fam, coarse, method="project", samples=100)
                stages["projection (320 faces)"].append((n, time.perf_counter() - t3))
    rows = []
    for stage, pts in stages.items():
        x = np.log([p[0] for p in pts])
        y = np.log([max(p[1], 1e-9) for p in pts])
        k, c = np.polyfit(x, y, 1)
        rows.append(_row(f"growth: {stage}", "exponent k in t = c N^k", {"runs": 1}, None, None,
                         unit="", value=float(k),
                         note="N, s: " + ", ".join(f"{a}: {b:.3g}" for a, b in pts)))
        rows[-1]["info"] = {"points": pts, "c": float(np.exp(c))}
    return rows


# --------------------------------------------------------------------------- modules


def run_modules() -> dict[str, list[dict]]:
    """``run()`` of every ``benchmarks/bench_*.py``."""
    out: dict[str, list[dict]] = {}
    for path in sorted(HERE.glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        if spec is None or spec.loader is None:
            continue
        mod = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(mod)
            if hasattr(mod, "run"):
                out[path.stem] = list(mod.run())
        except Exception as exc:  # a broken module must not hide the other results
            out[path.stem] = [{"error": f"{type(exc).__name__}: {exc}"}]
    return out


# --------------------------------------------------------------------------- table


def _fmt(x, unit=""):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, float) and not np.isfinite(x):
        return "nan"
    if unit == "1/s":
        return f"{x:.3g}"
    return f"{x:.3g}"


def print_table(rows: list[dict], modules: dict[str, list[dict]]) -> None:
    head = (f"{'case':<40} {'metric':<28} {'median':>9} {'min':>9} {'max':>9} {'cpu med':>9} "
            f"{'peak MB':>8} {'paper':>8} {'ratio':>8} {'target':>8} {'met':>4}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['case']:<40} {r['metric']:<28} {_fmt(r['median'], r['unit']):>9} "
              f"{_fmt(r['min']):>9} {_fmt(r['max']):>9} {_fmt(r.get('cpu_median')):>9} "
              f"{_fmt(r['peak_mb']):>8} "
              f"{_fmt(r['paper']):>8} {_fmt(r['ratio']):>8} {_fmt(r['target']):>8} "
              f"{_fmt(r['met']):>4}")
        if r.get("note"):
            print(f"{'':<40} {r['note']}")
    for name, mrows in modules.items():
        print(f"\n{name}:")
        for r in mrows:
            print("  " + ", ".join(f"{k}={_fmt(v) if isinstance(v, float) else v}"
                                   for k, v in r.items()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, smaller sweeps")
    ap.add_argument("--only", default=None, help="run only cases whose name contains this")
    ap.add_argument("--out", default=str(HERE / "results.json"))
    ap.add_argument("--no-modules", action="store_true", help="skip benchmarks/bench_*.py")
    ap.add_argument("--kernel", choices=("auto", "numpy"), default="auto",
                    help="membership decisions by the compiled kernel when numba is installed "
                         "(auto) or by the numpy path")
    args = ap.parse_args(argv)
    if args.kernel == "numpy":
        with use_kernel(False):
            return _main(args)
    return _main(args)


def _main(args: argparse.Namespace) -> int:
    repeats = 3 if args.quick else 5
    load = list(os.getloadavg())
    cases = {
        "projection": lambda: case_projection(repeats),
        "fine-cylinder": lambda: case_fine_cylinder(3),
        "sampling": lambda: case_sampling(3),
        "hull": lambda: case_hull(repeats),
        "vertices": lambda: case_vertices(repeats),
        "rejection": lambda: case_rejection(3, 30.0 if args.quick else 120.0),
        "growth": lambda: case_growth(args.quick),
    }
    rows: list[dict] = []
    for name, fn in cases.items():
        if args.only and args.only not in name:
            continue
        rows += fn()
    modules = {} if (args.no_modules or args.only) else run_modules()
    print_table(rows, modules)
    print(f"\nmembership decisions: {'compiled kernel (numba)' if kernel_enabled() else 'numpy'}")
    doc = {"machine": {"platform": platform.platform(), "python": platform.python_version(),
                       "membership_kernel": "numba" if kernel_enabled() else "numpy",
                       "cpus": os.cpu_count(), "load_average_at_start": load,
                       "load_average_at_end": list(os.getloadavg())},
           "command": "make bench  (python benchmarks/run.py" + (" --quick" if args.quick else "")
                      + ")",
           "when": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "cases": rows, "modules": modules}
    Path(args.out).write_text(json.dumps(doc, indent=1, default=float))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

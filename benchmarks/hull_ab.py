"""CPU time of ``Family.build`` for the ``make bench`` hull rows, for old/new comparisons.

Two cases: ``octahedron`` (the octahedron example with 8 hard contacts, gravity task, goal
"quality", beta 0.8: the row ``hull + epsilon octahedron 8 hard`` of ``benchmarks/run.py``)
and ``vertices`` (``sphere_example(8)``, ball task, beta 0.5: the hull of the row
``vertices 8 x 2562``). ``--warmup`` builds, then the median and minimum CPU time
(``time.process_time``, user and system) of ``--runs`` builds, the minor page faults and
the system time per build. (A process whose C allocator gives memory back to the system
after every build, as a fresh one that built nothing bigger often does, pays a few hundred
page faults a build, 0.5-0.9 ms here; one that once freed a larger array pays none. By
default a 24 MB array is freed first, which puts the process in the second state, that of
``make bench``, whose earlier cases free far larger arrays; ``--fresh-malloc`` skips it.)

With ``--old SRC`` (the ``src`` folder of another tree, e.g. one made with ``git worktree
add /tmp/old main``), that tree's ``exgrasp`` is imported too, under its own module
objects, and the builds alternate old, new, old, new... in this one process, so that both
see the same machine load; the JSON line then holds both medians, their ratio and whether
the two trees' families agree bit for bit (facets, incidence, rho, epsilon, acceptance,
``Q(G)``). (The
old tree's modules are loaded first and set aside; this works because nothing on the
build path imports an ``exgrasp`` module inside a function.)

With ``--identity N`` nothing is timed: the built-in 3-D and planar examples under three
tasks each and every goal, and N seeded random grasps (frictionless, hard and soft
contacts, random tasks, goals and beta, every tenth nearly degenerate) are built by both
trees and, where numba is installed, by the new tree with the compiled loops off; the
JSON line lists the cases whose outcomes differ at all (families bit for bit, task
support and warnings; or the same error and message).

Prints one JSON line. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import resource
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np


def load_tree(src: str | None) -> SimpleNamespace:
    """What a build needs from the ``exgrasp`` at ``src`` (None: the one on ``sys.path``).

    A tree given by path is imported with the current ``exgrasp`` modules set aside and
    those restored afterwards, so each tree's functions keep their own modules.
    """
    saved = {k: v for k, v in sys.modules.items() if k == "exgrasp" or k.startswith("exgrasp.")}
    if src is not None:
        for k in saved:
            del sys.modules[k]
        sys.path.insert(0, str(Path(src).resolve()))
    try:
        family = importlib.import_module("exgrasp.core.family")
        task = importlib.import_module("exgrasp.core.task")
        examples = importlib.import_module("exgrasp.mesh.examples")
        blas = importlib.import_module("exgrasp.core.membership.blas")
        grasp = importlib.import_module("exgrasp.core.grasp")
        contact = importlib.import_module("exgrasp.core.contact")
        planar = importlib.import_module("exgrasp.planar.model")
        kernel = importlib.import_module("exgrasp.core.membership.kernel")
        tree = SimpleNamespace(
            root=str(Path(family.__file__).resolve().parents[3]),
            build=family.Family.build, blas=blas.single_threaded_blas,
            task=task, examples=examples, grasp=grasp.Grasp, model=contact.ContactModel,
            planar=planar, use_kernel=kernel.use_kernel, have_numba=kernel.HAVE_NUMBA,
            octahedron=(examples.builtin_example("octahedron-8-hard"), task.gravity_task(),
                        "quality", 0.8),
            vertices=(sphere_example(grasp.Grasp, contact.ContactModel, 8), task.ball_task(),
                      "quality", 0.5),
        )
    finally:
        if src is not None:
            sys.path.remove(str(Path(src).resolve()))
            for k in [k for k in sys.modules if k == "exgrasp" or k.startswith("exgrasp.")]:
                del sys.modules[k]
            sys.modules.update(saved)
    return tree


def sphere_example(grasp_type, model_type, n: int, radius: float = 0.05):  # noqa: ANN001, ANN201
    """``benchmarks/run.py``'s ``sphere_example``: n hard contacts evenly on a sphere."""
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    theta = np.pi * (1 + 5**0.5) * k
    normals = np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], 1)
    return grasp_type(normals * radius, normals, (model_type("hard", 0.5, 6),))


def same_family(a, b) -> bool:  # noqa: ANN001
    """Whether two builds agree bit for bit: facets, incidence, rho, epsilon, acceptance, Q."""
    def same(x, y) -> bool:  # noqa: ANN001
        return len(x) == len(y) and all(np.array_equal(u, v) for u, v in zip(x, y, strict=True))
    return bool(np.array_equal(a.hull.normals, b.hull.normals)
                and np.array_equal(a.hull.offsets, b.hull.offsets)
                and same(a.hull.incidence(), b.hull.incidence())
                and len(a.rho) == len(b.rho)
                and all(same(x, y) for x, y in zip(a.rho, b.rho, strict=True))
                and np.array_equal(a.epsilon, b.epsilon)
                and np.array_equal(a.acceptance, b.acceptance)
                and a.example_quality == b.example_quality
                and a.guaranteed_quality == b.guaranteed_quality)


def outcome(tree: SimpleNamespace, case: tuple) -> tuple:
    """``Family.build`` of one identity case on ``tree``: ``("ok", family, warnings)`` or
    ``("error", type name, message)``."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fam = tree.build(*case_args(tree, case))
        except Exception as exc:  # noqa: BLE001 - compared, never hidden
            return ("error", type(exc).__name__, str(exc))
    return ("ok", fam, tuple(str(w.message) for w in caught))


def same_outcome(a: tuple, b: tuple) -> bool:
    """Both errors with the same type and message, or both families bit for bit (task
    support and warnings included)."""
    if a[0] != b[0]:
        return False
    if a[0] == "error":
        return a[1:] == b[1:]
    return (same_family(a[1], b[1]) and np.array_equal(a[1].task_support, b[1].task_support)
            and a[2] == b[2])


def case_args(tree: SimpleNamespace, case: tuple) -> tuple:
    """The arguments of ``Family.build`` for an identity case, made with ``tree``'s classes."""
    kind = case[0]
    if kind == "builtin":
        _, name, task, goal, beta = case
        grasp = tree.examples.builtin_example(name)
    elif kind == "planar":
        _, name, task, goal, beta = case
        grasp = tree.planar.planar_example(name)
    else:  # ("random", positions, normals, model args, com, task, goal, beta)
        _, pos, nor, margs, com, task, goal, beta = case
        grasp = tree.grasp(pos, nor, (tree.model(*margs[:3], **margs[3]),), com, 1.0)
    return grasp, make_task(tree, task, grasp.wrench_dim), goal, beta


def make_task(tree: SimpleNamespace, task: tuple, dim: int):  # noqa: ANN201
    name, arg = task
    if name == "ball":
        return tree.task.ball_task(arg)
    if name == "gravity":
        return tree.task.gravity_task(up=arg)
    if name == "polytope":
        return tree.task.polytope_task(arg)
    if name == "planar-ball":
        return tree.planar.planar_ball_task(arg, dim=dim)
    return tree.planar.planar_gravity_task(up=arg, dim=dim)


def identity_cases(tree: SimpleNamespace, randoms: int, seed: int = 14) -> list[tuple]:
    """Built-in 3-D and planar examples under several tasks and every goal, then ``randoms``
    seeded random grasps (2-8 contacts of one random model, frictionless, hard or soft, on
    the built-in objects) with random tasks, goals and beta, some of them nearly
    degenerate (contacts almost on top of each other)."""
    goals = ("quality", "any-task", "closure")
    cases: list[tuple] = []
    for name in sorted(tree.examples.BUILTIN_EXAMPLES):
        for task in (("gravity", (0.0, 0.0, 1.0)), ("ball", 1.0), ("gravity", (0.3, -0.5, 0.8))):
            cases += [("builtin", name, task, goal, 0.8) for goal in goals]
    for name in sorted(tree.planar.PLANAR_EXAMPLES):
        for task in (("planar-gravity", (0.0, 1.0)), ("planar-ball", 1.0)):
            cases += [("planar", name, task, goal, 0.7) for goal in goals]
    rng = np.random.default_rng(seed)
    objects = ("mug", "bowl", "cylinder", "box")
    builtin_object = importlib.import_module("exgrasp.mesh.builtin").builtin_object
    sample_surface = importlib.import_module("exgrasp.mesh.objects").sample_surface
    for k in range(randoms):
        obj = builtin_object(objects[k % len(objects)])
        n = int(rng.integers(2, 9))
        pos, nor, _ = sample_surface(obj, n, seed=int(rng.integers(1 << 31)))
        if k % 10 == 9:  # nearly coincident contacts: Qhull's precision, joggle, refusals
            pos[1:] = pos[0] + 10.0 ** -rng.uniform(4, 9) * rng.normal(size=(n - 1, 3))
            nor[1:] = nor[0] + 10.0 ** -rng.uniform(4, 9) * rng.normal(size=(n - 1, 3))
        kind = str(rng.choice(["frictionless", "hard", "hard", "soft"]))
        margs: tuple = (("frictionless", 0.0, 1, {}) if kind == "frictionless" else
                        (kind, float(rng.choice([0.2, 0.5, 1.0])), int(rng.choice([3, 4, 6, 8])),
                         {"torsion": 0.01} if kind == "soft" else {}))
        task = (("polytope", rng.normal(size=(int(rng.integers(1, 7)), 6)) * [1, 1, 1, .05, .05, .05])
                if k % 3 == 0 else ("ball", 1.0) if k % 3 == 1 else
                ("gravity", tuple(rng.normal(size=3))))
        cases.append(("random", pos, nor, margs, obj.center_of_mass, task,
                      goals[int(rng.integers(3))], float(rng.uniform(0.2, 1.0))))
    return cases


def identity(trees: dict, randoms: int) -> dict:
    """Every identity case built by each tree (and by the new tree on its numpy path when
    numba is there): how many agree bit for bit with the old tree's build."""
    new = trees["new"]
    cases = identity_cases(new, randoms)
    out: dict = {"cases": len(cases)}
    errors = 0
    differ: dict[str, list[int]] = {"new": [], "new_numpy": []}
    with new.blas():
        for i, case in enumerate(cases):
            ref = outcome(trees["old"], case) if "old" in trees else None
            got = outcome(new, case)
            errors += got[0] == "error"
            if ref is not None and not same_outcome(ref, got):
                differ["new"].append(i)
            if new.have_numba:
                with new.use_kernel(False):
                    plain = outcome(new, case)
                if not same_outcome(got, plain):
                    differ["new_numpy"].append(i)
    out["refused_or_invalid"] = errors
    if "old" in trees:
        out["new_differs_from_old"] = differ["new"]
    if new.have_numba:
        out["compiled_differs_from_numpy_path"] = differ["new_numpy"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--case", choices=("octahedron", "vertices"), default="octahedron")
    parser.add_argument("--old", help="src folder of the tree to compare with (alternating)")
    parser.add_argument("--fresh-malloc", action="store_true",
                        help="leave the C allocator as a fresh process has it (by default one "
                             "24 MB array is freed first, as make bench's earlier cases do)")
    parser.add_argument("--identity", type=int, metavar="N", default=None,
                        help="instead of timing: build the built-in examples and N seeded random "
                             "ones with both trees (and the new tree's numpy path) and list the "
                             "cases whose results differ at all")
    args = parser.parse_args()
    if not args.fresh_malloc:
        # glibc raises its mmap and trim thresholds to the size of a freed mmapped block: from
        # then on the memory of a build is kept for the next, as in make bench's process
        np.ones(3_000_000).sum()
    trees = {"new": load_tree(None)}
    if args.old:
        trees = {"old": load_tree(args.old), **trees}
    if args.identity is not None:
        print(json.dumps(identity(trees, args.identity)))
        return
    fams: dict = {}
    cpu: dict[str, list[float]] = {k: [] for k in trees}
    faults = dict.fromkeys(trees, 0)
    system = dict.fromkeys(trees, 0.0)
    facets: dict[str, int] = {}
    with trees["new"].blas():
        for _ in range(args.warmup):
            for t in trees.values():
                t.build(*getattr(t, args.case))
        for _ in range(args.runs):
            for name, t in trees.items():
                r0 = resource.getrusage(resource.RUSAGE_SELF)
                c0 = time.process_time()
                fam = t.build(*getattr(t, args.case))
                cpu[name].append(time.process_time() - c0)
                r1 = resource.getrusage(resource.RUSAGE_SELF)
                faults[name] += r1.ru_minflt - r0.ru_minflt
                system[name] += r1.ru_stime - r0.ru_stime
                facets[name] = fam.hull.n_facets
                fams[name] = fam
    out: dict = {"case": args.case, "runs": args.runs, "fresh_malloc": args.fresh_malloc}
    for name, t in trees.items():
        out[name] = {"tree": t.root, "cpu_median_ms": round(float(np.median(cpu[name])) * 1e3, 3),
                     "cpu_min_ms": round(min(cpu[name]) * 1e3, 3), "facets": facets[name],
                     "page_faults_per_build": round(faults[name] / args.runs, 1),
                     "system_ms_per_build": round(system[name] / args.runs * 1e3, 3)}
    if "old" in trees:
        out["new_over_old"] = round(float(np.median(cpu["new"]) / np.median(cpu["old"])), 3)
        out["same_family_bit_for_bit"] = same_family(fams["old"], fams["new"])
    out["load_average"] = round(os.getloadavg()[0], 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()

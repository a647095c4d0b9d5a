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
        tree = SimpleNamespace(
            root=str(Path(family.__file__).resolve().parents[3]),
            build=family.Family.build, blas=blas.single_threaded_blas,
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--case", choices=("octahedron", "vertices"), default="octahedron")
    parser.add_argument("--old", help="src folder of the tree to compare with (alternating)")
    parser.add_argument("--fresh-malloc", action="store_true",
                        help="leave the C allocator as a fresh process has it (by default one "
                             "24 MB array is freed first, as make bench's earlier cases do)")
    args = parser.parse_args()
    if not args.fresh_malloc:
        # glibc raises its mmap and trim thresholds to the size of a freed mmapped block: from
        # then on the memory of a build is kept for the next, as in make bench's process
        np.ones(3_000_000).sum()
    trees = {"new": load_tree(None)}
    if args.old:
        trees = {"old": load_tree(args.old), **trees}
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

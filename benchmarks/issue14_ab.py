"""CPU medians of issue 14's `make bench` cases for whichever tree is first on PYTHONPATH.

For before/after comparisons (docs/performance.md, issue 14 sixth pass): check the old commit
out with `git worktree add /tmp/old <commit>`, then alternate, each run a fresh process::

    for r in 1 2 3; do
      PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/issue14_ab.py
      PYTHONPATH=src .venv/bin/python benchmarks/issue14_ab.py
    done

Prints one JSON line: the tree, vertices / --connected / hull ms, sampling M decisions / s on
the octahedron, bowl and torus, projection ms. The meshes are built here, not imported from
benchmarks/run.py, so that an older tree can run it.
"""
import json
import time

import numpy as np
import trimesh

import exgrasp
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.blas import single_threaded_blas
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.regions import compute_regions

HARD = ContactModel("hard", 0.5, 6)


def sphere_example(n: int, radius: float = 0.05) -> Grasp:
    """``n`` hard contacts on a Fibonacci sphere (as ``run.sphere_example``)."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5**0.5) * i
    d = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)
    return Grasp(d * radius, d, (HARD,))


def trimesh_object(m: trimesh.Trimesh, name: str) -> ObjectMesh:
    return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64), name,
                      np.asarray(m.center_mass), True)


def median_cpu(fn, runs: int, warm: int = 2) -> float:
    for _ in range(warm):
        fn()
    times = []
    for _ in range(runs):
        c = time.process_time()
        fn()
        times.append(time.process_time() - c)
    return float(np.median(times))


def main() -> None:
    out: dict = {"tree": exgrasp.__file__}
    g8 = sphere_example(8)
    ico = trimesh_object(trimesh.creation.icosphere(subdivisions=4, radius=0.05), "icosphere(4)")

    def vertices(connected: bool):
        def run():
            with single_threaded_blas():
                fam = Family.build(g8, ball_task(), "quality", 0.5)
                compute_regions(fam, ico, at="vertices", samples=1, connected=connected)
        return run

    out["vertices_ms"] = 1e3 * median_cpu(vertices(False), 15)
    out["connected_ms"] = 1e3 * median_cpu(vertices(True), 15)
    g = builtin_example("octahedron-8-hard")

    def hull():
        with single_threaded_blas():
            Family.build(g, gravity_task(), "quality", 0.8)

    out["hull_ms"] = 1e3 * median_cpu(hull, 30)
    fam = Family.build(g, gravity_task(), "quality", 0.8)
    torus = trimesh_object(trimesh.creation.torus(major_radius=0.07, minor_radius=0.03,
                                                  major_sections=64, minor_sections=32), "torus")
    for name in ("octahedron", "bowl", "torus"):
        obj = torus if name == "torus" else builtin_object(name)

        def sample(obj=obj):
            with single_threaded_blas():
                compute_regions(fam, obj, samples=100_000)

        out[f"sampling_{name}_Mps"] = 0.8 / median_cpu(sample, 3, warm=1)

    def projection():
        with single_threaded_blas():
            f = Family.build(g, gravity_task(), "quality", 0.8)
            compute_regions(f, builtin_object("octahedron"), method="project", samples=200)

    out["projection_octahedron_ms"] = 1e3 * median_cpu(projection, 7)
    print(json.dumps(out))


if __name__ == "__main__":
    main()

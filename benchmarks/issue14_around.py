"""CPU ms of the Python around the membership kernel in issue 14's `--connected` vertices row.

For before/after comparisons (docs/performance.md, issue 14 seventh pass): export the old
tree with `git archive <commit> src | tar -x -C /tmp/old`, then alternate, each run a fresh
process::

    for r in 1 2 3; do
      PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/issue14_around.py
      PYTHONPATH=src .venv/bin/python benchmarks/issue14_around.py
    done

The case: 8 hard contacts on a Fibonacci sphere, a 2,562-vertex icosphere, one family,
``compute_regions(fam, obj, at="vertices", samples=1, connected=...)`` 40 times after 3
warm-up calls. The parts are timed where they run (each wrapped in ``time.process_time``
while the whole call runs, so with the caches the kernel leaves them), per
``compute_regions`` call; a part missing from a tree is left out. ``around`` is the total less
the time inside the kernel's entry points and their wrappers: ``decide_prepared`` and, where
the tree grows regions in the compiled loop, ``grow_prepared`` or ``grow_all_prepared``.
``around8`` sums the six parts of the eighth pass (issue 14: ``place_object``, ``land``, ``mesh_adjacency``,
``nearest_each``, ``candidate_components``, ``vertex_areas``). ``--cold`` gives every call a
new ``ObjectMesh`` (built just before the clock starts), so nothing kept on a mesh
(``ObjectMesh.derived``) is reused: the first call on a mesh. Prints one JSON line.
"""
import argparse
import json
import time

import numpy as np
import trimesh
from issue14_ab import sphere_example  # this folder is first on sys.path when run as a script

import exgrasp
from exgrasp.core.family import Family
from exgrasp.core.task import ball_task
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.regions import base, compute_regions, connected, grow, sample

KERNEL = ("decide_prepared", "grow_prepared", "grow_all_prepared")
PARTS = [(sample, "decide_prepared"), (sample, "grow_prepared"), (sample, "grow_all_prepared"),
         (base, "place_object"),
         (sample, "_Constraints"), (connected, "land"), (grow, "mesh_adjacency"),
         (sample, "candidate_components"), (connected, "nearest_each"), (sample, "vertex_areas"),
         (grow, "grow_component")]
AROUND8 = ("place_object", "land", "mesh_adjacency", "nearest_each", "candidate_components",
           "vertex_areas")


def _wrap(module, name: str, spent: dict) -> None:
    real = getattr(module, name, None)
    if real is None:
        return

    def timed(*args, **kwargs):
        c = time.process_time()
        try:
            return real(*args, **kwargs)
        finally:
            spent[name] = spent.get(name, 0.0) + time.process_time() - c
            spent[name + " calls"] = spent.get(name + " calls", 0) + 1

    setattr(module, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold", action="store_true", help="a new ObjectMesh every call")
    cold = parser.parse_args().cold
    m = trimesh.creation.icosphere(subdivisions=4, radius=0.05)

    def mesh() -> ObjectMesh:
        return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64),
                          "icosphere(4)", np.zeros(3), True)

    obj = mesh()
    fam = Family.build(sphere_example(8), ball_task(), "quality", 0.5)
    spent: dict = {}
    for module, name in PARTS:
        _wrap(module, name, spent)
    out: dict = {"tree": exgrasp.__file__, "cold": cold}
    runs = 40
    for conn in (True, False):
        def call(target: ObjectMesh, conn=conn):
            compute_regions(fam, target, at="vertices", samples=1, connected=conn)

        for _ in range(3):
            call(mesh() if cold else obj)
        spent.clear()
        totals, inside = [], []
        for _ in range(runs):
            target = mesh() if cold else obj  # built before the clock starts
            before = sum(spent.get(k, 0.0) for k in KERNEL)
            c = time.process_time()
            call(target)
            totals.append(time.process_time() - c)
            inside.append(sum(spent.get(k, 0.0) for k in KERNEL) - before)
        row = {"total": float(np.median(totals)), "around": float(np.median(np.subtract(totals,
                                                                                    inside)))}
        row.update({k: v / runs for k, v in spent.items()})
        row["around8"] = sum(row.get(k, 0.0) for k in AROUND8)
        out["connected" if conn else "global"] = {
            k: (round(1e3 * v, 3) if not k.endswith("calls") else v) for k, v in row.items()}
    print(json.dumps(out))


if __name__ == "__main__":
    main()

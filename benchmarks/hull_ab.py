"""CPU time of ``Family.build`` for the ``make bench`` hull row, for old/new comparisons.

Run it once per tree, back to back, e.g. ``PYTHONPATH=/tmp/old/src python
benchmarks/hull_ab.py`` then ``PYTHONPATH=src python benchmarks/hull_ab.py``: the
octahedron example with 8 hard contacts, gravity task, goal "quality", beta 0.8 (the
case ``hull + epsilon octahedron 8 hard`` of ``benchmarks/run.py``), ``--warmup`` builds,
then the median and minimum CPU time (``time.process_time``) of ``--runs`` builds and the
minor page faults per build. Prints one JSON line. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

import numpy as np

import exgrasp
from exgrasp.core.family import Family
from exgrasp.core.membership.blas import single_threaded_blas
from exgrasp.core.task import gravity_task
from exgrasp.mesh.examples import builtin_example


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=5)
    args = parser.parse_args()
    example, task = builtin_example("octahedron-8-hard"), gravity_task()
    cpu, wall = [], []
    with single_threaded_blas():
        for _ in range(args.warmup):
            fam = Family.build(example, task, "quality", 0.8)
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(args.runs):
            c0, w0 = time.process_time(), time.perf_counter()
            fam = Family.build(example, task, "quality", 0.8)
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults
    print(json.dumps({
        "tree": exgrasp.__file__.rsplit("/src/", 1)[0], "runs": args.runs,
        "cpu_median_ms": round(float(np.median(cpu)) * 1e3, 3),
        "cpu_min_ms": round(min(cpu) * 1e3, 3),
        "wall_median_ms": round(float(np.median(wall)) * 1e3, 3),
        "page_faults_per_build": round(faults / args.runs, 1),
        "facets": fam.hull.n_facets, "example_quality": fam.example_quality,
        "load_average": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()

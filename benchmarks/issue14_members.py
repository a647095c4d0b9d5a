"""Regions of 168 cases saved, and two saves compared array by array (issue 14, seventh pass).

Speed work must not change a decision. This computes ``compute_regions`` for 6 families
(8 hard or 6 soft contacts on a sphere, ball task, beta 0.5 and 0.8; mug-5-hard gravity,
quality 0.8 and closure; octahedron-8-hard gravity) on 7 objects (icospheres of 2,562 and
642 vertices, the built-in mug, bowl and octahedron, and the shared bunny and mug meshes),
at vertices and at 3,000 area samples, global and ``--connected``, and saves members,
positions, normals, weights and params of each to an ``.npz``. Run it under the old and the
new tree, then compare::

    PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/issue14_members.py /tmp/old.npz
    PYTHONPATH=src .venv/bin/python benchmarks/issue14_members.py /tmp/new.npz
    .venv/bin/python benchmarks/issue14_members.py --compare /tmp/old.npz /tmp/new.npz

``--numpy`` decides without the compiled kernel. The comparison prints how many arrays differ
(members apart) and the largest difference of each float array that does.
"""
import argparse
import contextlib
import json
import warnings
from pathlib import Path

import numpy as np
import trimesh

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.membership.kernel import use_kernel
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.load import load_object
from exgrasp.mesh.objects import ObjectMesh
from exgrasp.regions import compute_regions

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "meshes"
HARD = ContactModel("hard", 0.5, 6)
SOFT = ContactModel("soft", 0.5, 6, 0.01)


def sphere_example(n: int, models: tuple, radius: float = 0.05) -> Grasp:
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5**0.5) * i
    d = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)
    return Grasp(d * radius, d, models)


def icosphere(subdivisions: int) -> ObjectMesh:
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.05)
    return ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64),
                      f"icosphere({subdivisions})", np.zeros(3), True)


def save(path: str) -> None:
    families = {
        "sph8": Family.build(sphere_example(8, (HARD,)), ball_task(), "quality", 0.5),
        "sph8b": Family.build(sphere_example(8, (HARD,)), ball_task(), "quality", 0.8),
        "sph6soft": Family.build(sphere_example(6, (SOFT,)), ball_task(), "quality", 0.5),
        "mug5": Family.build(builtin_example("mug-5-hard"), gravity_task(), "quality", 0.8),
        "mug5c": Family.build(builtin_example("mug-5-hard"), gravity_task(), "closure"),
        "oct8": Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality",
                             0.8),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the shared mug: not watertight, two bodies
        objects = {"ico4": icosphere(4), "ico3": icosphere(3), "mug": builtin_object("mug"),
                   "bowl": builtin_object("bowl"), "oct": builtin_object("octahedron"),
                   "bunny": load_object(str(SHARED / "bunny.obj")),
                   "mugobj": load_object(str(SHARED / "mug.obj"))}
    out = {}
    for fname, fam in families.items():
        for oname, obj in objects.items():
            for at, samples in (("vertices", 1), ("area", 3000)):
                for conn in (False, True):
                    key = f"{fname}-{oname}-{at}-{int(conn)}"
                    r = compute_regions(fam, obj, at=at, samples=samples, seed=1,
                                        connected=conn)
                    out[key + "-members"] = r.members
                    out[key + "-positions"] = r.positions
                    out[key + "-normals"] = r.normals
                    out[key + "-weights"] = r.weights
                    out[key + "-params"] = np.array(json.dumps(r.params, sort_keys=True,
                                                               default=str))
    np.savez_compressed(path, **out)
    print(f"{len(out) // 5} cases saved to {path}")


def compare(a_path: str, b_path: str) -> None:
    a, b = np.load(a_path), np.load(b_path)
    differ = [k for k in a.files if k not in b.files or not np.array_equal(a[k], b[k])]
    members = [k for k in differ if k.endswith("-members")]
    print(f"{len(a.files)} arrays; {len(differ)} differ, {len(members)} of them members")
    for k in differ:
        if k in b.files and a[k].dtype.kind == "f" and a[k].shape == b[k].shape:
            print(f"  {k}: max |difference| {float(np.max(np.abs(a[k] - b[k]))):.3g}")
        else:
            print(f"  {k}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+")
    parser.add_argument("--compare", action="store_true")
    parser.add_argument("--numpy", action="store_true", help="decide without the kernel")
    args = parser.parse_args()
    if args.compare:
        compare(*args.paths)
        return
    with use_kernel(False) if args.numpy else contextlib.nullcontext():
        save(args.paths[0])


if __name__ == "__main__":
    main()

"""Shared test helpers: random examples on built-in objects, independent checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.hull import Hull
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import Task, ball_task, gravity_task, polytope_task, rotation_task
from exgrasp.errors import DegenerateExampleError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.objects import sample_surface


def random_model(rng: np.random.Generator) -> ContactModel:
    kind = rng.choice(["frictionless", "hard", "hard", "soft"])
    if kind == "frictionless":
        return ContactModel("frictionless", 0.0, 1)
    mu = float(rng.choice([0.3, 0.5, 1.0]))
    edges = int(rng.choice([4, 6, 8]))
    if kind == "soft":
        return ContactModel("soft", mu, edges, torsion=0.01)
    return ContactModel("hard", mu, edges)


def random_example(rng: np.random.Generator, obj_name: str, n: int,
                   model: ContactModel | None = None, force_closure: bool = False) -> Grasp:
    """N contacts at random surface points of a built-in object; spans R^6.

    With ``force_closure``, only force-closure examples are returned.
    """
    obj = builtin_object(obj_name)
    for _ in range(200):
        pos, nor, _ = sample_surface(obj, n, seed=int(rng.integers(1 << 31)))
        m = model or random_model(rng)
        g = Grasp(pos, nor, (m,), obj.center_of_mass, 1.0)
        try:
            hull = Hull.of(g.extremes()[0])
        except DegenerateExampleError:
            continue
        if force_closure and not hull.force_closure:
            continue
        return g
    raise RuntimeError("no spanning example found")


def random_polytope_task(rng: np.random.Generator, k: int = 6) -> Task:
    w = rng.normal(size=(k, 6))
    w[:, 3:] *= 0.02  # torques of a ~0.1 m object
    return polytope_task(w)


def task_named(name: str, rng: np.random.Generator) -> Task:
    if name == "ball":
        return ball_task(1.0)
    if name == "gravity":
        return gravity_task()
    if name == "rotation":
        return rotation_task()
    return random_polytope_task(rng)


def independent_quality(grasp: Grasp, task: Task) -> float:
    """Q(C) by an implementation that shares nothing with the family's code path.

    Polytope tasks: the LP form of Definition 5. The ball (no finite LP form):
    the hull of C's own wrenches, computed from scratch.
    """
    w, _, _ = grasp.extremes()
    if task.kind == "polytope":
        return quality_lp(w, task.points)
    try:
        hull = Hull.of(w)
    except DegenerateExampleError:
        return 0.0
    return float(hull.offsets.min() / task.radius)


TESTS_DIR = Path(__file__).resolve().parent
"""tests/: the data files and the fuzz corpus live here, whatever the test file's depth."""
SHARED = TESTS_DIR.parent.parent / "shared"
"""The shared test inputs (meshes, hands) beside the repository: ``repo_root/../shared``."""


def run_cli(args: list[str], capsys) -> tuple[int, str, str]:  # noqa: ANN001 - pytest's capsys
    """``exgrasp ARGS`` in this process: (exit code, stdout, stderr)."""
    import pytest

    from exgrasp.cli import main

    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def grasp_doc() -> dict:
    """The grasp file of the built-in ``octahedron-8-hard`` example, as a dict."""
    from exgrasp.formats.grasp import grasp_to_dict
    from exgrasp.mesh.examples import builtin_example

    return grasp_to_dict(builtin_example("octahedron-8-hard"))


def snap(vertices) -> np.ndarray:  # noqa: ANN001 - array-like
    """Coordinates rounded to a 2^-16 m grid: exact in float32 and in 17 decimals."""
    return np.round(np.asarray(vertices) * 2**16) / 2**16


def snapped_builtin(name: str):  # noqa: ANN201 - a trimesh.Trimesh (trimesh imported lazily)
    """A built-in with vertices on a 2^-16 m grid: exact in float32 and in 17 decimals,
    so that every format stores it without rounding (STL and glTF hold float32)."""
    import trimesh

    mesh = builtin_object(name)
    return trimesh.Trimesh(snap(mesh.vertices), mesh.faces, process=False)

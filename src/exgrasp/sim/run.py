"""``simulate``: grasps drawn from a regions file (and random ones) run in MuJoCo.

This is the one module of :mod:`exgrasp.sim` that reads exgrasp's result files
and draws grasps; the others work on arrays.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality_lp
from exgrasp.errors import ArgumentError, ExgraspWarning, InputError
from exgrasp.mesh.load import load_object
from exgrasp.mesh.objects import ObjectMesh, sample_surface
from exgrasp.regions.draw import draw_contacts, grasp_quality
from exgrasp.regions.file import RegionsFile, load_regions
from exgrasp.sim.protocol import GraspResult, PointFingerSim, SimParams, task_directions
from exgrasp.sim.scene import finger_clearance
from exgrasp.tol import PHYSICS

__all__ = ["SimulationResult", "load_regions_object", "random_contacts", "simulate"]

SETS = ("regions", "random")


@dataclass(frozen=True)
class SimulationResult:
    """Everything ``simulate.json`` holds.

    Attributes
    ----------
    source : str
        The regions file.
    regions : RegionsFile
    results : dict of str -> tuple of GraspResult
        ``"regions"`` and, with ``compare="random"``, ``"random"``.
    params : SimParams
    object_info : dict
        How the object was built (pieces, method, mass, inertia, deviation).
    mu : float
        Friction coefficient used in the LP and the simulator.
    edges : int
        Pyramid edges of the LP.
    seconds : float
        Wall time of the whole run.
    extra : dict
        The run's own parameters (count, seed, compare, decomposition).
    """

    source: str
    regions: RegionsFile
    results: dict[str, tuple[GraspResult, ...]]
    params: SimParams
    object_info: dict[str, Any]
    mu: float
    edges: int
    seconds: float
    extra: dict[str, Any]

    def summary(self) -> dict[str, dict[str, Any]]:
        out = {}
        for name, res in self.results.items():
            k = len(res)
            h = sum(r.held for r in res)
            hl = sum(r.held_loose for r in res)
            out[name] = {"count": k, "held": h, "hold_rate": h / k if k else 0.0,
                         "held_loose": hl, "hold_rate_loose": hl / k if k else 0.0}
        return out


def load_regions_object(rf: RegionsFile) -> ObjectMesh:
    """The mesh of a regions file (``object.source``, beside the file when relative),
    moved to the file's ``object.center_of_mass``."""
    data = rf.data
    spec = (data.get("object") or {}).get("source")
    if not isinstance(spec, str) or not spec:
        raise InputError(f"{rf.source}: object.source: expected a mesh path or builtin:NAME, got {spec!r}")
    if not spec.startswith("builtin:") and not os.path.isabs(spec) and not os.path.exists(spec):
        beside = os.path.join(os.path.dirname(os.path.abspath(rf.source)), spec)
        if not os.path.exists(beside):
            raise InputError(f"{rf.source}: object.source: mesh file {spec!r} not found (relative to "
                             "the current directory or to the regions file)")
        spec = beside
    mesh = load_object(spec)
    com = (data.get("object") or {}).get("center_of_mass")
    if com is not None:
        target = np.asarray(com, dtype=np.float64).reshape(3)
        mesh = mesh.translated(target - mesh.center_of_mass)
    return mesh


def random_contacts(obj: ObjectMesh, count: int, n_contacts: int, seed: int
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``count`` grasps of ``n_contacts`` contacts, each area-uniform anywhere on the
    surface: positions and outward normals, (count, N, 3)."""
    pos, nor, _ = sample_surface(obj, count * n_contacts, seed)
    return pos.reshape(count, n_contacts, 3), nor.reshape(count, n_contacts, 3)


def _check_count(count: Any) -> int:
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ArgumentError("count", f"expected an integer >= 1, got {count!r}")
    return int(count)


def _check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise ArgumentError("seed", f"expected an integer in [0, 2^63), got {seed!r}")
    return int(seed)


def _model_of(example: Grasp, source: str) -> tuple[float, int]:
    models = {(m.type, m.friction, m.edges) for m in example.models}
    if len(models) > 1:
        raise InputError(f"{source}: example.contacts: simulation needs one contact model for all "
                         f"contacts, got {len(models)}")
    kind, mu, edges = models.pop()
    if kind == "frictionless":
        return 0.0, 1
    if kind == "soft":
        warnings.warn(f"{source}: soft contacts are simulated as hard point contacts (no torsional "
                      "friction): the LP and the simulator both ignore the torsion", ExgraspWarning,
                      stacklevel=3)
    return float(mu), int(edges)


def simulate(
    regions: str | os.PathLike[str],
    *,
    count: int = 100,
    seed: int = 0,
    compare: str | None = None,
    params: SimParams | None = None,
    method: str = "auto",
    cache_dir: str | os.PathLike[str] | None = None,
    progress: Callable[[int], None] | None = None,
) -> SimulationResult:
    """Draw ``count`` grasps from ``regions`` (a regions.json or its directory) and simulate them.

    Parameters
    ----------
    regions : path
    count : int
        Grasps per set (>= 1).
    seed : int
        Seed of the draws (random grasps use ``seed + 1``).
    compare : {None, "random"}
        Also simulate ``count`` grasps with each contact anywhere on the surface,
        each given the budget of the guarantee.
    params : SimParams, optional
    method, cache_dir : how the object is decomposed (:func:`exgrasp.sim.scene.decompose`).
    progress : callable, optional
        Called with the number of grasps done so far.
    """
    from exgrasp.sim import require_mujoco

    count = _check_count(count)
    seed = _check_seed(seed)
    if compare not in (None, "random"):
        raise ArgumentError("compare", f"expected 'random', got {compare!r}")
    require_mujoco()
    t0 = time.perf_counter()
    path = os.fspath(regions)
    rf = load_regions(path)
    params = params or SimParams()
    q_guar = float(rf.guaranteed_quality)
    if not np.isfinite(q_guar) or q_guar <= 0:
        raise InputError(f"{rf.source}: guaranteed_quality: expected a number > 0 to set the force "
                         f"budget, got {rf.guaranteed_quality!r}")
    obj = load_regions_object(rf)
    mu, edges = _model_of(rf.example, rf.source)
    example = rf.example
    n = example.n_contacts
    sim = PointFingerSim(obj, n, mu, params, method=method,
                         cache_dir=None if cache_dir is None else os.fspath(cache_dir))
    wrenches, gauges = task_directions(rf.task)
    sets = {"regions": draw_contacts(rf.regions, count, seed)}
    if compare == "random":
        sets["random"] = random_contacts(obj, count, n, seed + 1)
    results: dict[str, tuple[GraspResult, ...]] = {}
    done = 0
    deviations = []
    tm = obj.to_trimesh()
    for name, (pos, nor) in sets.items():
        out = []
        for i in range(count):
            g = example.with_contacts(pos[i], nor[i])
            q = _quality(g, rf)
            deviations.append(_deviation(sim, pos[i], nor[i]))
            fit = float(finger_clearance(obj, pos[i], nor[i], params.finger_radius, tm).min())
            out.append(sim.run(pos[i], nor[i], wrenches, gauges, budget_per_unit=1.0 / q_guar,
                               lp_mu=mu, edges=edges, torque_scale=example.torque_scale, quality=q,
                               clearance=fit))
            done += 1
            if progress is not None:
                progress(done)
        results[name] = tuple(out)
    dev = np.concatenate(deviations)
    info = sim.info
    tol = _deviation_tol()
    far = int(np.sum(dev > tol))
    if far:
        warnings.warn(f"{rf.source}: the collision surface ({info.method}, {info.n_pieces} pieces) is "
                      f"more than {tol * 1e3:g} mm from the mesh at {far} of {len(dev)} simulated "
                      f"contacts (largest {dev.max() * 1e3:.3g} mm)", ExgraspWarning, stacklevel=2)
    object_info = {
        "source": obj.source, "pieces": info.n_pieces, "method": info.method, "mass": info.mass,
        "center_of_mass": info.center_of_mass.tolist(), "inertia": info.inertia.tolist(),
        "inertia_from": info.inertia_from, "deviation_tol": tol,
        "max_deviation": float(dev.max()), "contacts_beyond_tol": far,
    }
    extra = {"count": count, "seed": seed, "compare": compare, "decomposition": method,
             "directions": "every task wrench (and the cone axis for gravity and rotation tasks); "
                           "for the ball, +-r along each of the six wrench axes"}
    return SimulationResult(rf.source, rf, results, params, object_info, mu, edges,
                            time.perf_counter() - t0, extra)


def _deviation_tol() -> float:
    return PHYSICS.deviation


def _deviation(sim: PointFingerSim, pos: NDArray[np.float64], nor: NDArray[np.float64]
               ) -> NDArray[np.float64]:
    from exgrasp.sim.scene import surface_deviation

    return surface_deviation(sim.pieces_used, pos, nor)


def _quality(grasp: Grasp, rf: RegionsFile) -> float:
    """``Q(C)`` by the LP for polytope tasks, by the hull for the ball."""
    task = rf.task
    if task.kind == "polytope":
        w, _, _ = grasp.extremes()
        return float(quality_lp(w, task.points))
    return float(grasp_quality(grasp, task))

"""``simulate.json`` and ``simulate.png``: what a simulation run found.

``simulate.json`` (``"format": "exgrasp.simulate/1"``)::

    {"format": "exgrasp.simulate/1",
     "regions_file": PATH,
     "summary": {"regions": {"count": K, "held": H, "hold_rate": H/K,
                             "held_loose": ..., "hold_rate_loose": ...,
                             "guaranteed": G, "guaranteed_fell": F,
                             "guaranteed_fell_fingers_fit": F1,
                             "guaranteed_fell_unexplained": F2},
                 "random": {...the same, with --compare random}},
     "grasps": [{"set": "regions" | "random",
                 "contacts": [[x, y, z, nx, ny, nz], ...],      # m, outward normals
                 "quality": Q,                                   # Q(C), by the LP
                 "guaranteed": bool,                             # Q(C) >= the guarantee
                 "held": bool, "held_loose": bool,
                 "cause": null | "over budget" | "infeasible" | "moved"
                          | "moved; a finger does not fit" | "moved; penetration over 1 mm",
                 "directions": [{"wrench": [6 numbers, task units], "held": bool,
                                 "held_loose": bool, "translation": m | null,
                                 "rotation_deg": deg | null, "status": str,
                                 "total_force": N | null, "budget": N,
                                 "penetration": m, "seconds": s,
                 "finger_clearance": m}],   # < 0: a finger sphere overlaps the object
                                            # away from its contact (no point contact)
                 "translation": m | null, "rotation_deg": deg | null,
                 "penetration": m, "seconds": s,
                 "finger_clearance": m}],   # < 0: a finger sphere overlaps the object
                                            # away from its contact (no point contact)
     "params": {...every SimParams field, "mu", "edges", "guaranteed_quality",
                "task", "seed", "count"},
     "object": {"source", "pieces", "method", "mass", "center_of_mass",
                "inertia", "inertia_from", "deviation_tol", "max_deviation",
                "contacts_beyond_tol"},
     "seconds": s}

``translation`` and ``rotation_deg`` are null for a direction that was not
simulated (its LP failed) and for a grasp with such a direction.
``guaranteed_fell`` counts grasps whose quality reaches the guarantee and that
did not hold: every one is a simulator artefact or a bug (docs/simulation.md);
``guaranteed_fell_fingers_fit`` those of them where every finger sphere fits
(touches the object only at its contact); ``guaranteed_fell_unexplained``
those with neither a finger that does not fit nor a penetration over 1 mm.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from exgrasp.sim.protocol import GraspResult
from exgrasp.sim.run import SimulationResult
from exgrasp.tol import PHYSICS, TOL

__all__ = ["SIMULATE_FORMAT", "plot_results", "result_to_dict", "summary_line", "write_results"]

SIMULATE_FORMAT = "exgrasp.simulate/1"



def _num(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)





def _cause(g: GraspResult) -> str | None:
    if g.held:
        return None
    statuses = {d.status for d in g.directions if not d.held}
    for s in ("infeasible", "over budget"):
        if s in statuses:
            return s
    if g.clearance < -PHYSICS.finger_overlap:
        return "moved; a finger does not fit"
    if g.penetration > PHYSICS.penetration:
        return "moved; penetration over 1 mm"
    return "moved"


def _guaranteed(g: GraspResult, guarantee: float) -> bool:
    return bool(g.quality >= guarantee * (1 - TOL.verify))


def result_to_dict(res: SimulationResult) -> dict[str, Any]:
    """The ``exgrasp.simulate/1`` JSON form of ``res``."""
    guarantee = float(res.regions.guaranteed_quality)
    summary = res.summary()
    grasps = []
    for name, results in res.results.items():
        guaranteed = [_guaranteed(g, guarantee) for g in results]
        summary[name]["guaranteed"] = int(sum(guaranteed))
        fell = [g for q, g in zip(guaranteed, results, strict=True) if q and not g.held]
        summary[name]["guaranteed_fell"] = len(fell)
        summary[name]["guaranteed_fell_fingers_fit"] = sum(g.clearance >= -PHYSICS.finger_overlap
                                                           for g in fell)
        summary[name]["guaranteed_fell_unexplained"] = sum(_cause(g) == "moved" for g in fell)
        for g, q in zip(results, guaranteed, strict=True):
            grasps.append({
                "set": name,
                "contacts": np.hstack([g.positions, g.normals]).tolist(),
                "quality": _num(g.quality),
                "guaranteed": q,
                "held": g.held,
                "held_loose": g.held_loose,
                "cause": _cause(g),
                "directions": [d.to_dict() for d in g.directions],
                "translation": _num(g.translation),
                "rotation_deg": _num(g.rotation_deg),
                "penetration": float(g.penetration),
                "finger_clearance": float(g.clearance),
                "seconds": float(g.seconds),
            })
    params = res.params.to_dict()
    params.update({"mu": res.mu, "edges": res.edges, "guaranteed_quality": guarantee,
                   "task": res.regions.task.to_dict()})
    params.update(res.extra)
    return {"format": SIMULATE_FORMAT, "regions_file": res.source, "summary": summary,
            "grasps": grasps, "params": params, "object": res.object_info,
            "seconds": float(res.seconds)}


def summary_line(data: dict[str, Any]) -> str:
    """One line: the hold rates (strict and loose) of each set."""
    parts = []
    for name in ("regions", "random"):
        s = data["summary"].get(name)
        if s is None:
            continue
        label = "region grasps" if name == "regions" else "random grasps"
        parts.append(f"{label}: {s['held']}/{s['count']} held ({100 * s['hold_rate']:.1f} %; "
                     f"2 cm/15 deg: {100 * s['hold_rate_loose']:.1f} %)")
    return "; ".join(parts)


def plot_results(data: dict[str, Any], path: str | os.PathLike[str]) -> str:
    """``simulate.png``: hold rates, and the distribution of displacement of both sets."""
    from exgrasp.pictures.planar_plot import new_figure, save_figure

    params = data["params"]
    fig = new_figure(10.5, 3.8, 110)
    colors = {"regions": "#0072B2", "random": "#D55E00"}
    labels = {"regions": "one contact in each region", "random": "each contact anywhere on the surface"}
    sets = [s for s in ("regions", "random") if s in data["summary"]]
    ax = fig.add_subplot(1, 2, 1)
    width = 0.38
    for i, name in enumerate(sets):
        s = data["summary"][name]
        x = np.arange(2) + (i - (len(sets) - 1) / 2) * width
        rates = [100 * s["hold_rate"], 100 * s["hold_rate_loose"]]
        ax.bar(x, rates, width, color=colors[name], label=f"{labels[name]} ({s['count']})")
        for xi, r in zip(x, rates, strict=True):
            ax.text(xi, r + 1, f"{r:.0f}%", ha="center", fontsize=7)
    ax.set_xticks([0, 1])
    strict = f"held: < {1e3 * params['max_translation']:g} mm, < {params['max_rotation_deg']:g} deg"
    loose = f"< {1e2 * params['loose_translation']:g} cm, < {params['loose_rotation_deg']:g} deg"
    ax.set_xticklabels([strict, loose], fontsize=8)
    ax.set_ylim(0, 130)
    ax.set_yticks([0, 20, 40, 60, 80, 100])
    ax.set_ylabel("% of grasps held")
    ax.set_title("(A) hold rate in MuJoCo, force budget of the guarantee", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax = fig.add_subplot(1, 2, 2)
    top = 4 * params["loose_translation"]
    xs = np.geomspace(1e-6, top, 401)
    for name in sets:
        t = np.array([np.inf if g["translation"] is None else g["translation"]
                      for g in data["grasps"] if g["set"] == name])
        ax.plot(1e3 * xs, [100 * np.mean(t <= x) for x in xs], color=colors[name],
                lw=1.6 if name == "regions" else 1.4, ls="-" if name == "regions" else "--",
                label=labels[name])
    for limit in (params["max_translation"], params["loose_translation"]):
        ax.axvline(1e3 * limit, color="black", lw=1, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel("largest translation of the object in 1 s, mm (LP over budget: never)")
    ax.set_ylabel("% of grasps that moved at most this")
    ax.set_ylim(-2, 102)
    ax.set_title("(B) displacement distribution", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    return save_figure(fig, path)


def write_results(res: SimulationResult, out: str | os.PathLike[str], *, picture: bool = True
                  ) -> dict[str, Any]:
    """Write ``simulate.json`` (and ``simulate.png``) into the directory ``out``; returns the JSON data."""
    from ..formats.atomic import write_atomic

    data = result_to_dict(res)
    os.makedirs(out, exist_ok=True)
    write_atomic(os.path.join(out, "simulate.json"), json.dumps(data, indent=1, allow_nan=False) + "\n")
    if picture:
        plot_results(data, os.path.join(out, "simulate.png"))
    return data

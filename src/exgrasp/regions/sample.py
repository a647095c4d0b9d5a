"""Regions by sampling the surface and testing each sample (section 8.1, eqs. 30-35)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..family import Family, MembershipStats
from ..objects import ObjectMesh, sample_surface, vertex_candidates

_BATCH = 50_000


def vertex_areas(obj: ObjectMesh) -> np.ndarray:
    """A third of the area of every face around each vertex, shape (V,)."""
    out = np.zeros(len(obj.vertices))
    np.add.at(out, obj.faces.reshape(-1), np.repeat(obj.face_areas / 3.0, 3))
    return out


def sample_regions(
    family: Family,
    obj: ObjectMesh,
    samples: int,
    seed: int,
    at: str = "area",
    progress: Any = None,
) -> dict:
    """Decide every candidate contact against every region.

    Returns the fields of :class:`~exgrasp.regions.Regions` that the method
    fills: positions, normals, weights, members, params, stats.
    """
    if at == "vertices":
        positions, normals = vertex_candidates(obj)
        weights = vertex_areas(obj)
    else:
        positions, normals, _ = sample_surface(obj, samples, seed)
        weights = np.full(len(positions), obj.area / len(positions))
    n_cand = len(positions)
    members = np.zeros((family.n_contacts, n_cand), dtype=bool)
    stats = MembershipStats()
    done = 0
    for n in range(family.n_contacts):
        for start in range(0, n_cand, _BATCH):
            stop = min(n_cand, start + _BATCH)
            members[n, start:stop] = family.contains(
                n, positions[start:stop], normals[start:stop], stats
            )
            done += stop - start
            if progress is not None:
                progress(done)
    for a in (positions, normals, weights, members):
        a.flags.writeable = False
    params = {"samples": int(n_cand), "seed": int(seed), "at": at}
    return {"positions": positions, "normals": normals, "weights": weights,
            "members": members, "params": params, "stats": stats}

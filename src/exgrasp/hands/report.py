"""The ``exgrasp.handgrasps/1`` file (``DIR/handgrasps.json``) and the built-in hand examples.

Layout (lengths in metres, angles in radians, poses in the object frame of
``regions.json``)::

    {"format": "exgrasp.handgrasps/1",
     "hand": "path or builtin:NAME",
     "object": {...as in regions.json..., "to_mesh": [dx, dy, dz]},
     "guaranteed_quality": q,
     "summary": {"requested": K, "found": F, "tried": M, "rejected": {"reason": count},
                 "timings": {...}},
     "grasps": [{"wrist": {"position": [x, y, z], "quaternion": [w, x, y, z]},
                 "joints": {"name": angle},
                 "contacts": [{"link": "...", "region": n or null, "point": [...],
                               "normal": [...], "margin": m or null, "distance": d}],
                 "certified_quality": q, "quality": Q, "penetration": m,
                 "simulation": {...} or null}]}

``to_mesh`` is the translation from the regions frame to the mesh file's
frame (``p_mesh = p + to_mesh``; the regions frame puts the object's centre
of mass on the example's). ``wrist`` is the pose of the hand's root body, so
the configuration can be rebuilt from the hand file with MuJoCo (root body at
``wrist``, joints by name). Each contact is one MuJoCo reported; ``region`` is
the example contact it certifies (null for the extra ones) and ``margin`` its
certified LP margin (``>= 0``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .fit import FitResult, HandGrasp

HANDGRASPS_FORMAT = "exgrasp.handgrasps/1"


def grasp_entry(g: HandGrasp) -> dict[str, Any]:
    """One entry of ``grasps``."""
    cert = g.certificate
    region_of = {int(k): n for n, k in enumerate(cert.chosen)}
    margins = {int(k): float(cert.margins[n]) for n, k in enumerate(cert.chosen)}
    kept = set(range(len(cert.contacts))) if cert.quality_kept is None else {
        int(k) for k in cert.quality_kept}
    contacts = []
    for k in range(len(cert.contacts)):
        margin = margins.get(k)
        contacts.append({
            "link": cert.contacts.links[k],
            "region": region_of.get(k),
            "point": cert.contacts.points[k].tolist(),
            "normal": cert.contacts.normals[k].tolist(),
            "margin": margin if margin is None or np.isfinite(margin) else None,
            "distance": float(cert.contacts.distances[k]),
            "in_quality": k in kept,
        })
    return {
        "wrist": g.wrist.to_dict(),
        "joints": dict(g.joints),
        "contacts": contacts,
        "certified_quality": cert.guaranteed,
        "quality": cert.quality,
        "penetration": g.penetration,
        "simulation": g.simulation,
    }


def handgrasps_to_dict(result: FitResult, hand_source: str, regions_object: dict[str, Any],
                       to_mesh: np.ndarray, guaranteed: float) -> dict[str, Any]:
    """The ``exgrasp.handgrasps/1`` document."""
    obj = dict(regions_object)
    obj["to_mesh"] = [float(v) for v in to_mesh]
    return {
        "format": HANDGRASPS_FORMAT,
        "hand": hand_source,
        "object": obj,
        "guaranteed_quality": float(guaranteed),
        "summary": {
            "requested": result.requested,
            "found": len(result.grasps),
            "tried": result.tried,
            "rejected": dict(result.rejected),
            "timings": {k: float(v) for k, v in result.timings.items()},
        },
        "grasps": [grasp_entry(g) for g in result.grasps],
    }

"""Why a region is empty: one sentence per empty region, from what the decision needs.

A candidate ``c`` is in ``W_n`` only if, for every required facet ``h`` of contact
``n`` (the union of its ``rho_{n,l}``), some extreme wrench of ``c`` reaches the
acceptance bound: ``max_l Y(c)_l . n_h >= acceptance_h`` (a mixture of extremes
never beats the best one). So for each required facet the best candidate's
shortfall ``acceptance_h - max_c max_l Y(c)_l . n_h`` says which facet no surface
point can reach, and by how much (relative to the wrench scale of the example,
its largest wrench norm). When every facet is reached by some candidate, the
candidate closest to meeting all of them at once is named, with the facet it misses.
The angle from the example's normal to the nearest candidate normal is given too.
Only the :data:`NEAREST` candidates whose normals are nearest the example's are
examined (the sentence says so), to keep the diagnosis fast.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.family import Family

_CHUNK = 256
"""Candidates evaluated together (bounds memory at _CHUNK x L x facets doubles)."""
NEAREST = 2000
"""Candidates examined per empty region: those whose normals are nearest the example's
(the whole check costs S x L x H; this keeps it well under a second)."""


def empty_reason(family: Family, n: int, positions: NDArray[np.float64],
                 normals: NDArray[np.float64], nearest: int = NEAREST) -> str:
    """Why no candidate (positions, outward normals (S, 3), example frame) is in ``W_n``.

    At most ``nearest`` candidates are examined: those whose normals are nearest
    the example's normal of contact ``n`` (the sentence says so when that is fewer
    than all).
    """
    union, groups = family.constraints(n)
    if len(positions) == 0:
        return "there are no candidate contacts on the object"
    cosines = normals @ family.example.normals[n]
    angle = float(np.degrees(np.arccos(np.clip(cosines.max(), -1.0, 1.0))))
    near = f"the nearest candidate normal is {angle:.0f} deg from the example's"
    among = ""
    if len(positions) > nearest:
        keep = np.argsort(-cosines, kind="stable")[:nearest]
        positions, normals = positions[keep], normals[keep]
        among = f" (of the {nearest} candidates whose normals are nearest the example's)"
    if not groups:  # pragma: no cover - a contact without constraints accepts everything
        return "contact has no constraints"
    normals_h = family.hull.normals[union]
    bound = family.acceptance[union]
    scale = family.hull.scale
    reach = np.full(len(union), -np.inf)  # best over candidates of max_l Y . n_h - bound_h
    worst_best = np.inf  # over candidates: min over c of max_h shortfall_h(c)
    worst_best_facet = -1
    for i in range(0, len(positions), _CHUNK):
        y = family.candidate_wrenches(n, positions[i:i + _CHUNK], normals[i:i + _CHUNK])
        s_, l_, d_ = y.shape
        # one 2-D product (BLAS) rather than a batched one
        best_ext = (y.reshape(s_ * l_, d_) @ normals_h.T).reshape(s_, l_, -1).max(axis=1) - bound
        reach = np.maximum(reach, best_ext.max(axis=0))
        short = -best_ext  # > 0: that facet is missed
        per_c = short.max(axis=1)
        k = int(np.argmin(per_c))
        if per_c[k] < worst_best:
            worst_best = float(per_c[k])
            worst_best_facet = int(union[int(np.argmax(short[k]))])
    missed = np.flatnonzero(reach < 0)
    if len(missed):
        h = int(np.argmin(reach))
        return (f"no candidate's wrench{among} reaches {len(missed)} of the {len(union)} hull facets "
                f"this contact needs (no surface point has the position and normal its friction "
                f"cone requires); facet {int(union[h])} is missed by {-reach[h]:.3g} "
                f"({-reach[h] / scale:.2g} of the wrench scale) by the best candidate; {near}")
    if worst_best > 0:
        return (f"every needed facet is reached by some candidate{among}, but none reaches all "
                f"{len(union)} at once: the best candidate misses facet {worst_best_facet} by "
                f"{worst_best:.3g} ({worst_best / scale:.2g} of the wrench scale); {near}")
    return (f"the best candidate{among} reaches each of the {len(union)} needed facets with some "
            f"extreme, but no mixture of its extremes meets the facets of one example extreme "
            f"together (eq. 8); {near}")


def empty_reasons(regions: object, samples: int = 20000, seed: int = 0) -> dict[int, str]:
    """:func:`empty_reason` for every empty region of ``regions`` (a
    :class:`~exgrasp.regions.Regions`), keyed by contact index.

    The candidates are those the regions were decided on (``sample``), or
    ``samples`` area samples of the object (``project``, whose candidates are drawn
    from the regions found).
    """
    from ..mesh.objects import sample_surface

    empty = regions.empty  # type: ignore[attr-defined]
    if not empty:
        return {}
    if regions.method == "sample":  # type: ignore[attr-defined]
        pos, nor = regions.positions, regions.normals  # type: ignore[attr-defined]
    else:
        pos, nor, _ = sample_surface(regions.object, samples, seed)  # type: ignore[attr-defined]
    fam = regions.family  # type: ignore[attr-defined]
    return {int(n): empty_reason(fam, int(n), pos, nor) for n in empty}

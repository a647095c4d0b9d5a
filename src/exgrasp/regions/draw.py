"""Drawing grasps from contact regions, and checking the guarantee (Proposition 2, eq. 17).

One path for both dimensions: the regions of a surface (3-D, points weighted by
the area they stand for) and those of a planar outline (2-D, evenly spaced
points: uniform in length) are drawn from by the same :func:`draw_contacts`,
and any :class:`~exgrasp.core.grasplike.GraspLike` example gives the grasps.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.grasplike import GraspLike
from ..core.quality import quality
from ..core.task import Task
from ..errors import DegenerateExampleError, InputError
from ..tol import TOL
from .base import MemberSets


@dataclass(frozen=True)
class RegionPoints:
    """The candidate contacts of one region: positions (k, d), normals (k, d), weights (k,).

    ``d`` = 3 on a surface, 2 on a planar outline; ``weights`` (what each point
    stands for: area, or None when all stand for the same) set how it is drawn.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    weights: NDArray[np.float64] | None = None


def region_points(regions: Any) -> tuple[RegionPoints, ...]:
    """The regions as :class:`RegionPoints`, from a sequence of them or a region result
    (:class:`~exgrasp.regions.Regions`, what :func:`~exgrasp.compute_regions` returns, or
    :class:`~exgrasp.regions.planar.PlanarRegions`)."""
    if isinstance(regions, MemberSets):
        return tuple(RegionPoints(*regions.points(n), regions.point_weights(n))
                     for n in range(regions.members.shape[0]))
    return tuple(regions)


def draw_contacts(
    regions: Sequence[RegionPoints] | Any, count: int, seed: int | None = 0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Draw ``count`` grasps, one point per region, area-uniformly within each.

    ``regions`` is a sequence of :class:`RegionPoints` (one per contact) or a
    region result (see :func:`region_points`). Points with weights are drawn in
    proportion to them, points without uniformly (on an evenly sampled planar
    outline: uniform in length, the 1-D case of area-uniform).

    Returns
    -------
    positions, normals : ndarray, shape (count, N, d)

    Raises
    ------
    InputError
        When a region is empty (no grasp can be drawn).
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count: expected an integer >= 1, got {count!r}")
    regions = region_points(regions)
    empty = [n for n, r in enumerate(regions) if len(r.positions) == 0]
    if empty:
        raise InputError(
            f"regions: cannot draw grasps, the region of contact(s) {empty} is empty"
        )
    rng = np.random.default_rng(seed)
    dim = np.shape(regions[0].positions)[-1] if regions else 3
    pos = np.empty((count, len(regions), dim))
    nor = np.empty((count, len(regions), dim))
    for n, r in enumerate(regions):
        if r.weights is None:
            idx = rng.integers(0, len(r.positions), size=count)
        else:
            p = np.asarray(r.weights, dtype=np.float64)
            idx = rng.choice(len(p), size=count, p=p / p.sum())
        pos[:, n] = r.positions[idx]
        nor[:, n] = r.normals[idx]
    return pos, nor


def draw_grasps(
    example: GraspLike, regions: Sequence[RegionPoints] | Any, count: int, seed: int | None = 0
) -> list[Any]:
    """Grasps with the example's contact models, one contact in each region.

    ``regions``: a region result or a sequence of :class:`RegionPoints`. The grasps
    are of the example's type (:meth:`~exgrasp.core.grasplike.GraspLike.with_contacts`).
    """
    pos, nor = draw_contacts(regions, count, seed)
    return [example.with_contacts(pos[i], nor[i]) for i in range(count)]


@dataclass(frozen=True)
class VerifyReport:
    """Qualities of drawn grasps against the guarantee."""

    qualities: NDArray[np.float64]
    guarantee: float

    @property
    def minimum(self) -> float:
        return float(self.qualities.min())

    @property
    def median(self) -> float:
        return float(np.median(self.qualities))

    @property
    def failures(self) -> int:
        return int(np.sum(self.qualities < self.guarantee * (1 - TOL.verify)))

    @property
    def all_pass(self) -> bool:
        return self.failures == 0

    def to_dict(self) -> dict:
        return {"count": int(len(self.qualities)), "guaranteed_quality": self.guarantee,
                "min": self.minimum, "median": self.median, "failures": self.failures,
                "all_pass": self.all_pass}


def grasp_quality(grasp: GraspLike, task: Task) -> float:
    """``Q(C)`` of one grasp (eq. 15 on its own hull with the zero wrench).

    A grasp whose wrenches do not span R^6 is evaluated in its span (see
    :func:`exgrasp.quality.assess`); a hull that cannot be built raises
    :class:`~exgrasp.errors.DegenerateExampleError` rather than read as 0.
    """
    w, _, _ = grasp.extremes()
    return quality(w, task)


def verify_grasps(
    grasps: Sequence[GraspLike],
    task: Task,
    guarantee: float,
    progress: Callable[[int], None] | None = None,
) -> VerifyReport:
    """Quality of every grasp, compared with ``guarantee``."""
    from ..core.membership.blas import single_threaded_blas

    q = np.empty(len(grasps))
    with single_threaded_blas():  # one small 6-D hull per grasp: BLAS threads only cost
        for i, g in enumerate(grasps):
            try:
                q[i] = grasp_quality(g, task)
            except DegenerateExampleError as exc:  # say which grasp; never count it as Q = 0
                raise DegenerateExampleError(f"drawn grasp {i}: {exc}") from None
            if progress is not None:
                progress(i + 1)
    return VerifyReport(q, float(guarantee))

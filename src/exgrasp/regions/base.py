"""The :class:`Regions` result and the method dispatch."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.family import Family, MembershipStats
from ..errors import InputError
from ..mesh.objects import ObjectMesh

METHODS: tuple[str, ...] = ("sample", "project")
CANDIDATES: tuple[str, ...] = ("area", "vertices")
_PROJECT_POINTS = 2000
"""Points drawn from each region's patches (``project``) for drawing grasps."""


def place_object(obj: ObjectMesh, family: Family) -> ObjectMesh:
    """The object moved so its centre of mass is the example's ``center_of_mass``."""
    return obj.translated(family.example.center_of_mass - obj.center_of_mass)


class MemberSets:
    """What every region result built from decided candidates offers.

    Needs ``positions`` (S, d), ``normals`` (S, d) and ``members`` (N, S) bool.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    members: NDArray[np.bool_]

    @property
    def empty(self) -> list[int]:
        """Contacts whose region is empty."""
        return [int(n) for n in np.flatnonzero(~self.members.any(axis=1))]

    def points(self, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Candidate contacts in region ``n``: positions (k, d), normals (k, d)."""
        m = self.members[n]
        return self.positions[m], self.normals[m]

    def point_weights(self, n: int) -> NDArray[np.float64] | None:
        """What each candidate of region ``n`` stands for when drawing (k,), or None: all alike."""
        return None


@dataclass(frozen=True, eq=False)
class Regions(MemberSets):
    """Contact regions of a family on one object.

    Attributes
    ----------
    family : Family
    object : ObjectMesh
        In the example's frame.
    method : {"sample", "project"}
    positions, normals : ndarray, shape (S, 3)
        Candidate contacts with outward normals: the surface samples (``sample``),
        or points drawn area-uniformly from each region's certified patches
        (``project``; ``members`` then says whose patch each came from).
    weights : ndarray, shape (S,)
        Surface area each candidate stands for (m^2 for metres).
    members : ndarray of bool, shape (N, S)
        ``members[n, s]``: candidate ``s`` lies in ``W_n``.
    params : dict
        ``samples``, ``seed``, ``at`` and the like.
    timings : dict
        Seconds: ``hull``, ``epsilon``, ``regions``, ``total``.
    stats : MembershipStats
    extra : dict
        Method-specific results. ``project``: ``patches[n]`` (list of
        ``{"face", "normal", "polygon"}``), ``areas[n]`` (the patches' area, used
        by :attr:`areas`) and ``hull_areas[n]`` (eqs. 38-39 as printed).
    translation_from_mesh : ndarray, shape (3,), optional
        The frame of these results from the mesh file's own: a point here is the same
        point in the mesh file's coordinates plus this (the example's centre of mass
        minus the mesh's). None when not known.
    """

    family: Family
    object: ObjectMesh
    method: str
    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    weights: NDArray[np.float64]
    members: NDArray[np.bool_]
    params: dict
    timings: dict
    stats: MembershipStats = field(default_factory=MembershipStats)
    extra: dict[str, Any] = field(default_factory=dict)
    translation_from_mesh: NDArray[np.float64] | None = None

    @property
    def n_contacts(self) -> int:
        return self.members.shape[0]

    def point_weights(self, n: int) -> NDArray[np.float64]:
        """Surface area each candidate of region ``n`` stands for, shape (k,)."""
        return self.weights[self.members[n]]

    @property
    def areas(self) -> NDArray[np.float64]:
        """Region areas, shape (N,)."""
        if "areas" in self.extra:
            return np.asarray(self.extra["areas"], dtype=np.float64)
        return self.members.astype(np.float64) @ self.weights

    @property
    def fractions(self) -> NDArray[np.float64]:
        """Region area over the object's surface area, shape (N,)."""
        return self.areas / self.object.area



def compute_regions(
    family: Family,
    obj: ObjectMesh,
    method: str = "sample",
    samples: int = 20000,
    seed: int = 0,
    at: str = "area",
    progress: Any = None,
    wrench_samples: int | None = None,
    construction: str = "certified",
    depth: int | None = None,
    connected: bool = False,
    radius: float | None = None,
) -> Regions:
    """Contact regions of ``family`` on ``obj`` (section 8).

    Parameters
    ----------
    family : Family
    obj : ObjectMesh
        In its own frame; it is moved so its centre of mass meets the example's.
    method : {"sample", "project"}
        ``sample``: test candidate contacts (section 8.1); ``project``: exact
        polygons on the planar faces (section 8.2, :mod:`exgrasp.regions.project`).
    samples : int
        ``sample``: number of area-uniform surface samples (``at="area"``);
        ``project``: points drawn from each region's patches for drawing grasps.
    seed : int
        Seed of the surface sampler (or of the points drawn from patches).
    at : {"area", "vertices"}
        ``sample``: candidates at area samples or at mesh vertices.
    progress : callable, optional
        Called with the number of decisions (``sample``) or contacts
        (``project``) done so far.
    wrench_samples : int, optional
        ``project``: ``J``, wrench samples on the friction pyramid's boundary.
    construction : {"certified", "hull"}
        ``project``: certified patches (default) or eqs. 38-39 as printed.
    depth : int, optional
        ``project``: splits of an uncertified triangle before it is dropped.
    connected : bool
        Keep per contact the connected component of ``W_n`` holding the example's
        contact, grown from it (:mod:`exgrasp.regions.connected` states the rule).
    radius : float, optional
        ``connected`` with area samples: neighbour radius (m).
    """
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if at not in CANDIDATES:
        raise InputError(f"at: expected one of {', '.join(CANDIDATES)}, got {at!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InputError(f"samples: expected an integer >= 1, got {samples!r}")
    t0 = time.perf_counter()
    placed = place_object(obj, family)
    if method == "project":
        from .project import DEFAULT_DEPTH, project_regions

        # progress in the units of the sample method: decisions (contacts x samples)
        step = None if progress is None else (lambda k: progress(k * int(samples)))
        result = project_regions(family, placed, wrench_samples, construction,
                                 DEFAULT_DEPTH if depth is None else depth,
                                 points=min(int(samples), _PROJECT_POINTS), seed=int(seed),
                                 progress=step, connected=connected)
    else:
        from .sample import sample_regions

        result = sample_regions(family, placed, int(samples), int(seed), at, progress,
                                connected=connected, radius=radius)
    elapsed = time.perf_counter() - t0
    timings = dict(family.timings)
    timings["regions"] = elapsed
    timings["total"] = timings.get("hull", 0.0) + timings.get("epsilon", 0.0) + elapsed
    return Regions(family=family, object=placed, method=method, timings=timings,
                   translation_from_mesh=family.example.center_of_mass - obj.center_of_mass,
                   **result)

"""Regions by sampling the surface and testing each sample (section 8.1, eqs. 30-35).

Every candidate contact is decided exactly against every region. Two things
make that fast without changing a single decision:

* candidates that take the roles of several contacts with the same model share
  one ``Y(c)`` (the wrenches depend on the model, the centre of mass and the
  torque scale, not on the contact index), and share the training of the
  screening facets;
* area samples are decided cell by cell (``cells=True``): each face that holds
  samples is a planar cell; a cell is rejected or accepted as a whole when a
  certificate holds at its three corners (:func:`~exgrasp.membership.decide_cells`:
  ``Y`` is affine on a planar cell, so a corner certificate covers the cell),
  otherwise it is split into four and the test repeats. Only the samples of
  small undecided cells along region boundaries are decided one by one. A
  cell certificate carries an extra margin of ``TOL.membership`` times the
  wrench scale, so it agrees with the sample-by-sample answer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.contact import wrench_components
from ..core.family import Family, MembershipStats
from ..core.grasp import Grasp
from ..core.membership.blas import single_threaded_blas
from ..core.membership.cells_kernel import rejected_whole
from ..core.membership.decide import (
    decide_cells,
    decide_prepared,
    grow_all_prepared,
)
from ..core.membership.kernel import kernel_enabled
from ..core.membership.screen import (
    ConstraintSet,
    JointConstraints,
    Screen,
    component_major,
    greedy_cover,
)
from ..errors import InputError
from ..mesh.objects import ObjectMesh, sample_surface, vertex_candidates
from ..tol import TOL

_BATCH = 100_000
_TRAIN = 256
_GROW_WRENCHES_AT_ONCE = 20_000
"""Growing regions over at most this many candidates, their wrenches are computed once per
contact class (not per batch): cheaper even where a region covers a small part."""
_SPLIT_MIN = 12
_MAX_DEPTH = 12


def vertex_areas(obj: ObjectMesh) -> np.ndarray:
    """A third of the area of every face around each vertex (m^2), shape (V,), read-only.

    Computed once per mesh and shared with its translated copies
    (:meth:`~exgrasp.mesh.objects.ObjectMesh.derived`). ``np.bincount`` adds the
    thirds in the order ``np.add.at`` did (face by face, corner by corner, from 0),
    so the same numbers, ten times faster.
    """
    def thirds() -> np.ndarray:
        out = np.bincount(obj.faces.reshape(-1), weights=np.repeat(obj.face_areas / 3.0, 3),
                          minlength=len(obj.vertices))
        out.flags.writeable = False
        return out

    return obj.derived("sample.vertex_areas", thirds, translation_invariant=True)


def contact_classes(family: Family) -> list[list[int]]:
    """Contacts whose candidates have the same wrenches ``Y(c)``, grouped.

    The example says which (:meth:`~exgrasp.core.grasplike.GraspLike.candidate_classes`):
    for a :class:`~exgrasp.core.grasp.Grasp` (one centre of mass and torque
    scale), the contacts with equal models.
    """
    return family.example.candidate_classes()


def candidate_components(family: Family, n: int, positions: NDArray[np.float64],
                         normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """``component_major(family.candidate_wrenches(n, positions, normals))``, shape (D, L, S).

    For a plain :class:`~exgrasp.core.grasp.Grasp` (whose candidate wrenches are
    :func:`~exgrasp.core.contact.contact_wrenches` of contact ``n``'s model, its centre of
    mass and torque scale) they are computed component-major directly
    (:func:`~exgrasp.core.contact.wrench_components`, the same numbers), which saves the
    two transpositions; any other example goes through its own ``candidate_wrenches``.
    """
    ex = family.example
    if type(ex) is Grasp and type(family).candidate_wrenches is Family.candidate_wrenches:
        return wrench_components(positions, normals, ex.models[n], ex.center_of_mass,
                                 ex.torque_scale)
    return component_major(family.candidate_wrenches(n, positions, normals))


class _Constraints:
    """Facets, bounds, groups and screening facets of each contact of a family (each
    contact's made on first use)."""

    def __init__(self, family: Family) -> None:
        self.family = family
        self.acceptance = family.acceptance
        self.screen: dict[int, Screen] = {}
        self.margin = TOL.membership * family.hull.scale
        self._parts: dict[int, tuple[NDArray[np.int64], list[NDArray[np.int64]], ConstraintSet]] = {}

    def _part(self, n: int) -> tuple[NDArray[np.int64], list[NDArray[np.int64]], ConstraintSet]:
        part = self._parts.get(n)
        if part is None:
            u, g = self.family.constraints(n)
            part = (u, g, ConstraintSet.of(np.take(self.family.hull.normals, u, axis=0),
                                           self.acceptance[u], g))
            self._parts[n] = part
        return part

    def union(self, n: int) -> NDArray[np.int64]:
        """Facets of contact ``n`` (indices into the hull's)."""
        return self._part(n)[0]

    def groups(self, n: int) -> list[NDArray[np.int64]]:
        """Each group's positions among :meth:`union`'s facets."""
        return self._part(n)[1]

    def set(self, n: int) -> ConstraintSet:
        return self._part(n)[2]

    def joint(self, contacts: list[int]) -> JointConstraints:
        """The facets of ``contacts`` in one array (one gather from the hull's)."""
        return JointConstraints.of(self.family.hull.normals, self.acceptance,
                                   [self.family.rho[n] for n in contacts])

    def normals(self, n: int) -> NDArray[np.float64]:
        return self.set(n).normals

    def bounds(self, n: int) -> NDArray[np.float64]:
        return self.set(n).bounds

    def train(self, contacts: list[int], positions: NDArray[np.float64],
              normals: NDArray[np.float64], seed: int) -> None:
        """Screening facets for ``contacts`` (one class) from one shared subset of candidates."""
        if kernel_enabled():  # the compiled kernel needs no screening facets
            return
        todo = [n for n in contacts if n not in self.screen and len(self.union(n))]
        if not todo or not len(positions):
            return
        rng = np.random.default_rng(seed)
        size = min(len(positions), _TRAIN, max(64, len(positions) // 16))
        pick = np.sort(rng.choice(len(positions), size=size, replace=False))
        y = self.family.candidate_wrenches(todo[0], positions[pick], normals[pick])
        used = np.unique(np.concatenate([self.union(n) for n in todo]))
        best = np.full((len(pick), self.family.hull.n_facets), np.inf)
        best[:, used] = (np.matmul(y, self.family.hull.normals[used].T).max(axis=1)
                         - self.acceptance[used])
        for n in todo:
            self.screen[n] = Screen(first=greedy_cover(best[:, self.union(n)] < 0.0))


def _barycentric(obj: ObjectMesh, positions: NDArray[np.float64], face: NDArray[np.int64]):
    """``(u, v)`` with ``x = P0 + u (P1 - P0) + v (P2 - P0)`` on each sample's face."""
    tri = obj.vertices[obj.faces[face]]
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    d = positions - tri[:, 0]
    g11 = np.einsum("ij,ij->i", e1, e1)
    g12 = np.einsum("ij,ij->i", e1, e2)
    g22 = np.einsum("ij,ij->i", e2, e2)
    b1 = np.einsum("ij,ij->i", e1, d)
    b2 = np.einsum("ij,ij->i", e2, d)
    det = g11 * g22 - g12 * g12
    det = np.where(det > 0, det, 1.0)
    u = np.clip((g22 * b1 - g12 * b2) / det, 0.0, 1.0)
    v = np.clip((g11 * b2 - g12 * b1) / det, 0.0, 1.0)
    over = u + v > 1.0
    s = np.where(over, u + v, 1.0)
    return u / s, v / s


def _split(corners: NDArray[np.float64], u: NDArray[np.float64], v: NDArray[np.float64]):
    """Child (0-3) of each point in the 4-split of its triangle, its child corners and coordinates.

    Children: 0 ``(P0, m01, m02)``, 1 ``(m01, P1, m12)``, 2 ``(m02, m12, P2)``,
    3 ``(m12, m02, m01)`` (the middle one).
    """
    p0, p1, p2 = corners[:, 0], corners[:, 1], corners[:, 2]
    m01, m02, m12 = (p0 + p1) / 2, (p0 + p2) / 2, (p1 + p2) / 2
    child = np.full(len(u), 3, dtype=np.int64)
    child[u >= 0.5] = 1
    child[v >= 0.5] = 2
    child[(u < 0.5) & (v < 0.5) & (u + v < 0.5)] = 0
    nu = np.select([child == 0, child == 1, child == 2], [2 * u, 2 * u - 1, 2 * u], 1 - 2 * u)
    nv = np.select([child == 0, child == 1, child == 2], [2 * v, 2 * v, 2 * v - 1], 1 - 2 * v)
    kids = np.stack([
        np.stack([p0, m01, m02], axis=1), np.stack([m01, p1, m12], axis=1),
        np.stack([m02, m12, p2], axis=1), np.stack([m12, m02, m01], axis=1),
    ], axis=1)  # (C, 4, 3, 3)
    return child, kids, np.clip(nu, 0.0, 1.0), np.clip(nv, 0.0, 1.0)


def _decide_by_cells(
    family: Family,
    con: _Constraints,
    n: int,
    obj: ObjectMesh,
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    face: NDArray[np.int64],
    uv: tuple[NDArray[np.float64], NDArray[np.float64]],
    stats: MembershipStats,
) -> NDArray[np.bool_]:
    """Members of region ``n`` among area samples, deciding planar cells first."""
    s = len(positions)
    out = np.zeros(s, dtype=bool)
    nrm, bnd, groups = con.normals(n), con.bounds(n), con.groups(n)
    screen = con.screen.get(n)
    cell_face, cell_of = np.unique(face, return_inverse=True)
    corners = obj.vertices[obj.faces[cell_face]]  # (C, 3, 3)
    u, v = uv
    pending = np.arange(s)
    direct: list[NDArray[np.int64]] = []
    by_cells = 0
    for depth in range(_MAX_DEPTH + 1):
        c = len(cell_face)
        if c == 0:
            break
        cn = obj.face_normals[cell_face]
        y = family.candidate_wrenches(n, corners.reshape(-1, 3), np.repeat(cn, 3, axis=0))
        status = decide_cells(y.reshape(c, 3, *y.shape[1:]), nrm, bnd, groups, 0.0, con.margin,
                              screen.first if screen is not None else None)
        st = status[cell_of]
        out[pending[st == 1]] = True
        by_cells += int(np.count_nonzero(st))
        left = st == 0
        pending, cell_of, u, v = pending[left], cell_of[left], u[left], v[left]
        if not len(pending):
            break
        count = np.bincount(cell_of, minlength=c)
        split = (count > _SPLIT_MIN) & (depth < _MAX_DEPTH)
        small = ~split[cell_of]
        if np.any(small):
            direct.append(pending[small])
            keep = ~small
            pending, cell_of, u, v = pending[keep], cell_of[keep], u[keep], v[keep]
        if not len(pending):
            break
        child, kids, u, v = _split(corners[cell_of], u, v)
        key = cell_of * 4 + child
        uniq, cell_of = np.unique(key, return_inverse=True)
        # corners of each new cell: the child of its parent
        first = np.zeros(len(uniq), dtype=np.int64)
        first[cell_of] = np.arange(len(key))
        corners = kids[first, child[first]]
        cell_face = cell_face[uniq // 4]
    stats.candidates += by_cells
    stats.by_cells += by_cells
    accepted = int(out.sum())
    stats.accepted_fast += accepted
    stats.rejected_fast += by_cells - accepted
    if direct:
        idx = np.concatenate(direct)
        yt = candidate_components(family, n, positions[idx], normals[idx])
        out[idx] = decide_prepared(yt, con.set(n), 0.0, stats,
                                   con.screen.setdefault(n, Screen()))
    return out


def _decide_by_faces(family: Family, con: _Constraints, contacts: list[int], obj: ObjectMesh,
                     positions: NDArray[np.float64], normals: NDArray[np.float64],
                     face: NDArray[np.int64], stats: MembershipStats) -> NDArray[np.bool_]:
    """Members (len(contacts), S) of one contact class among area samples (compiled kernel).

    The samples of a face that one facet rejects at the face's three corners are
    rejected without a test of their own, and their wrenches are not computed
    unless another contact of the class needs them. Exact: on a face, every
    sample has the face's normal, so its extremes ``Y_j(x)`` are affine in ``x``
    and ``max_j n_h . Y_j(x)`` is at most the maximum over the corners
    (:func:`~exgrasp.core.membership.cells_kernel.rejected_whole`; the corners'
    values must stay below ``b_h`` by the cell margin ``TOL.membership`` times the
    wrench scale, far above the rounding of a sample's position on its face). Only
    rejections are made this way, so every member is still certified by its own
    wrenches; the statistics count these samples as fast rejections.
    """
    uf, first, inv = np.unique(face, return_index=True, return_inverse=True)
    corners = obj.vertices[obj.faces[uf]].reshape(-1, 3)
    yc = family.candidate_wrenches(contacts[0], corners, np.repeat(normals[first], 3, axis=0))
    starts = np.arange(len(uf), dtype=np.int64) * 3
    keep = np.stack([~rejected_whole(yc, starts, con.normals(n), con.bounds(n), -con.margin)[inv]
                     for n in contacts])
    need = np.flatnonzero(keep.any(axis=0))
    out = np.zeros((len(contacts), len(positions)), dtype=bool)
    yt = candidate_components(family, contacts[0], positions[need], normals[need])
    for i, n in enumerate(contacts):
        rows = np.flatnonzero(keep[i, need])
        skipped = len(positions) - len(rows)
        stats.candidates += skipped
        stats.rejected_fast += skipped
        out[i, need[rows]] = decide_prepared(np.ascontiguousarray(yt[:, :, rows]), con.set(n),
                                             0.0, stats, con.screen.setdefault(n, Screen()))
    return out


def _decide_all(family, con, obj, positions, normals, face, uv, members, stats, seed,
                use_cells, progress) -> None:
    """Fill ``members`` (N, S), contact class by class, batch by batch."""
    n_cand = len(positions)
    done = 0
    by_faces = face is not None and not use_cells and kernel_enabled()
    for contacts in contact_classes(family):
        con.train(contacts, positions, normals, seed)
        for start in range(0, n_cand, _BATCH):
            stop = min(n_cand, start + _BATCH)
            sl = slice(start, stop)
            if by_faces:
                members[contacts, sl] = _decide_by_faces(family, con, contacts, obj,
                                                         positions[sl], normals[sl], face[sl],
                                                         stats)
                done += (stop - start) * len(contacts)
                if progress is not None:
                    progress(done)
                continue
            yt = None if use_cells else candidate_components(
                family, contacts[0], positions[sl], normals[sl])
            for n in contacts:
                if use_cells:
                    members[n, sl] = _decide_by_cells(
                        family, con, n, obj, positions[sl], normals[sl], face[sl],
                        (uv[0][sl], uv[1][sl]), stats)
                else:
                    members[n, sl] = decide_prepared(yt, con.set(n), 0.0, stats,
                                                     con.screen.setdefault(n, Screen()))
                done += stop - start
                if progress is not None:
                    progress(done)


def _grow_all(family, con, positions, normals, adjacency, landing, members, stats,
              seed) -> tuple[list[int | None], list[str | None]]:
    """Fill ``members`` (N, S) with each contact's connected region, grown from its seed
    (:mod:`exgrasp.regions.connected`); returns the seeds and why a region is empty, per
    contact."""
    from .connected import EMPTY, SEED_OUTSIDE, by_distance, nearest_each
    from .grow import grow_component

    seeds: list[int | None] = [None] * family.n_contacts
    reasons: list[str | None] = [None] * family.n_contacts
    closest = nearest_each(positions, landing.points)  # each contact's seed on the object
    for contacts in contact_classes(family):
        con.train(contacts, positions, normals, seed)
        # few candidates: their wrenches once for the class (one call beats one per batch)
        yt_all = (candidate_components(family, contacts[0], positions, normals)
                  if len(positions) <= _GROW_WRENCHES_AT_ONCE else None)
        compiled = yt_all is not None and kernel_enabled()
        knowns: list[np.ndarray | None] = []
        for n in contacts:
            screen = con.screen.setdefault(n, Screen())

            def decide(rows, n=n, screen=screen, yt_all=yt_all):
                if yt_all is not None:
                    yt = np.ascontiguousarray(yt_all[:, :, rows])
                else:
                    yt = candidate_components(family, n, positions[rows], normals[rows])
                return decide_prepared(yt, con.set(n), 0.0, stats, screen)

            known = None
            if landing.on_object[n]:
                start: int | None = int(closest[n])
            else:  # the member nearest to the landing point: decide outwards until one is found
                order, start = by_distance(positions, landing.points[n]), None
                known = np.full(len(positions), -1, dtype=np.int8)
                lo, size = 0, _TRAIN
                while lo < len(order) and start is None:
                    rows = np.sort(order[lo : lo + size])
                    known[rows] = decide(rows)
                    hit = order[lo : lo + size][known[order[lo : lo + size]] == 1]
                    start = int(hit[0]) if len(hit) else None
                    lo, size = lo + size, 4 * size
            seeds[n] = start
            knowns.append(known)
            if start is None:
                reasons[n] = EMPTY
            elif not compiled:
                comp, _ = grow_component(adjacency, start, decide, known=known)
                members[n] = comp
                reasons[n] = None if comp[start] else SEED_OUTSIDE
        if compiled:  # every contact of the class grown in one compiled call
            starts = np.array([-1 if seeds[n] is None else seeds[n] for n in contacts],
                              dtype=np.int64)
            comps, _ = grow_all_prepared(yt_all, con.joint(contacts), 0.0, stats,
                                         adjacency.indptr, adjacency.indices, starts, knowns)
            for i, n in enumerate(contacts):
                if seeds[n] is not None:
                    members[n] = comps[i]
                    reasons[n] = None if comps[i, seeds[n]] else SEED_OUTSIDE
    return seeds, reasons


def sample_regions(
    family: Family,
    obj: ObjectMesh,
    samples: int,
    seed: int,
    at: str = "area",
    progress: Any = None,
    cells: bool = False,
    connected: bool = False,
    radius: float | None = None,
    grow: bool = True,
) -> dict:
    """Decide every candidate contact against every region.

    Parameters
    ----------
    family : Family
    obj : ObjectMesh
        In the example's frame.
    samples : int
        Area-uniform samples (``at="area"``).
    seed : int
    at : {"area", "vertices"}
    progress : callable, optional
        Called with the number of (candidate, contact) decisions made so far.
    cells : bool
        Decide area samples cell by cell first (same answers, faster).
    connected : bool
        Keep per contact only the connected component of ``W_n`` that holds the
        example's contact (:mod:`exgrasp.regions.connected`); vertices are
        joined by mesh edges, area samples within ``radius``.
    radius : float, optional
        m; area samples closer than this are neighbours (``connected``; default
        :func:`~exgrasp.regions.grow.default_radius`, twice the mean spacing).
    grow : bool
        ``connected``: grow each region from its seed, deciding only its
        frontier (default); False decides every candidate and then takes the
        component (the same answer; for tests and comparisons).

    Returns
    -------
    dict
        The fields of :class:`~exgrasp.regions.Regions` that the method fills:
        positions, normals, weights, members, params, stats.
    """
    if at == "vertices":
        positions, normals = vertex_candidates(obj)
        weights = vertex_areas(obj)
        face = None
    else:
        positions, normals, face = sample_surface(obj, samples, seed)
        weights = np.full(len(positions), obj.area / len(positions))
    n_cand = len(positions)
    members = np.zeros((family.n_contacts, n_cand), dtype=bool)
    stats = MembershipStats()
    con = _Constraints(family)
    use_cells = cells and face is not None and not (connected and grow)
    uv = _barycentric(obj, positions, face) if use_cells else None
    params: dict[str, Any] = {"samples": int(n_cand), "seed": int(seed), "at": at}
    if connected:
        from .connected import connected_members, land
        from .grow import default_radius, mesh_adjacency, radius_adjacency

        landing = land(family.example.positions, obj)
        if at == "vertices":
            adjacency = mesh_adjacency(obj.faces, n_cand)
        else:
            radius = default_radius(obj.area, n_cand) if radius is None else float(radius)
            if not radius > 0:
                raise InputError(f"radius: expected a number > 0 (m), got {radius!r}")
            adjacency = radius_adjacency(positions, normals, radius)
            params["radius"] = radius
    with single_threaded_blas():
        if connected and grow:
            seeds, reasons = _grow_all(family, con, positions, normals, adjacency, landing,
                                       members, stats, seed)
            if progress is not None:
                progress(n_cand * family.n_contacts)
        else:
            _decide_all(family, con, obj, positions, normals, face, uv, members, stats, seed,
                        use_cells, progress)
    if connected:
        if not grow:
            members, seeds, reasons = connected_members(members, adjacency, positions, landing)
        params["connected"] = {
            "rule": "mesh edges" if at == "vertices" else "radius graph, normals n_i . n_j > 0",
            "seeds": seeds, "landing_distance": [float(d) for d in landing.distance],
            "on_object": [bool(b) for b in landing.on_object], "empty_reasons": reasons}
    for a in (positions, normals, weights, members):
        a.flags.writeable = False
    return {"positions": positions, "normals": normals, "weights": weights,
            "members": members, "params": params, "stats": stats}

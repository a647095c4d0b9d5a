"""Regions in 3-D space for expected surface normals (section 8.3, eqs. 40-41).

For an expected outward normal ``f``, a wrench sample ``w_j(x) = Y(x) alpha_j``
is affine in the contact position ``x`` (eq. 40): with ``z = x - com``, the
constraint ``w_j . n_h >= b_h`` reads ``z . (F_j x n_h^tau) / ts + n_h^F . F_j +
n_h^tau . M_j / ts >= b_h``. Per contact ``n`` (eq. 41):

* ``P_jl``: the box ``bounds`` cut by the half-spaces of ``rho_{n,l}`` for sample j;
* ``P(W_{n,l}) = ConvexHull(union_j P_jl)``; ``P_3D(W_n) = intersection_l``,
  and, with several normals, the intersection over them.

A frictionless contact has one wrench, which does not change when the contact
moves along ``f`` (``(x + t f) x f = x x f``): the region is an infinite
extrusion along ``f``, reported as such and clipped to ``bounds``.

As on faces (:mod:`exgrasp.regions.project`), the hull is not guaranteed with
friction. The polyhedron is therefore checked: split into tetrahedra, each
certified as a whole by :func:`~exgrasp.membership.decide_cells` for every
normal (``Y`` is affine in ``x`` for a fixed normal, so one ``alpha`` per
extreme that holds at the four corners holds inside), undecided ones split in
eight up to ``depth`` times.

Only certified geometry is a region. ``status``:

* ``"certified"``: every point of the polyhedron passed; it is the region
  (``halfspaces``, ``vertices``; ``pieces`` are its tetrahedra);
* ``"partial"``: the region is the certified tetrahedra (``pieces``) only. The
  polyhedron is kept as ``outer_bound`` (it leaks: points of it fail the exact
  test), with an :class:`~exgrasp.errors.ExgraspWarning`; it is never sampled;
* ``"empty"``: eq. 41 leaves no volume (an LP proved it infeasible, or it is
  flat);
* ``"failed"``: Qhull or the LP could not compute it (``reason`` says why); this
  is not a statement that the region is empty.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.contact import contact_forces
from ..core.family import Family
from ..core.grasp import Grasp
from ..core.membership.blas import single_threaded_blas
from ..core.membership.decide import decide_cells
from ..errors import ArgumentError, ExgraspWarning, InputError
from ..tol import TOL
from .project import wrench_samples

DEFAULT_DEPTH = 2
SPACE_FORMAT = "exgrasp.space/2"


STATUSES: tuple[str, ...] = ("certified", "partial", "empty", "failed")


@dataclass(frozen=True)
class OuterBound:
    """The uncertified polyhedron of eq. 41 (it contains the region, and more): never sampled.

    ``halfspaces`` (H, 4) rows ``a x + b y + c z <= d``, ``vertices`` (V, 3) m, ``volume`` m^3.
    """

    halfspaces: NDArray[np.float64]
    vertices: NDArray[np.float64]
    volume: float

    def to_dict(self) -> dict:
        return {"halfspaces": self.halfspaces.tolist(), "vertices": self.vertices.tolist(),
                "volume": self.volume,
                "warning": "not certified: points of this polyhedron may fail the guarantee; "
                           "it is never sampled (the region is 'pieces')"}


@dataclass(frozen=True)
class SpaceRegion:
    """The region of one contact in 3-D space: certified geometry only.

    Attributes
    ----------
    index : int
    status : {"certified", "partial", "empty", "failed"}
        See the module docstring.
    pieces : ndarray, shape (P, 4, 3)
        Certified tetrahedra, m: the region.
    certified_volume : float
        Their volume, m^3 (the region's volume).
    halfspaces : ndarray, shape (H, 4)
        ``status == "certified"``: the polyhedron (the region), rows ``(a, b, c, d)``,
        ``a x + b y + c z <= d`` (unit ``(a, b, c)``); otherwise (0, 4).
    vertices : ndarray, shape (V, 3)
        Its vertices (``certified`` only; otherwise (0, 3)).
    outer_bound : OuterBound or None
        ``status == "partial"``: the uncertified polyhedron, never part of the region.
    extrusion : ndarray of shape (3,) or None
        Frictionless: the direction of the infinite extrusion (clipped to bounds).
    reason : str or None
        ``status == "failed"``: what failed.
    """

    index: int
    status: str
    pieces: NDArray[np.float64]
    certified_volume: float
    halfspaces: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))
    vertices: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    outer_bound: OuterBound | None = None
    extrusion: NDArray[np.float64] | None = None
    reason: str | None = None

    @property
    def certified(self) -> bool:
        """The whole polyhedron of eq. 41 passed the exact test."""
        return self.status == "certified"

    @property
    def empty(self) -> bool:
        """Eq. 41 leaves no volume (not set when the computation failed)."""
        return self.status == "empty"

    @property
    def failed(self) -> bool:
        return self.status == "failed"

    @property
    def volume(self) -> float:
        """The region's volume, m^3: the certified volume."""
        return self.certified_volume

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether points (k, 3) lie in the region (certified geometry, within ``tol`` m)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self.certified:
            return np.all(p @ self.halfspaces[:, :3].T <= self.halfspaces[:, 3] + tol, axis=1)
        return in_tetrahedra(self.pieces, p, tol)

    def to_dict(self) -> dict:
        out: dict = {"index": self.index, "status": self.status, "empty": self.empty,
                     "certified": self.certified, "volume": self.certified_volume,
                     "certified_volume": self.certified_volume, "pieces": self.pieces.tolist(),
                     "extrusion": None if self.extrusion is None else self.extrusion.tolist()}
        if self.certified:
            out["halfspaces"] = self.halfspaces.tolist()
            out["vertices"] = self.vertices.tolist()
        if self.outer_bound is not None:
            out["outer_bound"] = self.outer_bound.to_dict()
        if self.reason is not None:
            out["reason"] = self.reason
        return out


def in_tetrahedra(tets: NDArray[np.float64], points: NDArray[np.float64],
                  tol: float = 0.0) -> NDArray[np.bool_]:
    """Whether points (k, 3) lie in any of the tetrahedra (P, 4, 3), within about ``tol`` m."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.zeros(len(p), dtype=bool)
    tets = np.asarray(tets, dtype=np.float64).reshape(-1, 4, 3)
    e = tets[:, 1:] - tets[:, :1]  # (P, 3, 3): edge vectors e1, e2, e3 as rows
    det = np.einsum("pi,pi->p", e[:, 0], np.cross(e[:, 1], e[:, 2]))
    keep = np.abs(det) > 0  # a flat tetrahedron holds no volume (and has no inverse)
    tets, e, det = tets[keep], e[keep], det[keep]
    if not len(tets) or not len(p):
        return out
    # the inverse of the matrix with columns e1, e2, e3 by its adjugate: rows e2 x e3,
    # e3 x e1, e1 x e2 over det. Unlike np.linalg.inv it never raises on a sliver whose
    # det is tiny but not zero (1e-33 m^3 happens, and LU may then meet a zero pivot)
    inv = np.stack([np.cross(e[:, 1], e[:, 2]), np.cross(e[:, 2], e[:, 0]),
                    np.cross(e[:, 0], e[:, 1])], axis=1) / det[:, None, None]
    edge = np.linalg.norm(tets[:, 1:] - tets[:, :1], axis=2).max(axis=1)  # (P,)
    slack = tol / np.maximum(edge, 1e-300) + 1e-12
    for s in range(0, len(p), 256):
        q = p[s : s + 256]
        lam = np.einsum("pij,kpj->kpi", inv, q[:, None] - tets[None, :, 0])  # (k, P, 3)
        low = np.minimum(lam.min(axis=2), 1 - lam.sum(axis=2))
        out[s : s + 256] = (low >= -slack[None]).any(axis=1)
    return out


@dataclass(frozen=True)
class SpaceResult:
    """Regions of every contact in space, for the given normals and bounds."""

    family: Family
    normals: NDArray[np.float64]
    bounds: NDArray[np.float64]
    regions: tuple[SpaceRegion, ...]
    wrench_samples: int
    timings: dict = field(default_factory=dict)
    contact_normals: tuple[NDArray[np.float64], ...] | None = None
    """Per contact, the normals its region was computed for (F_n, 3); None: ``normals`` for all."""

    def normals_of(self, n: int) -> NDArray[np.float64]:
        """The expected outward normals (F_n, 3) of contact ``n``'s region."""
        return self.normals if self.contact_normals is None else self.contact_normals[n]


def default_bounds(example: Grasp, factor: float = 1.5) -> NDArray[np.float64]:
    """A cube about the centre of mass, ``factor`` times the farthest contact away: (2, 3)."""
    reach = float(np.linalg.norm(example.positions - example.center_of_mass, axis=1).max())
    half = factor * (reach if reach > 0 else 1.0)
    return np.stack([example.center_of_mass - half, example.center_of_mass + half])


def _box(bounds: NDArray[np.float64]) -> NDArray[np.float64]:
    """Half-spaces ``[a, b, c, d]`` (``a x + b y + c z <= d``) of an axis box."""
    lo, hi = bounds
    eye = np.eye(3)
    return np.vstack([np.hstack([eye, hi[:, None]]), np.hstack([-eye, -lo[:, None]])])


class _Failed(Exception):
    """Qhull or the LP could not compute a polytope (not: the polytope is empty)."""


def _polytope(halfspaces: NDArray[np.float64], scale: float) -> NDArray[np.float64]:
    """Vertices of ``{x : A x <= d}`` (bounded), or an empty (0, 3) array when it is empty or
    flat (the LP proved it infeasible, or its inscribed ball has radius <= ``TOL.flat_polyhedron * scale``).

    Raises ``_Failed`` when the LP or Qhull fails.
    """
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    a, d = halfspaces[:, :3], halfspaces[:, 3]
    norm = np.linalg.norm(a, axis=1)
    # Chebyshev centre: max r s.t. a x + |a| r <= d
    res = linprog(np.array([0.0, 0.0, 0.0, -1.0]), A_ub=np.hstack([a, norm[:, None]]), b_ub=d,
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if res.status == 2:  # infeasible
        return np.zeros((0, 3))
    if res.status != 0:
        raise _Failed(f"Chebyshev-centre LP: {res.message}")
    if res.x[3] <= TOL.flat_polyhedron * scale:
        return np.zeros((0, 3))
    try:
        hs = HalfspaceIntersection(np.hstack([a, -d[:, None]]), res.x[:3])
        pts = hs.intersections
        hull = ConvexHull(pts)
    except (QhullError, ValueError) as exc:
        raise _Failed(f"Qhull (half-space intersection): {str(exc).splitlines()[0]}") from exc
    return pts[hull.vertices]


def _hull_halfspaces(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Facets ``[a, b, c, d]`` and volume of the convex hull of 3-D points; ``_Failed`` if Qhull fails."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError) as exc:
        raise _Failed(f"Qhull (convex hull): {str(exc).splitlines()[0]}") from exc
    eq = hull.equations  # a x + e <= 0
    return np.hstack([eq[:, :3], -eq[:, 3:4]]), float(hull.volume)


def _sample_halfspaces(family: Family, n: int, normal: NDArray[np.float64],
                       alphas: NDArray[np.float64], rho: NDArray[np.int64],
                       bounds_h: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Eq. 40: for each sample j, the half-spaces ``a x <= d`` of ``rho`` (list of (R, 4))."""
    ex = family.example
    forces, moments = contact_forces(normal[None], ex.models[n])
    fj = alphas @ forces[0]
    mj = alphas @ moments[0]
    ts = ex.torque_scale
    nh = family.hull.normals[rho]
    nf, nt = nh[:, :3], nh[:, 3:]
    com = ex.center_of_mass
    out = []
    for j in range(len(fj)):
        g = np.cross(fj[j][None, :], nt) / ts  # (R, 3): z . g + c >= b
        c = nf @ fj[j] + nt @ mj[j] / ts
        # g . (x - com) + c >= b  <=>  -g . x <= c - b - g . com
        out.append(np.hstack([-g, (c - bounds_h[rho] - g @ com)[:, None]]))
    return out


def _tets(vertices: NDArray[np.float64]) -> NDArray[np.float64]:
    """Delaunay tetrahedra (T, 4, 3) of a convex polytope's vertices."""
    from scipy.spatial import Delaunay, QhullError

    try:
        tri = Delaunay(vertices)
    except (QhullError, ValueError) as exc:
        raise _Failed(f"Qhull (Delaunay): {str(exc).splitlines()[0]}") from exc
    return vertices[tri.simplices]


def _split_tet(t: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Eight tetrahedra of the midpoint subdivision of one."""
    a, b, c, d = t
    ab, ac, ad, bc, bd, cd = (a + b) / 2, (a + c) / 2, (a + d) / 2, (b + c) / 2, (b + d) / 2, (c + d) / 2
    return [np.stack(x) for x in (
        (a, ab, ac, ad), (ab, b, bc, bd), (ac, bc, c, cd), (ad, bd, cd, d),
        (ab, ac, ad, bd), (ab, ac, bc, bd), (ac, ad, bd, cd), (ac, bc, bd, cd))]


def _volume(t: NDArray[np.float64]) -> float:
    return abs(float(np.linalg.det(t[1:] - t[0]))) / 6.0


def _certify(family: Family, n: int, tets: NDArray[np.float64], normals: NDArray[np.float64],
             depth: int, margin: float) -> tuple[list[NDArray[np.float64]], bool]:
    """Certified tetrahedra and whether all of ``tets`` was certified."""
    union, groups = family.constraints(n)
    nrm = family.hull.normals[union]
    bnd = family.acceptance[union]
    cells = list(tets)
    kept: list[NDArray[np.float64]] = []
    complete = True
    for level in range(depth + 1):
        if not cells:
            break
        arr = np.stack(cells)
        ok = np.ones(len(arr), dtype=bool)
        rejected = np.zeros(len(arr), dtype=bool)
        for f in normals:
            y = family.candidate_wrenches(n, arr.reshape(-1, 3), np.repeat(f[None], arr.size // 3, 0))
            st = decide_cells(y.reshape(len(arr), 4, *y.shape[1:]), nrm, bnd, groups, 0.0, margin)
            ok &= st == 1
            rejected |= st == -1
        nxt = []
        for t, good, bad in zip(cells, ok.tolist(), rejected.tolist(), strict=True):
            if good:
                kept.append(t)
            else:
                complete = False
                if not bad and level < depth:
                    nxt += _split_tet(t)
        cells = nxt
    return kept, complete


def _region(family: Family, n: int, f: NDArray[np.float64], box_hs: NDArray[np.float64],
            bounds_h: NDArray[np.float64], scale: float, alphas: NDArray[np.float64], depth: int,
            margin: float, extrusion: NDArray[np.float64] | None) -> SpaceRegion:
    """Eq. 41 and its certification for contact ``n``; raises ``_Failed``."""
    pieces_hs = [box_hs]
    for normal in f:
        for rho in family.rho[n]:
            if not len(rho):
                continue
            pts = []
            for hs in _sample_halfspaces(family, n, normal, alphas, rho, bounds_h):
                v = _polytope(np.vstack([box_hs, hs]), scale)
                if len(v):
                    pts.append(v)
            if not pts:
                return SpaceRegion(n, "empty", np.zeros((0, 4, 3)), 0.0, extrusion=extrusion)
            hull_hs, _ = _hull_halfspaces(np.concatenate(pts))
            pieces_hs.append(hull_hs)
    verts = _polytope(np.vstack(pieces_hs), scale)
    if len(verts) < 4:
        return SpaceRegion(n, "empty", np.zeros((0, 4, 3)), 0.0, extrusion=extrusion)
    hs, vol = _hull_halfspaces(verts)
    tets = _tets(verts)
    kept, complete = _certify(family, n, tets, f, depth, margin)
    pieces = np.stack(kept) if kept else np.zeros((0, 4, 3))
    cvol = float(sum(_volume(t) for t in kept))
    if complete:
        return SpaceRegion(n, "certified", pieces, cvol, hs, verts, extrusion=extrusion)
    return SpaceRegion(n, "partial", pieces, cvol, outer_bound=OuterBound(hs, verts, vol),
                       extrusion=extrusion)


def space_regions(
    family: Family,
    normals: ArrayLike | None,
    bounds: ArrayLike | None = None,
    wrench_samples_count: int | None = None,
    depth: int = DEFAULT_DEPTH,
) -> SpaceResult:
    """Eq. 41 for every contact of ``family``: where a surface with ``normals`` would be in ``W_n``.

    Parameters
    ----------
    family : Family
        Its example must be a 3-D :class:`~exgrasp.grasp.Grasp`.
    normals : array_like, shape (F, 3), or None
        Expected outward surface normals (normalised here), the same for every
        contact; the region is the intersection over them. None: each contact's
        own example normal (contact n's region is where a surface with the
        normal the example has at contact n would be in ``W_n``).
    bounds : array_like, shape (2, 3), optional
        ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` in the example's frame;
        default :func:`default_bounds`.
    wrench_samples_count : int, optional
        ``J`` (default: the friction pyramid's edges).
    depth : int
        Splits of an uncertified tetrahedron before it is dropped.
    """
    t0 = time.perf_counter()
    ex = family.example
    if not isinstance(ex, Grasp):
        raise InputError("space: needs a 3-D grasp example (contacts with 3-D normals)")
    per_contact = normals is None
    f = (ex.normals if per_contact else np.asarray(normals, dtype=np.float64)).reshape(-1, 3)
    if not len(f) or not np.all(np.isfinite(f)) or np.any(np.linalg.norm(f, axis=1) == 0):
        raise ArgumentError("normals", f"expected nonzero finite nx,ny,nz, got {f.tolist()!r}",
                            option="--normal")
    f = f / np.linalg.norm(f, axis=1, keepdims=True)
    box = default_bounds(ex) if bounds is None else np.asarray(bounds, dtype=np.float64)
    if box.shape != (2, 3) or not np.all(np.isfinite(box)) or np.any(box[1] <= box[0]):
        raise ArgumentError("bounds", "expected xmin,ymin,zmin,xmax,ymax,zmax with min < max, got "
                            f"{np.asarray(bounds).tolist()!r}")
    if isinstance(depth, bool) or not isinstance(depth, (int, np.integer)) or depth < 0:
        raise ArgumentError("depth", f"expected an integer >= 0, got {depth!r}")
    scale = float(np.linalg.norm(box[1] - box[0]))
    margin = TOL.membership * family.hull.scale
    bounds_h = family.acceptance + 2.0 * margin
    box_hs = _box(box)
    regions = []
    with single_threaded_blas():
        for n in range(family.n_contacts):
            model = ex.models[n]
            fn = f[n:n + 1] if per_contact else f
            extrusion = -fn[0] if model.type == "frictionless" and len(fn) == 1 else None
            try:
                regions.append(_region(family, n, fn, box_hs, bounds_h, scale,
                                       wrench_samples(model, wrench_samples_count), int(depth),
                                       margin, extrusion))
            except _Failed as exc:
                regions.append(SpaceRegion(n, "failed", np.zeros((0, 4, 3)), 0.0,
                                           extrusion=extrusion, reason=str(exc)))
                warnings.warn(f"space: contact {n}: the region could not be computed ({exc}); "
                              "reported as failed, not as empty", ExgraspWarning, stacklevel=2)
    partial = [r.index for r in regions if r.status == "partial"]
    if partial:
        warnings.warn(f"space: contact(s) {partial}: the eq. 41 polyhedron is not certified; "
                      "the region is the certified pieces, the polyhedron is kept as "
                      "outer_bound and never sampled", ExgraspWarning, stacklevel=2)
    return SpaceResult(family, f, box, tuple(regions),
                       int(len(wrench_samples(ex.models[0], wrench_samples_count))),
                       {"space": time.perf_counter() - t0},
                       tuple(f[n:n + 1] for n in range(len(f))) if per_contact else None)


def space_to_dict(result: SpaceResult, example_source: str = "", task_source: str = "") -> dict:
    """The ``exgrasp.space/2`` JSON form (only certified geometry is a region)."""
    from ..formats.grasp import grasp_to_dict

    fam = result.family
    frictionless = any(m.type == "frictionless" for m in fam.example.models)
    note = ("frictionless contacts: each region is an infinite extrusion along the expected "
            "normal, clipped to bounds" if frictionless and all(
                len(result.normals_of(n)) == 1 for n in range(len(result.regions))) else None)
    contacts = [r.to_dict() for r in result.regions]
    for n, c in enumerate(contacts):
        c["normals"] = result.normals_of(n).tolist()
    return {
        "format": SPACE_FORMAT,
        "example": grasp_to_dict(fam.example),
        "example_source": example_source,
        "task": fam.task.to_dict(),
        "task_source": task_source,
        "goal": fam.goal,
        "beta": fam.beta,
        "guaranteed_quality": float(fam.guaranteed_quality),
        # the normals shared by every contact; with each contact's own example normal,
        # "example" (contacts[n].normals holds the ones each region was computed for)
        "normals": result.normals.tolist() if result.contact_normals is None else "example",
        "bounds": result.bounds.tolist(),
        "wrench_samples": result.wrench_samples,
        "example_quality": float(fam.example_quality),
        "construction": "eq. 41 clipped to bounds, certified by tetrahedra: the region is "
                        "'pieces' (all of the polyhedron when status is 'certified'); "
                        "'outer_bound' is not certified and never sampled",
        "note": note,
        "timings": {**{k: float(v) for k, v in fam.timings.items()},
                    **{k: float(v) for k, v in result.timings.items()}},
        "contacts": contacts,
    }

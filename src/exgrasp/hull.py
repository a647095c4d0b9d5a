"""Convex hulls of wrench sets as half-spaces, and incidence sets (eqs. 4-5, 22).

Sign convention: a hull is ``{w : n_h . w <= d_h for all h}`` with ``n_h`` unit
outward normals (rows of ``normals``) and ``d_h`` the offsets. Hulls here always
contain the zero wrench (Lemma 1), so ``d_h >= 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError, cKDTree

from .errors import DegenerateExampleError
from .tol import TOL


def wrench_scale(points: ArrayLike) -> float:
    """The length scale of a wrench set: its largest row norm (1 if all are zero)."""
    p = np.asarray(points, dtype=np.float64)
    s = float(np.linalg.norm(p, axis=-1).max()) if len(p) else 0.0
    return s if s > 0 else 1.0


def missing_directions(points: ArrayLike, rel_tol: float = TOL.rank) -> NDArray[np.float64]:
    """Unit directions of wrench space orthogonal to every row of ``points``.

    Returns
    -------
    ndarray, shape (k, D)
        An orthonormal basis of the directions the set does not span (k = 0 when
        it spans).
    """
    p = np.asarray(points, dtype=np.float64)
    dim = p.shape[1]
    _, sv, vt = np.linalg.svd(p, full_matrices=True)
    sv = np.concatenate([sv, np.zeros(dim - len(sv))])
    rank = int(np.sum(sv > rel_tol * (sv[0] if len(sv) and sv[0] > 0 else 1.0)))
    return vt[rank:]


def _merge_facets(equations: NDArray[np.float64], tol: float) -> NDArray[np.int64]:
    """Labels grouping facets whose (normal, offset) agree within ``tol``."""
    tree = cKDTree(equations)
    pairs = tree.query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return np.arange(len(equations))
    from scipy.sparse import coo_matrix

    m = len(equations)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    return labels


def hull_halfspaces(
    points: ArrayLike, *, include_origin: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Facets of the convex hull of ``points`` (and the origin) as half-spaces.

    Qhull triangulates non-simplicial facets; the pieces of one facet are merged
    (``TOL.facet_merge``), and every offset is recomputed as the exact support
    ``d_h = max_i n_h . p_i`` of the merged unit normal, so each half-space
    contains every point.

    Parameters
    ----------
    points : array_like, shape (M, D)

    Returns
    -------
    normals : ndarray, shape (H, D)
        Unit outward normals.
    offsets : ndarray, shape (H,)
        ``d_h >= 0`` when the origin is included.

    Raises
    ------
    DegenerateExampleError
        When the points do not span R^D (the message names the missing
        directions) or Qhull fails.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    dim = p.shape[1]
    if include_origin:
        p = np.vstack([p, np.zeros((1, dim))])
    missing = missing_directions(p)
    if len(missing):
        raise DegenerateExampleError(describe_missing(missing))
    scale = wrench_scale(p)
    # Qt is implied; "Qbb" must not be used: it rescales a coordinate and the
    # returned equations no longer describe the input points.
    options = "Qx" if dim > 4 else ""
    try:
        hull = ConvexHull(p / scale, qhull_options=options)
    except QhullError as exc:  # pragma: no cover - depends on Qhull's precision limits
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "Qhull failed"
        raise DegenerateExampleError(
            f"Qhull could not build the {dim}-D hull of the example wrenches: {first}"
        ) from None
    eq = hull.equations  # n . x + b <= 0 on the scaled points
    support = (p / scale) @ eq[:, :dim].T
    drift = float(np.abs(support.max(axis=0) + eq[:, dim]).max())
    if drift > TOL.incidence:
        raise DegenerateExampleError(
            f"Qhull returned facets that do not support the example's {dim}-D wrench set "
            f"(offset error {drift:.2g}); the example is too degenerate to build a hull exactly"
        )
    labels = _merge_facets(eq, TOL.facet_merge)
    n_groups = labels.max() + 1
    summed = np.zeros((n_groups, dim))
    np.add.at(summed, labels, eq[:, :dim])
    normals = summed / np.linalg.norm(summed, axis=1, keepdims=True)
    offsets = (p @ normals.T).max(axis=0)
    if include_origin:
        offsets[offsets <= TOL.zero_offset * scale] = 0.0  # rho_zero is exactly zero
    return normals, offsets


def describe_missing(missing: NDArray[np.float64]) -> str:
    """A one-line message naming the directions a wrench set does not span."""
    dim = missing.shape[1]
    names = {6: ("fx", "fy", "fz", "tx", "ty", "tz"), 3: ("fx", "fy", "tau"), 2: ("fx", "fy")}
    labels = names.get(dim, tuple(f"w{i}" for i in range(dim)))
    parts = []
    for v in missing:
        v = v / v[np.argmax(np.abs(v))]
        terms = [f"{c:+.3g}*{lab}" for c, lab in zip(v, labels, strict=True) if abs(c) > 1e-6]
        parts.append(" ".join(terms))
    return (
        f"the example's wrenches do not span R^{dim}: missing direction(s) "
        + "; ".join(f"[{t}]" for t in parts)
        + " (add contacts or friction that can push or twist that way)"
    )


def incidence(
    points: ArrayLike, normals: ArrayLike, offsets: ArrayLike, scale: float
) -> list[NDArray[np.int64]]:
    """``rho`` for each point: the facets it lies on (eq. 5).

    A point lies on facet h when ``n_h . p >= d_h - TOL.incidence * scale``.
    Counting a facet too many only adds a constraint to ``W_n``, which can only
    shrink regions, so the tolerance errs on the generous side.

    Returns
    -------
    list of ndarray of int, one per point
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    d = np.asarray(offsets, dtype=np.float64)
    out: list[NDArray[np.int64]] = []
    chunk = max(1, int(4_000_000 // max(1, len(d))))
    for start in range(0, len(p), chunk):
        gap = p[start : start + chunk] @ n.T - d[None, :]
        for row in gap:
            out.append(np.flatnonzero(row >= -TOL.incidence * scale).astype(np.int64))
    return out


@dataclass(frozen=True, eq=False)
class Hull:
    """``CH_orig``: the hull of an example's extremes and the zero wrench.

    Attributes
    ----------
    points : ndarray, shape (M, D)
        The example's wrench extremes (without the zero wrench).
    normals : ndarray, shape (H, D)
    offsets : ndarray, shape (H,)
    scale : float
        Largest extreme norm; every tolerance is relative to it.
    """

    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    scale: float

    @classmethod
    def of(cls, points: ArrayLike) -> Hull:
        p = np.array(points, dtype=np.float64)
        normals, offsets = hull_halfspaces(p)
        for a in (p, normals, offsets):
            a.flags.writeable = False
        return cls(p, normals, offsets, wrench_scale(p))

    @property
    def n_facets(self) -> int:
        return len(self.offsets)

    @property
    def dim(self) -> int:
        return self.points.shape[1]

    @property
    def zero_facets(self) -> NDArray[np.int64]:
        """``rho_zero`` (eq. 22): facets through the origin."""
        return np.flatnonzero(self.offsets <= TOL.zero_offset * self.scale)

    @property
    def force_closure(self) -> bool:
        """Proposition 1: the origin is interior to the hull of the extremes."""
        return len(self.zero_facets) == 0

    def incidence(self) -> list[NDArray[np.int64]]:
        """``rho`` for each extreme (row of ``points``)."""
        return incidence(self.points, self.normals, self.offsets, self.scale)

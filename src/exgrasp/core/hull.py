"""Convex hulls of wrench sets as half-spaces, and incidence sets (eqs. 4-5, 22).

Sign convention: a hull is ``{w : n_h . w <= d_h for all h}`` with ``n_h`` unit
outward normals (rows of ``normals``) and ``d_h`` the offsets. Hulls here always
contain the zero wrench (Lemma 1), so ``d_h >= 0``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError, cKDTree

try:  # scipy's Qhull wrapper under ConvexHull (private: see _qhull_triangulation)
    from scipy.spatial import _qhull as scipy_qhull
except ImportError:  # pragma: no cover - a scipy without it: ConvexHull is used
    scipy_qhull = None

from ..errors import DegenerateExampleError, ExgraspWarning
from ..tol import TOL
from .hull_kernel import hull_compiled, incidence_runs, merge_groups, surely_spans, vertex_checks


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
    # with at least D rows the thin vt is already (D, D): no (M, M) U to compute
    _, sv, vt = np.linalg.svd(p, full_matrices=len(p) < dim)
    sv = np.concatenate([sv, np.zeros(dim - len(sv))])
    rank = int(np.sum(sv > rel_tol * (sv[0] if len(sv) and sv[0] > 0 else 1.0)))
    return vt[rank:]


def span_basis(
    points: ArrayLike, rel_tol: float = TOL.rank
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Orthonormal bases of the span of the rows of ``points`` and of its complement.

    The split is the one of :func:`missing_directions` (singular values below
    ``rel_tol`` times the largest count as zero).

    Returns
    -------
    span : ndarray, shape (r, D)
        Rows spanning the set (r = 0 when every point is zero).
    missing : ndarray, shape (D - r, D)
        The directions it does not span.
    """
    p = np.asarray(points, dtype=np.float64)
    dim = p.shape[1]
    if len(p) == 0:
        return np.zeros((0, dim)), np.eye(dim)
    _, sv, vt = np.linalg.svd(p, full_matrices=True)
    rank = int(np.sum(sv > rel_tol * sv[0])) if sv[0] > 0 else 0
    return vt[:rank], vt[rank:]


def component_labels(pairs: NDArray[np.int64], m: int) -> NDArray[np.int64]:
    """Connected components of the graph on nodes ``0 .. m - 1`` with edges ``pairs`` (E, 2).

    Labels are numbered by each component's smallest node, ascending (the
    numbering of :func:`scipy.sparse.csgraph.connected_components`), shape (m,).
    Plain numpy (min-label propagation with pointer jumping): the graphs here
    are a few thousand nodes in components of a few, where building a sparse
    matrix costs more than the search.
    """
    return _components(pairs, m)[0]


def _components(pairs: NDArray[np.int64], m: int) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """:func:`component_labels` and the mask of each component's smallest node, shape (m,).

    Every node's label ``lab[i]`` is a node of its component with ``lab[i] <= i``
    and only ever decreases; once both ends of every edge agree, each component
    has one label, which is then its smallest node ``s`` (``lab[s] <= s`` and
    ``lab[s]`` is in the component).
    """
    lab = np.arange(m)
    if len(pairs):
        f, g = pairs[:, 0], pairs[:, 1]
        while True:
            lf, lg = lab.take(f), lab.take(g)
            if (lf == lg).all():
                break
            low = np.minimum(lf, lg)  # some edge disagrees: some label goes down
            np.minimum.at(lab, f, low)
            np.minimum.at(lab, g, low)
            lab = lab.take(lab)  # pointer jumping: stays in the component and only goes down
    root = lab == np.arange(m)  # a component's smallest node is its own label
    return (np.cumsum(root) - 1).take(lab), root


def _merge_facets(equations: NDArray[np.float64], tol: float,
                  neighbors: NDArray[np.integer] | None = None) -> NDArray[np.int64]:
    """Labels grouping facets whose (normal, offset) agree within ``tol``.

    With ``neighbors`` (Qhull's, (F, D): the facets across each ridge), only
    neighbouring facets are compared: the simplices Qhull cut one facet into
    form a connected set, so this finds the same groups in O(F D) instead of
    a k-d tree over all facets. Merging fewer pairs could only leave more
    facets, each certified as usual.
    """
    if neighbors is not None:
        return _facet_groups(equations, tol, neighbors)[0]
    tree = cKDTree(equations)
    return component_labels(tree.query_pairs(tol, output_type="ndarray"), len(equations))


def _facet_groups(
    equations: NDArray[np.float64], tol: float, neighbors: NDArray[np.integer]
) -> tuple[NDArray[np.int64], NDArray[np.bool_], NDArray[np.bool_]]:
    """:func:`_merge_facets` over Qhull's ridges: labels (F,), each group's first facet
    (F,) and the facets merged with another (F,) (masks)."""
    nb = np.asarray(neighbors, dtype=np.int64)  # int64: gathers with intc indices cost 3x
    nf = len(equations)
    off = np.ascontiguousarray(equations[:, -1])
    # the offsets' squared difference is one term of the sum below (all terms >= 0, and
    # rounding is monotone): pairs it rules out could not pass, so only the rest are summed;
    # each ridge once (the facet with the smaller index first). Gathers by ``take``: at these
    # sizes a fifth of the cost of fancy indexing for rows.
    dd = off.take(nb)
    dd -= off[:, None]
    dd *= dd
    flat = np.flatnonzero(dd <= tol * tol)
    f, g = flat // nb.shape[1], nb.reshape(-1).take(flat)
    once = g > f
    f, g = f[once], g[once]
    diff = equations.take(f, axis=0) - equations.take(g, axis=0)
    close = np.einsum("ij,ij->i", diff, diff) <= tol * tol
    f, g = f[close], g[close]
    labels, first = _components(np.stack([f, g], axis=1), nf)
    merged = np.zeros(nf, dtype=bool)
    merged[f] = True
    merged[g] = True
    return labels, first, merged


def _group_sums(rows: NDArray[np.float64], labels: NDArray[np.int64],
                first: NDArray[np.bool_], merged: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Sums of ``rows`` (F, D) by ``labels`` (F,), numbered by each group's first row, (G, D).

    ``first``: each group's first row; ``merged``: the rows of groups of more than one.
    ``np.add.reduceat`` over the rows sorted by label (stable), made only for the groups
    of more than one row; a group of one is its row. The same numbers as the reduceat
    over all rows (each group's sum is its own reduction), at half the cost when most
    groups are single facets.
    """
    out = np.compress(first, rows, axis=0)
    shared = np.flatnonzero(merged)
    if len(shared):
        order = shared[np.argsort(labels[shared], kind="stable")]
        lab = labels[order]
        new = np.empty(len(lab), dtype=bool)  # where a group begins
        new[0] = True
        np.not_equal(lab[1:], lab[:-1], out=new[1:])
        starts = np.flatnonzero(new)
        out[lab[starts]] = np.add.reduceat(rows.take(order, axis=0), starts, axis=0)
    return out


MAX_HULL_POINTS: dict[int, int] = {5: 1000, 6: 1000}
"""Most wrench extremes a hull is built from, by dimension (others: 100000).

In 6-D the facet count grows roughly like ``M^2`` to ``M^3``: 600 extremes of
random hard contacts give about 200,000 facets (9 s), 1600 give 850,000 (90 s,
several GB); beyond the limit the example is refused with the limit stated."""


_BLOCK = 2**22
"""Entries of the largest temporary array (32 MiB of float64) in the support computations."""


def support(points: ArrayLike, normals: ArrayLike) -> NDArray[np.float64]:
    """``max_i n_h . p_i`` for each row ``n_h`` of ``normals``, shape (H,), in bounded memory.

    Parameters
    ----------
    points : array_like, shape (M, D)
    normals : array_like, shape (H, D)
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    out = np.empty(len(n))
    step = max(1, _BLOCK // max(1, len(p)))
    for a in range(0, len(n), step):
        out[a : a + step] = (p @ n[a : a + step].T).max(axis=0)
    return out


def _qhull_options(dim: int, joggle: bool) -> str:
    # Qt is implied; "Qbb" must not be used: it rescales a coordinate and the
    # returned equations no longer describe the input points.
    if joggle:
        return "QJ"
    return "Qx" if dim > 4 else ""


_FAST_OPTIONS = "Q0"
"""Tried first in more than 4-D: no pre-merging (icrcpp's ``Q0 Qt``), 2.3 times faster than
``Qx`` on the octahedron's 49 wrenches (3.9 ms vs 8.9 ms). Its result passes the same checks
as every other (supporting facets, vertices on their facets) or is discarded for ``Qx``."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    first = text.splitlines()[0].strip() if text else type(exc).__name__
    return first if len(first) <= 160 else first[:157] + "..."


class QhullTriangulation(NamedTuple):
    """Qhull's triangulated hull: the three arrays the certification reads of it.

    Attributes
    ----------
    simplices : ndarray of int, shape (F, D)
        Vertex indices (rows of the points) of each simplicial facet.
    neighbors : ndarray of int, shape (F, D)
        The facet across the ridge opposite each vertex.
    equations : ndarray, shape (F, D + 1)
        ``[n_f, b_f]`` with ``n_f . x + b_f = 0`` on the facet, ``n_f`` unit, outward.
    """

    simplices: NDArray[np.intc]
    neighbors: NDArray[np.intc]
    equations: NDArray[np.float64]


def _qhull_triangulation(points: NDArray[np.float64], options: str) -> QhullTriangulation:
    """Qhull's triangulated hull of ``points`` (M, D) with ``options`` (``Qt`` added).

    The Qhull run of ``ConvexHull(points, qhull_options=options)``, the same call with the
    same options, without the volume and area that ConvexHull always computes and nothing
    here reads (0.4 ms of its 3.8 ms on the octahedron's 50 points in 6-D). The wrapper
    it calls, ``scipy.spatial._qhull._Qhull``, is private to scipy (its first four
    arguments and the first three arrays of ``get_simplex_facet_array`` are the same in
    every release from before 1.0 to 1.17): when it is missing, or takes or returns
    anything other than what is expected (AttributeError, TypeError, arrays of other
    shapes), ConvexHull itself is used, with the same facets. Qhull's own errors
    (:class:`QhullError`, ValueError) propagate either way.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    low = getattr(scipy_qhull, "_Qhull", None)
    if low is not None:
        try:
            qhull = low(b"i", p, options.encode("ascii"), required_options=b"Qt")
        except (AttributeError, TypeError):
            qhull = None
        if qhull is not None:
            try:
                qhull.triangulate()
                arrays = qhull.get_simplex_facet_array()
                simplices, neighbors, equations = (np.asarray(a) for a in arrays[:3])
            except (AttributeError, TypeError, ValueError, IndexError):
                simplices = None
            finally:
                qhull.close()
            dim = p.shape[1]
            if (simplices is not None and simplices.ndim == 2 and simplices.shape[1] == dim
                    and neighbors.shape == simplices.shape
                    and equations.shape == (len(simplices), dim + 1)):
                return QhullTriangulation(simplices, neighbors, equations)
    hull = ConvexHull(p, qhull_options=options)
    return QhullTriangulation(hull.simplices, hull.neighbors, hull.equations)


def _drift(hull: QhullTriangulation, p: NDArray[np.float64]) -> float:
    """How far Qhull's own facets miss the points: ``max_f |max_i n_f . p_i + b_f|``."""
    dim = p.shape[1]
    return float(np.abs(support(p, hull.equations[:, :dim]) + hull.equations[:, dim]).max())


def _certified_facets(
    hull: QhullTriangulation, p: NDArray[np.float64], scale: float, origin: int | None,
    check_drift: bool = True, finish: tuple[float, float, float] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None,
           tuple | None] | str:
    """Merged facets of a Qhull result, checked against the points; a reason string if not.

    ``p`` are the exact (unscaled, unjoggled) points, Qhull was given ``p / scale``
    (or a joggle of it). Returns the unit normals, the offsets (unscaled, the
    exact support ``max_i n_h . p_i``; 0 on a facet with the origin as a
    vertex), the product ``p @ normals.T`` (M, H) they were taken from
    (None when it would be too large to keep) and None, or, with ``finish``
    ``(0.5 * TOL.incidence, zero, threshold)`` on the compiled path, the
    offsets at or below ``zero`` set to 0 too and the incidence sets of the
    points other than ``origin`` (``(cols, bounds)``, see
    :func:`~exgrasp.core.hull_kernel.vertex_checks`).

    With ``check_drift`` (exact, unjoggled input), Qhull's own facets must
    first support the points within ``TOL.incidence`` (:func:`_drift`). That
    check is first bounded from the merged facets: for a Qhull facet ``f``
    (``n_f . w + b_f = 0``) merged into unit normal ``n_g`` with support
    ``d_g``, ``|max_i n_f . p_i + b_f| <= |d_g + b_f| + |n_f - n_g| max_i |p_i|``
    (Cauchy-Schwarz). When that bound is within half the tolerance (far
    beyond rounding) the exact check would pass too; otherwise the exact
    check is made. Either way the decision is the exact check's.

    The guarantee needs, for every direction, an extreme whose incidence set
    generates a cone containing it (appendix A of the paper). Qhull's facets
    form a closed convex surface, so its combinatorial incidences (which
    facet has which vertex) give such cones; we therefore require that every
    combinatorial vertex of every (merged) facet lies within half of
    ``TOL.incidence`` (relative to ``scale``) of it, so that the geometric
    incidence of :func:`incidence` contains the combinatorial one.
    """
    dim = p.shape[1]
    eq = np.asarray(hull.equations, dtype=np.float64)
    simplices = np.asarray(hull.simplices)
    groups = merge_groups(eq, hull.neighbors, TOL.facet_merge) if hull_compiled() else None
    compiled = groups is not None
    if compiled:  # the same groups, the same sums (hull_kernel's docstring)
        labels, summed = groups
    else:
        labels, first, merged = _facet_groups(eq, TOL.facet_merge, hull.neighbors)
        summed = _group_sums(eq[:, :dim], labels, first, merged)  # (groups, D), labels 0, 1, ...
    normals = summed / np.sqrt(np.einsum("gd,gd->g", summed, summed))[:, None]
    prod = None
    if len(p) * len(normals) <= _BLOCK:
        # one product gives the offsets (its column maxima), every vertex's gap and,
        # kept, the incidence sets
        prod = p @ normals.T  # (M, groups)
        offsets = prod.max(axis=0)
        if compiled:
            least, bound_max, at_origin, sets = vertex_checks(
                prod, offsets, labels, simplices, eq, normals, p, scale, origin, check_drift,
                finish)
            if check_drift and not bound_max <= 0.5 * TOL.incidence:  # a NaN fails too
                drift = _drift(hull, p / scale)
                if not drift <= TOL.incidence:
                    return f"Qhull's facets miss the points by {drift:.2g} (relative)"
            worst = -least / scale
            if not worst <= 0.5 * TOL.incidence:  # a NaN fails too
                return _inside_reason(worst)
            if sets is None:  # else vertex_checks has done it
                offsets[at_origin] = 0.0
            return normals, offsets, prod, sets
        facet_offsets = offsets.take(labels)
        at = np.multiply(simplices, prod.shape[1], dtype=np.int64)  # flat (vertex, facet)
        at += labels[:, None]
        gap = prod.reshape(-1).take(at)
        gap -= facet_offsets[:, None]
    else:
        offsets = support(p, normals)
        facet_offsets = offsets.take(labels)
        gap = np.empty(simplices.shape)
        step = max(1, _BLOCK // (dim * dim))
        for a in range(0, len(simplices), step):
            f = slice(a, a + step)
            gap[f] = (np.einsum("fkd,fd->fk", p[simplices[f]], normals[labels[f]])
                      - facet_offsets[f][:, None])
    if check_drift:
        radius = float(np.sqrt(np.einsum("md,md->m", p, p).max())) / scale if len(p) else 0.0
        raw = normals.take(labels, axis=0)
        np.subtract(eq[:, :dim], raw, out=raw)
        bound = (np.abs(facet_offsets / scale + eq[:, dim])
                 + np.sqrt(np.einsum("fd,fd->f", raw, raw)) * radius)
        if not bound.max() <= 0.5 * TOL.incidence:  # a NaN fails too
            drift = _drift(hull, p / scale)
            if not drift <= TOL.incidence:
                return f"Qhull's facets miss the points by {drift:.2g} (relative)"
    worst = float(-gap.min()) / scale if gap.size else 0.0
    # half the incidence tolerance: rounding in incidence() must not undo the check
    if not worst <= 0.5 * TOL.incidence:  # a NaN fails too
        return _inside_reason(worst)
    if origin is not None:
        offsets[labels[np.flatnonzero(simplices.reshape(-1) == origin) // dim]] = 0.0
    return normals, offsets, prod, None


def _inside_reason(worst: float) -> str:
    # half the incidence tolerance: rounding in incidence() must not undo the check
    return (f"a facet vertex lies {worst:.2g} (relative) inside its facet, over half the "
            f"incidence tolerance {TOL.incidence:g}")


def hull_halfspaces(
    points: ArrayLike, *, include_origin: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Facets of the convex hull of ``points`` (and the origin) as half-spaces.

    See :func:`hull_facets` (which also gives the product the offsets were
    taken from).
    """
    normals, offsets, _ = hull_facets(points, include_origin=include_origin)
    return normals, offsets


def hull_facets(
    points: ArrayLike, *, include_origin: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """Facets of the convex hull of ``points`` (and the origin) as half-spaces.

    Qhull triangulates non-simplicial facets; the pieces of one facet are merged
    (``TOL.facet_merge``), and every offset is recomputed as the exact support
    ``d_h = max_i n_h . p_i`` of the merged unit normal, so each half-space
    contains every point.

    Robustness: when Qhull fails on the exact input (precision errors on nearly
    degenerate sets), it is run again with joggle (``QJ``), which perturbs the
    points by a tiny random amount. Either result is used only after it is
    certified against the unperturbed points: every vertex of every facet must
    lie within ``TOL.incidence`` of it (so the incidence sets the guarantee
    rests on are complete, see Proposition 2's proof). A joggled hull that
    passes keeps the guarantee and is used with an :class:`ExgraspWarning`;
    otherwise the example is refused with both reasons.

    Parameters
    ----------
    points : array_like, shape (M, D)

    Returns
    -------
    normals : ndarray, shape (H, D)
        Unit outward normals.
    offsets : ndarray, shape (H,)
        ``d_h >= 0`` when the origin is included.
    products : ndarray, shape (M, H), or None
        ``n_h . p_i`` for every point (rows of ``points``; the origin's row
        left out), the offsets' source; None for hulls too large to keep it
        (more than ``2**22`` entries).

    Raises
    ------
    DegenerateExampleError
        When the points are not finite, do not span R^D (the message names the
        missing directions), are more than :data:`MAX_HULL_POINTS`, or no
        certified hull can be built.
    """
    normals, offsets, prod, _, _ = _scaled_hull_facets(points, include_origin)
    return normals, offsets, prod


def _scaled_hull_facets(
    points: ArrayLike, include_origin: bool, want_sets: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None, float,
           tuple | None]:
    """:func:`hull_facets`, the points' :func:`wrench_scale` and, with ``want_sets`` on the
    compiled path, the incidence sets of :func:`incidence` as ``(cols, bounds)`` (else
    None), made in the certification's pass."""
    p = np.ascontiguousarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] == 0 or p.shape[1] < 1:
        raise DegenerateExampleError(f"expected a non-empty (M, D) array of wrenches, got shape {p.shape}")
    dim = p.shape[1]
    if not np.isfinite(p).all():
        raise DegenerateExampleError(
            "the example's wrenches are not finite (NaN or overflow: coordinates, torque_scale "
            "or friction too large?)"
        )
    limit = MAX_HULL_POINTS.get(dim, 100_000)
    if len(p) > limit:
        raise DegenerateExampleError(
            f"the example has {len(p)} wrench extremes; the {dim}-D hull is limited to {limit} "
            "(its facet count grows like a power of the number of extremes): use fewer contacts "
            "or fewer friction pyramid edges"
        )
    origin = None
    if include_origin:
        origin = len(p)
        p = np.concatenate([p, np.zeros((1, dim))])
    scale = wrench_scale(p)
    ps = p / scale
    if not (hull_compiled() and surely_spans(ps, TOL.rank)):  # the SVD unless it surely passes
        sv = np.linalg.svd(p, compute_uv=False)  # the rank test of missing_directions, without
        if not (len(sv) == dim and sv[-1] > TOL.rank * sv[0]):  # vectors unless it may fail
            missing = missing_directions(p)
            if len(missing):
                raise DegenerateExampleError(describe_missing(missing, p))
    reasons = []
    fast_reasons = []
    attempts = ([(False, _FAST_OPTIONS)] if dim > 4 else []) + [
        (False, _qhull_options(dim, False)), (True, _qhull_options(dim, True))]
    for k, (joggle, options) in enumerate(attempts):
        # a failed fast attempt is only a detour: its reason is not reported
        why = fast_reasons if options == _FAST_OPTIONS and k == 0 else reasons
        try:
            hull = _qhull_triangulation(ps, options)
        except (QhullError, ValueError) as exc:
            why.append(f"Qhull failed: {_first_line(exc)}")
            continue
        finish = None
        if want_sets:
            finish = (0.5 * TOL.incidence, TOL.zero_offset * scale if include_origin else -np.inf,
                      -TOL.incidence * scale)
        result = _certified_facets(hull, p, scale, origin, check_drift=not joggle, finish=finish)
        if isinstance(result, str):
            why.append(result)
            continue
        normals, offsets, prod, sets = result
        if joggle:
            warnings.warn(
                f"the exact {dim}-D hull of the example wrenches failed ({reasons[0]}); used "
                "Qhull with joggle (QJ), whose facets were certified against the exact wrenches",
                ExgraspWarning, stacklevel=3,
            )
        if include_origin:
            if sets is None:  # else done in the certification's pass
                offsets[offsets <= TOL.zero_offset * scale] = 0.0  # rho_zero is exactly zero
            prod = None if prod is None else prod[:origin]
        return normals, offsets, prod, scale, sets
    raise DegenerateExampleError(
        f"no certified {dim}-D hull of the example wrenches: exact Qhull: {reasons[0]}; "
        f"with joggle (QJ): {reasons[-1]}. A joggled hull is used only when its facets pass "
        "through the exact wrenches (else the guarantee would not hold): the example is too "
        "degenerate (nearly coincident wrench extremes: contacts almost on top of each other, or "
        "a friction so small that the pyramid's edges almost coincide; use a frictionless model)"
    )


def describe_missing(missing: NDArray[np.float64], points: ArrayLike | None = None) -> str:
    """A one-line message naming the directions a wrench set does not span.

    With ``points`` (the wrenches, shape (M, 6)), a hint is added when forces
    and torques differ in size by more than 1e6 (lengths in mm with the
    default ``torque_scale``, say), which makes the smaller ones look missing.
    """
    dim = missing.shape[1]
    names = {6: ("fx", "fy", "fz", "tx", "ty", "tz"), 3: ("fx", "fy", "tau"), 2: ("fx", "fy")}
    labels = names.get(dim, tuple(f"w{i}" for i in range(dim)))
    parts = []
    for v in missing:
        v = v / v[np.argmax(np.abs(v))]
        terms = [f"{c:+.3g}*{lab}" for c, lab in zip(v, labels, strict=True) if abs(c) > 1e-6]
        parts.append(" ".join(terms))
    hint = " (add contacts or friction that can push or twist that way)"
    if points is not None and dim == 6:
        p = np.asarray(points, dtype=np.float64)
        force = float(np.linalg.norm(p[:, :3], axis=1).max())
        torque = float(np.linalg.norm(p[:, 3:], axis=1).max())
        # torques below 1e-14 of the forces are rounding (contacts pushing through the
        # centre of mass), not a choice of units
        if force > 0 and torque > TOL.torque_rounding * force and not 1e-6 <= torque / force <= 1e6:
            hint = (f" (torques are {torque / force:.2g} times the forces: set torque_scale to a "
                    "length of the object's size so that both count)")
    return (
        f"the example's wrenches do not span R^{dim}: missing direction(s) "
        + "; ".join(f"[{t}]" for t in parts)
        + hint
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
        out.extend(incidence_from_products(p[start : start + chunk] @ n.T, d, scale))
    return out


def incidence_from_products(
    products: NDArray[np.float64], offsets: ArrayLike, scale: float
) -> list[NDArray[np.int64]]:
    """:func:`incidence` from the products ``n_h . p_i``, shape (M, H) (may be overwritten).

    Read-only index arrays (views of one array), one per row.
    """
    d = np.asarray(offsets, dtype=np.float64)
    h = len(d)
    if hull_compiled() and products.ndim == 2 and products.shape[1] == h:
        # one pass, the same subtraction and test (products left as they are)
        cols, b = incidence_runs(products, d, -TOL.incidence * scale)
        cols.flags.writeable = False
        return [cols[i:j] for i, j in zip(b[:-1], b[1:], strict=True)]
    gap = products
    gap -= d[None, :]  # in place: a fresh (M, H) temporary costs more than the product
    # flat indices, row-major: by point, facets ascending (a 1-D nonzero is ~5x faster)
    flat = np.flatnonzero(gap >= -TOL.incidence * scale).astype(np.int64, copy=False)
    starts = np.arange(len(gap) + 1, dtype=np.int64) * h  # where each point's row begins
    bounds = np.searchsorted(flat, starts)
    cols = flat - np.repeat(starts[:-1], np.diff(bounds))  # the column: the flat index's rest
    cols.flags.writeable = False
    b = bounds.tolist()
    return [cols[i:j] for i, j in zip(b[:-1], b[1:], strict=True)]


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
    point_facets : tuple of ndarray of int, or None
        The incidence sets of :meth:`incidence`, computed by :meth:`of` from
        the products the offsets were taken from (None: computed when asked).
    """

    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    scale: float
    point_facets: tuple[NDArray[np.int64], ...] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, points: ArrayLike) -> Hull:
        p = np.array(points, dtype=np.float64)
        # the scale of p: the origin's norm, 0, changes no maximum
        normals, offsets, prod, scale, made = _scaled_hull_facets(p, True, want_sets=True)
        for a in (p, normals, offsets):
            a.flags.writeable = False
        if made is not None:  # incidence_from_products' sets, made in the certification
            cols, b = made
            cols.flags.writeable = False
            sets = tuple(cols[i:j] for i, j in zip(b[:-1], b[1:], strict=True))
        else:
            sets = None if prod is None else tuple(incidence_from_products(prod, offsets, scale))
        return cls(p, normals, offsets, scale, sets)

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
        """``rho`` for each extreme (row of ``points``), read-only arrays."""
        if self.point_facets is not None:
            return list(self.point_facets)
        return incidence(self.points, self.normals, self.offsets, self.scale)

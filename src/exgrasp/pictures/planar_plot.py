"""Plots of planar regions with matplotlib (the ``plot`` extra): force space and outline (fig. 5 B, C).

Everything draws onto a matplotlib ``Axes`` passed in; :func:`new_figure`
makes a figure without pyplot (no global state, no display), and
:func:`save_figure` writes it as PNG atomically.
"""

from __future__ import annotations

import io as _io
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, install_hint
from ..tol import TOL

OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7")
GREY = "#BBBBBB"


def colors_for(n: int) -> NDArray[np.float64]:
    """``n`` colour-blind-safe colours (RGB in [0, 1], (n, 3)): the renderer's palette when present."""
    try:
        from .palette import palette

        return palette(n)
    except ImportError:  # pragma: no cover - render ships with exgrasp
        hexes = [OKABE_ITO[i % len(OKABE_ITO)] for i in range(n)]
        return np.array([[int(h[i:i + 2], 16) / 255 for i in (1, 3, 5)] for h in hexes]).reshape(n, 3)


def require_matplotlib() -> None:
    """Raise :class:`InputError` with the install hint when matplotlib is missing."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError(f"plots need matplotlib: {install_hint('plot')}") from None


def new_figure(width_in: float, height_in: float, dpi: int = 110) -> Any:
    """A matplotlib ``Figure`` on the Agg canvas (headless, no pyplot)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Any, path: str | os.PathLike[str]) -> str:
    """Write ``fig`` as PNG at ``path`` atomically; returns the path."""
    from ..formats.atomic import write_atomic

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    write_atomic(path, buf.getvalue())
    return os.fspath(path)


# --------------------------------------------------------------------------- 2-D geometry


def halfplane_polygon(normals: ArrayLike, offsets: ArrayLike) -> NDArray[np.float64]:
    """Vertices (k, 2), counter-clockwise, of ``{w : n_h . w <= d_h}`` (bounded, origin inside or on)."""
    from scipy.spatial import HalfspaceIntersection

    n = np.asarray(normals, dtype=np.float64)
    d = np.asarray(offsets, dtype=np.float64)
    # an interior point: the Chebyshev centre by LP
    from scipy.optimize import linprog

    res = linprog([0, 0, -1], A_ub=np.hstack([n, np.ones((len(n), 1))]), b_ub=d,
                  bounds=[(None, None), (None, None), (0, None)], method="highs")
    if res.status != 0 or res.x[2] <= 0:
        raise InputError("the half-planes do not enclose an area")
    hs = HalfspaceIntersection(np.hstack([n, -d[:, None]]), res.x[:2])
    pts = hs.intersections
    c = pts.mean(axis=0)
    order = np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))
    return pts[order]


def _line_in_box(n: NDArray[np.float64], d: float, box: float) -> NDArray[np.float64]:
    """Two points of the line ``n . w = d`` spanning the square ``[-box, box]^2``."""
    t = np.array([-n[1], n[0]])
    p = n * d
    return np.array([p - 2 * box * t, p + 2 * box * t])


def _acceptable_wedge(
    normals: NDArray[np.float64], eps: NDArray[np.float64], box: float
) -> NDArray[np.float64]:
    """Polygon (k, 2) of ``{w : n_h . w >= eps_h for all h}`` within the disk of radius ``box``."""
    from shapely.geometry import Point, Polygon

    region = Point(0.0, 0.0).buffer(box, 128)
    for nh, e in zip(normals, eps, strict=True):
        t = np.array([-nh[1], nh[0]])
        p = nh * e
        far = 8 * box
        half = Polygon([p - far * t, p + far * t, p + far * t + far * nh, p - far * t + far * nh])
        region = region.intersection(half)
    if region.is_empty:
        return np.zeros((0, 2))
    return np.asarray(region.exterior.coords)


# --------------------------------------------------------------------------- axes helpers


def _square_axes(ax: Any, extent: float, title: str = "") -> None:
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for sp in ax.spines.values():
        sp.set_visible(False)
    if title:
        ax.set_title(title, fontsize=9)


def _label(ax: Any, xy: ArrayLike, text: str, color: Any = "black", size: int = 8) -> None:
    ax.annotate(text, xy, fontsize=size, color=color, ha="center", va="center",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})


def _circle(ax: Any, radius: float = 1.0, **kw: Any) -> None:
    t = np.linspace(0, 2 * np.pi, 361)
    ax.plot(radius * np.cos(t), radius * np.sin(t), **kw)


# --------------------------------------------------------------------------- construction (dim 2)


def draw_construction(
    ax: Any, family: Any, stage: str, colors: ArrayLike | None = None, highlight: int | None = None,
) -> None:
    """The 2-D construction of fig. 7 on ``ax`` for a family in R^2 (forces only).

    Parameters
    ----------
    stage : {"A", "B", "C"}
        A: the example wrenches; B: ``CH_orig`` and its half-space boundaries;
        C: ``CH_eps`` and the regions of acceptable wrenches (exterior
        half-spaces of ``CH_eps``, eq. 9) with the unit wrenches inside them.
    highlight : int, optional
        Only this contact's region in colour (fig. 6).
    """
    if family.hull.dim != 2:
        raise InputError(f"the construction plot needs a 2-D wrench space, got dimension {family.hull.dim}")
    w, owner, _ = family.example.extremes()
    n_c = family.n_contacts
    col = colors_for(n_c) if colors is None else np.asarray(colors)
    hull = family.hull
    box = 1.45
    note = ""
    _circle(ax, 1.0, color="#999999", lw=0.8, ls=":")
    orig = halfplane_polygon(hull.normals, hull.offsets)
    if stage in ("B", "C"):
        ax.fill(orig[:, 0], orig[:, 1], color="#DDDDDD" if stage == "B" else "#EEEEEE", zorder=1)
        ax.plot(*np.vstack([orig, orig[:1]]).T, color="#555555", lw=1.0, zorder=2)
        if stage == "B":
            for nh, dh in zip(hull.normals, hull.offsets, strict=True):
                seg = _line_in_box(nh, dh, box)
                ax.plot(seg[:, 0], seg[:, 1], color="#777777", lw=0.6, ls="--", zorder=1)
            note = "grey: CH_orig\ndashed: half-space boundaries"
    if stage == "C":
        eps = np.asarray(family.epsilon)
        inner = halfplane_polygon(hull.normals, np.maximum(eps, 1e-9))
        ax.fill(inner[:, 0], inner[:, 1], color="#9E9E9E", alpha=0.6, zorder=3)
        ax.plot(*np.vstack([inner, inner[:1]]).T, color="#333333", lw=1.0, zorder=3)
        for n in range(n_c):
            if highlight is not None and n != highlight:
                continue
            union, _ = family.constraints(n)
            wedge = _acceptable_wedge(hull.normals[union], eps[union], 1.3)
            if len(wedge):
                ax.fill(wedge[:, 0], wedge[:, 1], color=col[n], alpha=0.25, zorder=2, lw=0)
            for h in union:
                seg = _line_in_box(hull.normals[h], eps[h], box)
                ax.plot(seg[:, 0], seg[:, 1], color=col[n], lw=0.7, ls="--", zorder=2)
            # unit wrenches inside the region: an arc of the unit circle
            t = np.linspace(0, 2 * np.pi, 3601)
            u = np.stack([np.cos(t), np.sin(t)], axis=1)
            ok = np.all(u @ hull.normals[union].T >= eps[union] - TOL.arc_inside, axis=1)
            for run in _mask_runs(ok):
                ax.plot(u[run, 0], u[run, 1], color=col[n], lw=4, solid_capstyle="butt", zorder=4)
        note = "light: CH_orig, dark: CH_eps\ncoloured: exterior half-spaces"
    for m in range(len(w)):
        n = owner[m]
        c = col[n] if (highlight is None or n == highlight or stage == "A") else GREY
        ax.annotate("", xy=w[m], xytext=(0, 0), zorder=5,
                    arrowprops={"arrowstyle": "-|>", "color": c, "lw": 1.6, "shrinkA": 0, "shrinkB": 0})
        ax.plot(*w[m], "o", ms=5, mfc=c, mec="black", mew=0.6, zorder=6)
        _label(ax, 1.16 * w[m] / max(np.linalg.norm(w[m]), 1e-12), str(n), size=7)
    ax.plot(0, 0, "+", color="black", ms=6, zorder=6)
    _square_axes(ax, box)
    if note:
        ax.set_xlabel(note, fontsize=7, color="#333333")


def _mask_runs(mask: NDArray[np.bool_]) -> list[NDArray[np.int64]]:
    """Index arrays of the maximal runs of True (circular: a run may wrap from the end to 0)."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    if m.all():
        return [np.arange(len(m))]
    shift = int(np.flatnonzero(~m)[0])
    rolled = np.roll(m, -shift)
    idx = np.roll(np.arange(len(m)), -shift)
    out, cur = [], []
    for k, v in enumerate(rolled):
        if v:
            cur.append(idx[k])
        elif cur:
            out.append(np.array(cur))
            cur = []
    if cur:
        out.append(np.array(cur))
    return out


# --------------------------------------------------------------------------- force space


def draw_force_space(
    ax: Any, regions: Any, colors: ArrayLike | None = None, highlight: int | None = None,
    hulls: bool = True,
) -> None:
    """Regions in force space (fig. 5 B): the forces every member contact can push with.

    For each region, the force extremes ``(fx, fy)`` of its member candidates
    (frictionless: the unit pushing direction ``-normal``; hard: the two edges
    of the friction cone) are drawn in the region's colour; the example's
    extremes are arrows. For a 2-D family, ``CH_orig`` and ``CH_eps`` are drawn too.
    """
    fam = regions.family
    n_c = fam.n_contacts
    col = colors_for(n_c) if colors is None else np.asarray(colors)
    w, owner, _ = fam.example.extremes()
    reach = float(np.linalg.norm(w[:, :2], axis=1).max())
    _circle(ax, 1.0, color="#999999", lw=0.8, ls=":")
    if hulls and fam.hull.dim == 2:
        orig = halfplane_polygon(fam.hull.normals, fam.hull.offsets)
        ax.fill(orig[:, 0], orig[:, 1], color="#EEEEEE", zorder=1)
        ax.plot(*np.vstack([orig, orig[:1]]).T, color="#777777", lw=0.8, zorder=2)
        inner = halfplane_polygon(fam.hull.normals, np.maximum(fam.epsilon, 1e-9))
        ax.fill(inner[:, 0], inner[:, 1], color="#AAAAAA", alpha=0.6, zorder=2)
    for n in range(n_c):
        c = col[n] if highlight is None or n == highlight else GREY
        pos, nor = regions.points(n)
        if not len(pos):
            continue
        f = fam.example.candidate_wrenches(n, pos, nor)[..., :2].reshape(-1, 2)
        ax.scatter(f[:, 0], f[:, 1], s=7, color=c, lw=0, zorder=3)
    for m in range(len(w)):
        n = owner[m]
        c = col[n] if highlight is None or n == highlight else GREY
        ax.annotate("", xy=w[m, :2], xytext=(0, 0), zorder=5,
                    arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.0, "shrinkA": 0,
                                "shrinkB": 0})
        ax.plot(*w[m, :2], "o", ms=5, mfc=c, mec="black", mew=0.6, zorder=6)
    for n in range(n_c):
        f = w[owner == n, :2].mean(axis=0)
        _label(ax, 1.22 * reach * f / max(np.linalg.norm(f), 1e-12), str(n), size=7)
    ax.plot(0, 0, "+", color="black", ms=6, zorder=6)
    _square_axes(ax, 1.4 * max(reach, 1.0))
    ax.set_xlabel("fx")
    ax.set_ylabel("fy")


# --------------------------------------------------------------------------- outline


def _levels(arcs: Sequence[NDArray[np.float64]], perimeter: float) -> list[int]:
    """A drawing level per region so that overlapping regions are drawn apart."""
    def overlap(a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        for s0, l0 in a:
            for s1, l1 in b:
                for shift in (-perimeter, 0.0, perimeter):
                    if s0 < s1 + shift + l1 and s1 + shift < s0 + l0:
                        return True
        return False

    levels: list[int] = []
    for n, a in enumerate(arcs):
        lv = 0
        while any(levels[m] == lv and overlap(a, arcs[m]) for m in range(n)):
            lv += 1
        levels.append(lv)
    return levels


def draw_outline(
    ax: Any, regions: Any, colors: ArrayLike | None = None, highlight: int | None = None,
    grasp: Any = None, grasp_forces: ArrayLike | None = None, example: bool = True,
    show_regions: bool = True,
) -> None:
    """Regions on the outline (fig. 5 C): each region's arcs drawn just outside the boundary.

    Parameters
    ----------
    grasp : PlanarGrasp, optional
        A grasp drawn from the regions, shown with hollow markers and force arrows.
    grasp_forces : array_like, shape (N,), optional
        Relative contact force magnitudes of ``grasp`` (for example an
        equilibrium), scaling its arrows.
    example : bool
        Draw the example's contacts (dots) and forces (arrows).
    show_regions : bool
        Draw the regions' arcs.
    """
    out = regions.outline
    fam = regions.family
    n_c = fam.n_contacts
    col = colors_for(n_c) if colors is None else np.asarray(colors)
    v = np.vstack([out.vertices, out.vertices[:1]])
    size = out.size
    ax.fill(v[:, 0], v[:, 1], color="#E8E8E8", zorder=1)
    ax.plot(v[:, 0], v[:, 1], color="#333333", lw=1.0, zorder=2)
    levels = _levels(regions.arcs, out.perimeter)
    base = 0.025 * size
    for n in range(n_c if show_regions else 0):
        c = col[n] if highlight is None or n == highlight else GREY
        for pts, nor in regions.arc_points(n):
            off = pts + (base * (1 + 1.1 * levels[n])) * nor
            ax.plot(off[:, 0], off[:, 1], color=c, lw=4.5, solid_capstyle="butt", zorder=3)
    arrow = 0.18 * size
    if example:
        ex = fam.example
        for n in range(n_c):
            c = col[n] if highlight is None or n == highlight else GREY
            p, d = ex.positions[n], -ex.normals[n]
            ax.annotate("", xy=p + arrow * d, xytext=p, zorder=5,
                        arrowprops={"arrowstyle": "-|>", "color": c, "lw": 1.4, "shrinkA": 0,
                                    "shrinkB": 0})
            ax.plot(*p, "o", ms=6, mfc=c, mec="black", mew=0.7, zorder=6)
            _label(ax, p + ex.normals[n] * base * (3.2 + 1.1 * levels[n]), str(n), size=7)
    if grasp is not None:
        mags = np.ones(grasp.n_contacts) if grasp_forces is None else np.asarray(grasp_forces, float)
        mags = mags / max(float(mags.max()), 1e-300)
        for n in range(grasp.n_contacts):
            p, d = grasp.positions[n], -grasp.normals[n]
            ax.annotate("", xy=p + 1.4 * arrow * mags[n] * d, xytext=p, zorder=7,
                        arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.2, "shrinkA": 0,
                                    "shrinkB": 0})
            ax.plot(*p, "s", ms=5, mfc="white", mec="black", mew=1.0, zorder=8)
    c0 = out.center_of_mass
    ax.plot(*c0, "+", color="black", ms=7, zorder=4)
    b = out.bounds
    half = 0.5 * float(np.max(b[1] - b[0])) + 5.5 * base
    mid = 0.5 * (b[0] + b[1])
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for sp in ax.spines.values():
        sp.set_visible(False)


def equilibrium_forces(grasp: Any) -> NDArray[np.float64] | None:
    """Contact force magnitudes (N,) with ``sum = 1`` putting ``grasp`` in equilibrium, or None.

    Solves ``sum_n alpha_n w_n = 0, alpha >= 0, sum alpha = 1`` (frictionless
    wrenches, one extreme per contact) by LP, maximising the smallest alpha.
    """
    from scipy.optimize import linprog

    w, owner, _ = grasp.extremes()
    m = len(w)
    # variables: alpha (m), t; maximise t subject to alpha >= t
    a_eq = np.vstack([np.hstack([w.T, np.zeros((w.shape[1], 1))]), np.hstack([np.ones(m), [0.0]])])
    b_eq = np.concatenate([np.zeros(w.shape[1]), [1.0]])
    a_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res = linprog(np.concatenate([np.zeros(m), [-1.0]]), A_ub=a_ub, b_ub=np.zeros(m), A_eq=a_eq,
                  b_eq=b_eq, bounds=[(0, None)] * m + [(None, None)], method="highs")
    if res.status != 0:
        return None
    alpha = res.x[:m]
    out = np.zeros(grasp.n_contacts)
    np.add.at(out, owner, alpha)
    return out


def save_planar_plots(regions: Any, out: str, dpi: int = 110) -> dict[str, str]:
    """``out/force_space.png`` and ``out/outline.png`` for planar regions (fig. 5 B and C).

    Returns ``{"force_space": path, "outline": path}``; an empty dict (with a
    warning) when matplotlib is not installed.
    """
    import warnings

    from ..errors import ExgraspWarning

    try:
        require_matplotlib()
    except InputError as exc:
        warnings.warn(f"no plots written: {exc}", ExgraspWarning, stacklevel=2)
        return {}
    fam = regions.family
    lengths = regions.lengths
    head = (f"{regions.outline.source} · goal {fam.goal}"
            + (f" · β = {fam.beta:g}" if fam.goal != "closure" else "")
            + f" · Q(G) = {fam.example_quality:.4g} · guarantee {fam.guaranteed_quality:.4g}")
    files = {}
    fig = new_figure(4.6, 4.8, dpi)
    ax = fig.add_subplot(1, 1, 1)
    draw_force_space(ax, regions)
    what = ("regions in force space (fx, fy)" if fam.hull.dim == 2 else
            "regions in force space: the (fx, fy) part of wrenches (fx, fy, tau)")
    ax.set_title(f"{what}\n{head}", fontsize=7)
    files["force_space"] = save_figure(fig, os.path.join(out, "force_space.png"))
    fig = new_figure(4.6, 4.8, dpi)
    ax = fig.add_subplot(1, 1, 1)
    draw_outline(ax, regions)
    text = ", ".join(f"{n}: {lengths[n]:.3g}" for n in range(len(lengths)))
    ax.set_title(f"regions on the outline (arc lengths {text})\n{head}", fontsize=7)
    files["outline"] = save_figure(fig, os.path.join(out, "outline.png"))
    return files


def arc_degrees(arcs: NDArray[np.float64], outline: Any) -> NDArray[np.float64]:
    """Angular width (degrees, about the outline's centre of mass) of each arc ``[start, length]``."""
    out = []
    c = outline.center_of_mass
    for start, length in np.asarray(arcs).reshape(-1, 2):
        ts = np.linspace(start, start + length, max(3, int(math.ceil(400 * length / outline.perimeter)) + 2))
        p, _ = outline.point_at(ts)
        ang = np.unwrap(np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0]))
        out.append(math.degrees(abs(ang[-1] - ang[0])))
    return np.array(out)

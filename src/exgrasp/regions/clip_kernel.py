"""Convex polygons clipped by many half-planes, compiled (numba): the ``P_jl`` of eq. 37.

The numpy path of :mod:`exgrasp.regions.project` clips all per-sample polygons
in one padded batch, round by round. The loop here clips each polygon by its
half-planes one after another (Sutherland-Hodgman), skipping a half-plane that
holds at every corner and stopping as soon as the polygon is empty. Each clip
keeps the corners with ``a u + b v + c >= 0`` and inserts the crossing point
``p + f_p / (f_p - f_q) (q - p)`` on an edge whose ends are on either side, as
:func:`exgrasp.regions.project` does; only the order of the clips differs, so
the polygons are the same up to rounding. They only propose where the patches
are: the certified construction decides every piece afterwards (docs/projection.md).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.membership.kernel import compiled


def _clip_all_py(pts, pstart, coef, cstart, out, ostart, ocnt):  # noqa: PLR0912
    """The loop (plain Python source; compiled by numba in :func:`clip_polygons`).

    Polygon ``b`` is ``pts[pstart[b]:pstart[b + 1]]``, its half-planes
    ``coef[cstart[b]:cstart[b + 1]]``; its result goes to
    ``out[ostart[b]:ostart[b] + ocnt[b]]`` (room for ``corners + half-planes``).
    """
    n_poly = len(pstart) - 1
    cap = 0
    for b in range(n_poly):
        room = (pstart[b + 1] - pstart[b]) + (cstart[b + 1] - cstart[b])
        if room > cap:
            cap = room
    bufa = np.empty((cap, 2))
    bufb = np.empty((cap, 2))
    f = np.empty(cap)
    for b in range(n_poly):
        n = pstart[b + 1] - pstart[b]
        for i in range(n):
            bufa[i, 0] = pts[pstart[b] + i, 0]
            bufa[i, 1] = pts[pstart[b] + i, 1]
        cur, nxt = bufa, bufb
        for r in range(cstart[b], cstart[b + 1]):
            a0 = coef[r, 0]
            a1 = coef[r, 1]
            a2 = coef[r, 2]
            fmin = np.inf
            fmax = -np.inf
            for i in range(n):
                v = a0 * cur[i, 0] + a1 * cur[i, 1] + a2
                f[i] = v
                if v < fmin:
                    fmin = v
                if v > fmax:
                    fmax = v
            if fmin >= 0:
                continue
            if fmax < 0:
                n = 0
                break
            m = 0
            for i in range(n):
                q = i + 1 if i + 1 < n else 0
                fp = f[i]
                fq = f[q]
                if fp >= 0:
                    nxt[m, 0] = cur[i, 0]
                    nxt[m, 1] = cur[i, 1]
                    m += 1
                if (fp >= 0) != (fq >= 0):
                    t = fp / (fp - fq)
                    nxt[m, 0] = cur[i, 0] + t * (cur[q, 0] - cur[i, 0])
                    nxt[m, 1] = cur[i, 1] + t * (cur[q, 1] - cur[i, 1])
                    m += 1
            cur, nxt = nxt, cur
            n = m
            if n < 3:
                n = 0
                break
        if n < 3:
            n = 0
        for i in range(n):
            out[ostart[b] + i, 0] = cur[i, 0]
            out[ostart[b] + i, 1] = cur[i, 1]
        ocnt[b] = n


def clip_polygons(
    outlines: list[NDArray[np.float64]], coefs: list[NDArray[np.float64]],
) -> list[NDArray[np.float64]]:
    """Each convex polygon ``outlines[b]`` cut by its half-planes ``coefs[b]``, compiled.

    Parameters
    ----------
    outlines : list of ndarray, shape (k_b, 2)
        Convex polygons in ``(u, v)`` (m), counter-clockwise.
    coefs : list of ndarray, shape (R_b, 3)
        Rows ``(a, b, c)``: the half-plane ``a u + b v + c >= 0``.

    Returns
    -------
    list of ndarray, shape (m_b, 2)
        The intersections, counter-clockwise; shape (0, 2) when fewer than 3
        corners are left.
    """
    if not outlines:
        return []
    plen = np.array([len(o) for o in outlines], dtype=np.int64)
    clen = np.array([len(c) for c in coefs], dtype=np.int64)
    pstart = np.concatenate([[0], np.cumsum(plen)]).astype(np.int64)
    cstart = np.concatenate([[0], np.cumsum(clen)]).astype(np.int64)
    ostart = np.concatenate([[0], np.cumsum(plen + clen)]).astype(np.int64)
    pts = np.ascontiguousarray(np.concatenate(outlines).reshape(-1, 2), dtype=np.float64)
    coef = np.ascontiguousarray(np.concatenate(coefs).reshape(-1, 3), dtype=np.float64)
    out = np.empty((int(ostart[-1]), 2))
    ocnt = np.zeros(len(outlines), dtype=np.int64)
    compiled(_clip_all_py)(pts, pstart, coef, cstart, out, ostart, ocnt)
    return [out[s : s + n].copy() for s, n in zip(ostart[:-1].tolist(), ocnt.tolist(), strict=True)]


def _hulls_py(pts, starts, out, ocnt, lower, upper):  # noqa: PLR0912
    """The loop of :func:`convex_hulls` (plain Python source; compiled by numba).

    ``pts`` sorted by (group, u, v); group ``b`` is ``pts[starts[b]:starts[b + 1]]``.
    Its hull goes to ``out[starts[b]:starts[b] + ocnt[b]]``.
    """
    for b in range(len(starts) - 1):
        s0, s1 = starts[b], starts[b + 1]
        # distinct points, in order (the sort put equal ones side by side)
        m = 0
        for i in range(s0, s1):
            if m == 0 or pts[i, 0] != lower[m - 1, 0] or pts[i, 1] != lower[m - 1, 1]:
                lower[m, 0] = pts[i, 0]
                lower[m, 1] = pts[i, 1]
                m += 1
        for i in range(m):
            upper[i, 0] = lower[i, 0]
            upper[i, 1] = lower[i, 1]
        if m <= 2:
            for i in range(m):
                out[s0 + i, 0] = upper[i, 0]
                out[s0 + i, 1] = upper[i, 1]
            ocnt[b] = m
            continue
        # monotone chain over the distinct points (kept in ``upper``)
        n = 0
        for i in range(m):
            px, py = upper[i, 0], upper[i, 1]
            while n >= 2 and ((lower[n - 1, 0] - lower[n - 2, 0]) * (py - lower[n - 2, 1])
                              - (lower[n - 1, 1] - lower[n - 2, 1]) * (px - lower[n - 2, 0])) <= 0:
                n -= 1
            lower[n, 0] = px
            lower[n, 1] = py
            n += 1
        k = 0
        for i in range(n - 1):
            out[s0 + k, 0] = lower[i, 0]
            out[s0 + k, 1] = lower[i, 1]
            k += 1
        n = 0
        for i in range(m - 1, -1, -1):
            px, py = upper[i, 0], upper[i, 1]
            while n >= 2 and ((lower[n - 1, 0] - lower[n - 2, 0]) * (py - lower[n - 2, 1])
                              - (lower[n - 1, 1] - lower[n - 2, 1]) * (px - lower[n - 2, 0])) <= 0:
                n -= 1
            lower[n, 0] = px
            lower[n, 1] = py
            n += 1
        for i in range(n - 1):
            out[s0 + k, 0] = lower[i, 0]
            out[s0 + k, 1] = lower[i, 1]
            k += 1
        ocnt[b] = k


def convex_hulls(point_sets: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """Counter-clockwise convex hull of each set of 2-D points (monotone chain), compiled.

    Parameters
    ----------
    point_sets : list of ndarray, shape (k_b, 2)

    Returns
    -------
    list of ndarray, shape (h_b, 2)
        Each hull from its lowest-leftmost corner, counter-clockwise, collinear
        points dropped; with at most 2 distinct points, those points.
    """
    if not point_sets:
        return []
    sizes = np.array([len(p) for p in point_sets], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    pts = np.concatenate(point_sets).reshape(-1, 2).astype(np.float64)
    owner = np.repeat(np.arange(len(point_sets)), sizes)
    pts = np.ascontiguousarray(pts[np.lexsort((pts[:, 1], pts[:, 0], owner))])
    out = np.empty_like(pts)
    ocnt = np.zeros(len(point_sets), dtype=np.int64)
    cap = int(sizes.max(initial=0)) + 1
    compiled(_hulls_py)(pts, starts, out, ocnt, np.empty((cap, 2)), np.empty((cap, 2)))
    return [out[s : s + n].copy() for s, n in zip(starts[:-1].tolist(), ocnt.tolist(), strict=True)]

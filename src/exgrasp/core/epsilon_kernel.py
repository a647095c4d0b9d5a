"""Eqs. 15, 16 and 28 of ``Family.build`` for the ``quality`` goal in one compiled pass (numba).

:meth:`exgrasp.core.family.Family.build` finds ``Q(G) = min_h d_h / sigma_h`` over the
facets the task pushes against (``sigma_h > TOL.zero_offset`` times the task's size),
the facets through the origin that the task faces (eq. 28, refused), ``eps_h = beta Q(G)
max(sigma_h, 0)`` (eq. 16, with the same threshold) and the guaranteed quality ``min_h
eps_h / sigma_h``. In numpy that is some fifteen passes over (H,) arrays, each a few
microseconds in a build; here it is two loops. Every number is one IEEE operation of
the same operands as numpy's (a quotient, a product) or an exact minimum or maximum,
so the results are the same bits: the offsets must be ``+0.0`` or positive (a hull's
are: :func:`~exgrasp.core.hull.hull_facets` sets every offset at or below the zero
tolerance to ``+0.0``), which leaves no signed zero or NaN whose handling could differ
from ``np.maximum``'s and ``np.min``'s; any other offset hands the work back to numpy.

numba is optional (the ``fast`` extra): :func:`epsilon_compiled` says whether this loop
runs (the switch of the membership kernel).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .membership.kernel import HAVE_NUMBA, compiled_loop, kernel_enabled


def epsilon_compiled() -> bool:
    """Whether ``Family.build`` computes the quality goal's numbers with this loop."""
    return HAVE_NUMBA and kernel_enabled()


def _quality_goal_py(offsets, sigma, task_zero, hull_zero, beta, eps):  # noqa: ANN001, ANN202
    """Returns ``(ok, q, guaranteed, blocked, blocked_max)`` and fills ``eps``; ``ok`` is
    False (nothing else meaningful) when an offset is not ``+0.0`` or positive."""
    q = np.inf
    blocked = 0
    blocked_max = -np.inf
    # selects, not branches: which facets the task pushes against follows no pattern
    for h in range(sigma.shape[0]):
        d = offsets[h]
        if not (d > 0.0 or (d == 0.0 and math.copysign(1.0, d) > 0.0)):
            return False, q, q, 0, blocked_max
        s = sigma[h]
        push = s > task_zero
        v = d / s if push else np.inf  # max(d, 0) is d
        q = v if v < q else q
        through = push & (d <= hull_zero)
        blocked += through
        blocked_max = s if through & (s > blocked_max) else blocked_max
    c = beta * q
    guaranteed = np.inf
    for h in range(sigma.shape[0]):
        s = sigma[h]
        push = s > task_zero
        e = c * (s if push else 0.0)
        eps[h] = e
        v = e / s if push else np.inf  # e >= +0: max(e, 0) is e
        guaranteed = v if v < guaranteed else guaranteed
    return True, q, guaranteed, blocked, blocked_max


def quality_goal(offsets: NDArray[np.float64], sigma: NDArray[np.float64], task_zero: float,
                 hull_zero: float, beta: float
                 ) -> tuple[float, NDArray[np.float64], float, int, float] | None:
    """The quality goal's numbers of ``Family.build``, or None (use numpy).

    Parameters
    ----------
    offsets : ndarray, shape (H,)
        The hull's ``d_h`` (``+0.0`` or positive).
    sigma : ndarray, shape (H,)
        The task's support ``sigma_T(n_h)``.
    task_zero, hull_zero : float
        ``TOL.zero_offset`` times the task's size and times the hull's scale.
    beta : float

    Returns
    -------
    q : float
        ``quality_from_support(offsets, sigma, task_scale)`` (``inf`` when the task
        pushes against no facet).
    eps : ndarray, shape (H,)
        ``epsilon_from_support(sigma, task_scale, beta, q)``.
    guaranteed : float
        ``quality_from_support(eps, sigma, task_scale)``.
    blocked : int
        The facets through the origin (``d_h <= hull_zero``) the task pushes against.
    blocked_max : float
        Their largest ``sigma_h`` (``-inf`` when there are none).
    """
    d = np.ascontiguousarray(offsets, dtype=np.float64)
    s = np.ascontiguousarray(sigma, dtype=np.float64)
    eps = np.empty(len(s))
    ok, q, guaranteed, blocked, blocked_max = compiled_loop(_quality_goal_py, "epsilon")(
        d, s, float(task_zero), float(hull_zero), float(beta), eps)
    if not ok:
        return None
    return float(q), eps, float(guaranteed), int(blocked), float(blocked_max)

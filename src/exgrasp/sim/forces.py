"""Finger forces from the budgeted LP: the force budget the guarantee promises, no more.

For a load the grasp must resist, the grasp applies the wrench ``W = [F, tau]``
(N, N m about the centre of mass). Contact ``i`` pushes along ``d_i = -n_i``
(``n_i`` the outward normal) with a force in the linearised friction pyramid
of ``L`` edges ``e_il = d_i + mu' (cos theta_l t1_i + sin theta_l t2_i)`` (the
tangent basis of :func:`exgrasp.core.contact.tangent_basis`), each with unit normal
component. The LP

    minimise  sum_il alpha_il          (the total normal force, N)
    s.t.      sum_il alpha_il [e_il, (p_i - com) x e_il] = W,   alpha >= 0

gives the least total normal force that balances ``W``. Its answer is used
only when that force is within the budget. For the load ``lambda * s_k`` (a
task wrench of physical scale ``lambda``) the budget is
``lambda / guaranteed_quality``: that is what ``Q(C) >= beta Q(G)`` means.

Two deliberate changes to the bare LP, both small and both stated in the
results (each direction's ``shrink``):

* ``mu' = mu (1 - shrink)``: the bare optimum puts forces exactly on pyramid
  edges, which lie on the simulator's friction cone, where the outcome is
  rounding. With the shrunk pyramid every force is strictly inside the cone.
* the budget is allowed the same margin, ``budget / (1 - shrink)``: the
  shrunk pyramid needs slightly more normal force for the same wrench.

The shrunk pyramid can need more than that margin (a grasp whose load is
carried partly by friction and partly by normal forces), so when the LP at
``shrink`` is over its budget it is solved again at ``shrink / 2``,
``shrink / 4`` and finally at ``0``, the guarantee's own pyramid with the
exact budget. A grasp whose quality reaches the guarantee therefore always
gets forces (Definition 5); only at ``shrink = 0`` do they sit on the cone.

The least-force answer is a vertex of the LP: it typically pushes with only
a few fingers and leaves the others at zero force (an object balanced on
three fingertips below its centre of mass). With ``spread=True`` (the
default) a second LP spends what is left of the budget, and no more, on
squeezing: it maximises the smallest normal force ``t`` of any finger,

    maximise t  s.t.  the same equilibrium and pyramid, sum(alpha) <= budget,
                      sum_l alpha_il >= t  for every finger i,

so every finger touches, with internal forces the budget allows. The total
normal force stays within the budget the guarantee promises.

Frictionless contacts have one edge, ``e_i = d_i``, and are not shrunk.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from exgrasp.core.contact import tangent_basis
from exgrasp.errors import InputError
from exgrasp.tol import TOL

__all__ = ["ForceSolution", "budgeted_forces", "pyramid_edges"]



@dataclass(frozen=True)
class ForceSolution:
    """The answer of the budgeted force LP for one load.

    Attributes
    ----------
    feasible : bool
        The load can be balanced within the pyramid AND within the budget.
    status : str
        ``"ok"``, ``"infeasible"`` (no pyramid forces balance the load) or
        ``"over budget"`` (they need more total normal force than allowed).
    normal : (N,) float64 array
        Normal force of each contact, N (zeros when not ``feasible``).
    forces : (N, 3) float64 array
        Contact force vectors the LP found (normal plus friction), N.
    total : float
        Least total normal force, N (``inf`` when infeasible).
    budget : float
        Total normal force allowed (the margin included), N.
    shrink : float
        The relative shrink of ``mu`` that gave this answer.
    """

    feasible: bool
    status: str
    normal: NDArray[np.float64]
    forces: NDArray[np.float64]
    total: float
    budget: float
    shrink: float = 0.0


def pyramid_edges(normals: ArrayLike, mu: float, edges: int) -> NDArray[np.float64]:
    """Pyramid edge forces at outward ``normals`` (S, 3): shape (S, L, 3), unit normal part.

    ``mu == 0`` or ``edges == 1`` gives the one frictionless edge ``d = -n``.
    """
    d = -np.atleast_2d(np.asarray(normals, dtype=np.float64))
    if mu == 0 or edges == 1:
        return d[:, None, :].copy()
    t1, t2 = tangent_basis(d)
    theta = 2.0 * np.pi * np.arange(edges) / edges
    return d[:, None, :] + mu * (np.cos(theta)[None, :, None] * t1[:, None, :]
                                 + np.sin(theta)[None, :, None] * t2[:, None, :])


def budgeted_forces(
    positions: ArrayLike,
    normals: ArrayLike,
    center_of_mass: ArrayLike,
    load: ArrayLike,
    *,
    mu: float,
    edges: int,
    budget: float,
    shrink: float = 0.05,
    spread: bool = True,
) -> ForceSolution:
    """Least total normal force that makes the contacts apply ``load``, within ``budget``.

    Tries ``shrink``, ``shrink / 2``, ``shrink / 4`` and ``0`` (module docstring)
    and returns the first answer within its budget, else the one at ``0``.

    Parameters
    ----------
    positions, normals : (N, 3) array_like
        Contact points (m) and outward unit normals, object frame.
    center_of_mass : (3,) array_like
        m; torques are about it.
    load : (6,) array_like
        Wrench the grasp must apply, ``[F (N), tau (N m)]``.
    mu : float
        Friction coefficient of the guarantee's pyramid (0: frictionless).
    edges : int
        Pyramid edges ``L`` (1 for frictionless).
    budget : float
        Total normal force the guarantee allows for this load, N.
    shrink : float
        Relative shrink of ``mu`` in the LP, and the margin given to the budget.
    spread : bool
        Spend the rest of the budget on the smallest finger force (module docstring);
        ``total`` is then the total normal force of the spread answer.
    """
    if not 0 <= shrink < 1:
        raise InputError(f"shrink: expected a number in [0, 1), got {shrink!r}")
    frictionless = mu == 0 or edges == 1
    tries = [0.0] if frictionless or shrink == 0 else [shrink, shrink / 2, shrink / 4, 0.0]
    sol = None
    for s in tries:
        sol = _solve(positions, normals, center_of_mass, load, mu=mu, edges=edges, budget=budget, shrink=s,
                     spread=spread)
        if sol.feasible:
            return sol
    assert sol is not None
    return sol


def _solve(positions: ArrayLike, normals: ArrayLike, center_of_mass: ArrayLike, load: ArrayLike, *,
           mu: float, edges: int, budget: float, shrink: float, spread: bool = False) -> ForceSolution:
    """The LP at one shrink."""
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    w = np.asarray(load, dtype=np.float64).reshape(6)
    frictionless = mu == 0 or edges == 1
    e = pyramid_edges(normals, 0.0 if frictionless else mu * (1 - shrink), 1 if frictionless else edges)
    n, big_l = e.shape[:2]
    r = p - np.asarray(center_of_mass, dtype=np.float64)
    torque = np.cross(r[:, None, :], e)
    # torque rows in units of force: divide by the grasp's size for conditioning
    size = max(float(np.linalg.norm(r, axis=1).max()), 1e-12)
    a_eq = np.concatenate([e, torque / size], axis=2).reshape(n * big_l, 6).T
    b_eq = np.concatenate([w[:3], w[3:] / size])
    allowed = float(budget) / (1 - shrink)
    zeros = np.zeros(n)
    if not np.any(b_eq):
        return ForceSolution(True, "ok", zeros, np.zeros((n, 3)), 0.0, allowed, shrink)
    scale = float(np.abs(b_eq).max())
    res = linprog(np.ones(n * big_l), A_eq=a_eq, b_eq=b_eq / scale, bounds=(0, None), method="highs",
                  options={"primal_feasibility_tolerance": TOL.lp, "dual_feasibility_tolerance": TOL.lp})
    if res.status != 0:
        return ForceSolution(False, "infeasible", zeros, np.zeros((n, 3)), float("inf"), allowed, shrink)
    alpha = np.maximum(res.x, 0.0).reshape(n, big_l) * scale
    total = float(alpha.sum())
    forces = np.einsum("nl,nlk->nk", alpha, e)
    if total > allowed * (1 + TOL.lp):
        return ForceSolution(False, "over budget", zeros, forces, total, allowed, shrink)
    if spread and total < allowed and n > 1:
        better = _spread(a_eq, b_eq / scale, n, big_l, allowed / scale)
        if better is not None:
            alpha = better.reshape(n, big_l) * scale
            total = float(alpha.sum())
            forces = np.einsum("nl,nlk->nk", alpha, e)
    return ForceSolution(True, "ok", alpha.sum(axis=1), forces, total, allowed, shrink)


def _spread(a_eq: NDArray[np.float64], b_eq: NDArray[np.float64], n: int, big_l: int, allowed: float
            ) -> NDArray[np.float64] | None:
    """The second LP: maximise the smallest finger normal force within ``allowed`` (scaled units)."""
    m = n * big_l
    c = np.zeros(m + 1)
    c[-1] = -1.0  # maximise t
    a_eq2 = np.hstack([a_eq, np.zeros((a_eq.shape[0], 1))])
    rows = [np.r_[np.ones(m), 0.0]]  # sum(alpha) <= allowed
    for i in range(n):  # t - sum_l alpha_il <= 0
        row = np.zeros(m + 1)
        row[i * big_l:(i + 1) * big_l] = -1.0
        row[-1] = 1.0
        rows.append(row)
    b_ub = np.r_[allowed, np.zeros(n)]
    res = linprog(c, A_ub=np.array(rows), b_ub=b_ub, A_eq=a_eq2, b_eq=b_eq, bounds=(0, None), method="highs",
                  options={"primal_feasibility_tolerance": TOL.lp, "dual_feasibility_tolerance": TOL.lp})
    if res.status != 0:
        return None
    return np.maximum(res.x[:m], 0.0)

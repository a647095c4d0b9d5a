"""Contact models and the wrench extremes they give (eqs. 1-2).

Conventions (fixed; other tools rely on them):

* a contact has a ``position`` and the OUTWARD unit surface ``normal`` of the
  object there; the finger pushes INTO the object along ``d = -normal``;
* tangent basis: ``a = (1,0,0)`` if ``|d_x| < 0.9`` else ``(0,1,0)``,
  ``t1 = normalize(d x a)``, ``t2 = d x t1``;
* every extreme has unit normal force;
* the wrench of force ``f`` at ``p`` is ``[f, ((p - com) x f + m) / torque_scale]``
  with ``m`` the torsional moment (soft contacts only).

The formulas are written once for contacts in ``d = 3`` or ``d = 2``
dimensions (:func:`friction_forces`, :func:`point_wrenches`): the friction
cone's edges are ``d_push + mu u . T`` with ``T`` the ``d - 1`` tangents at the
contact and ``u`` the unit directions of the cone's edges in the tangent space
(``(cos theta_k, sin theta_k)`` for the 3-D pyramid, ``+1`` and ``-1`` for the
planar cone). The planar contact of :mod:`exgrasp.planar.model` is the
restriction to the plane: force ``(fx, fy)``, torque ``rx fy - ry fx``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .membership.kernel import HAVE_NUMBA, compiled_loop, kernel_enabled

ContactType = Literal["frictionless", "hard", "soft"]
CONTACT_TYPES: tuple[str, ...] = ("frictionless", "hard", "soft")
COMPILED_MIN = 1
"""Candidates from which :func:`wrench_components` runs its compiled loop where the kernel
is on: any (the loop is 6 times faster than numpy's row operations even for an example's 8
contacts, 12 against 67 us, and the hull's compiled passes import numba anyway); none go to
numpy."""


@dataclass(frozen=True)
class ContactModel:
    """How much wrench a contact can transmit.

    Parameters
    ----------
    type : {"frictionless", "hard", "soft"}
    friction : float
        Coulomb coefficient ``mu >= 0`` (ignored for ``frictionless``).
    edges : int
        ``L``, the number of edges of the friction pyramid, ``>= 3``.
    torsion : float
        Torsional friction of a soft contact, in units of length: the extra
        extremes carry moment ``+-torsion * d`` per unit normal force.
    """

    type: ContactType = "hard"
    friction: float = 0.5
    edges: int = 6
    torsion: float = 0.0

    def __post_init__(self) -> None:
        if self.type not in CONTACT_TYPES:
            raise InputError(
                f"contact_model.type: expected one of {', '.join(CONTACT_TYPES)}, got {self.type!r}"
            )
        for name in ("friction", "torsion"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0:
                raise InputError(f"contact_model.{name}: expected a finite number >= 0, got {value!r}")
        if self.type != "frictionless":
            if isinstance(self.edges, bool) or not isinstance(self.edges, (int, np.integer)):
                raise InputError(f"contact_model.edges: expected an integer >= 3, got {self.edges!r}")
            if self.edges < 3:
                raise InputError(f"contact_model.edges: expected an integer >= 3, got {self.edges!r}")

    @property
    def n_extremes(self) -> int:
        """``L``, the number of wrench extremes of this model."""
        if self.type == "frictionless":
            return 1
        if self.type == "hard":
            return int(self.edges)
        return int(self.edges) + 2

    def tangent_directions(self) -> NDArray[np.float64]:
        """Unit directions ``u`` of the pyramid's edges in the tangent plane, shape (edges, 2).

        ``(cos theta_k, sin theta_k)`` with ``theta_k = 2 pi k / edges``; shape
        (0, 2) for a frictionless contact.
        """
        if self.type == "frictionless":
            return np.zeros((0, 2))
        theta = 2.0 * np.pi * np.arange(int(self.edges)) / int(self.edges)
        return np.stack([np.cos(theta), np.sin(theta)], axis=1)

    def to_dict(self) -> dict:
        """The JSON form (``contact_model`` field of the grasp format)."""
        if self.type == "frictionless":
            return {"type": "frictionless"}
        out: dict = {"type": self.type, "friction": float(self.friction), "edges": int(self.edges)}
        if self.type == "soft":
            out["torsion"] = float(self.torsion)
        return out


FRICTIONLESS = ContactModel("frictionless", 0.0, 1)


def tangent_basis(d: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Tangent vectors of the fixed-rule basis at pushing directions ``d``.

    Parameters
    ----------
    d : array_like, shape (..., 3)
        Unit pushing directions (``-normal``).

    Returns
    -------
    t1, t2 : ndarray, shape (..., 3)
        ``t1 = normalize(d x a)``, ``t2 = d x t1``, with ``a = (1,0,0)`` when
        ``|d_x| < 0.9`` and ``(0,1,0)`` otherwise.
    """
    d = np.asarray(d, dtype=np.float64)
    a = np.zeros_like(d)
    use_x = np.abs(d[..., 0]) < 0.9
    a[..., 0] = use_x
    a[..., 1] = ~use_x
    t1 = cross3(d, a)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = cross3(d, t1)
    return t1, t2


def cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a x b`` of 3-vectors on the last axis (broadcast), shape (..., 3).

    The products and differences of :func:`numpy.cross` (``a_1 b_2 - a_2 b_1``, ...),
    so the same numbers, without its axis handling (~20 us a call).
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


class FrictionModel(Protocol):
    """What :func:`friction_forces` needs of a contact model, in any dimension."""

    @property
    def type(self) -> str: ...

    @property
    def friction(self) -> float: ...

    def tangent_directions(self) -> NDArray[np.float64]:
        """Unit directions of the friction cone's edges in the tangent space, shape (k, d - 1)."""
        ...


def tangent_frame(d: ArrayLike) -> NDArray[np.float64]:
    """The ``dim - 1`` tangents at unit pushing directions ``d``, shape (..., dim - 1, dim).

    ``dim = 3``: ``(t1, t2)`` of :func:`tangent_basis`; ``dim = 2``:
    ``t = (-d_y, d_x)`` (``d`` turned +90 degrees).
    """
    d = np.asarray(d, dtype=np.float64)
    if d.shape[-1] == 3:
        return np.stack(tangent_basis(d), axis=-2)
    if d.shape[-1] == 2:
        return np.stack([-d[..., 1], d[..., 0]], axis=-1)[..., None, :]
    raise InputError(f"normals: expected 2 or 3 numbers per contact, got shape {d.shape}")


def friction_forces(normals: ArrayLike, model: FrictionModel) -> NDArray[np.float64]:
    """Force extremes of a point contact with friction at outward ``normals``, in 3-D or 2-D.

    Parameters
    ----------
    normals : array_like, shape (S, dim)
        Outward unit normals, ``dim`` = 3 or 2.
    model : FrictionModel
        ``type``, ``friction`` ``mu`` and the cone's edge directions ``u`` (k, dim - 1).

    Returns
    -------
    ndarray, shape (S, k, dim)
        ``d + mu sum_j u_j t_j`` for each edge (``d = -normal``, ``t_j`` of
        :func:`tangent_frame`), each with unit normal component; ``d`` alone,
        shape (S, 1, dim), for a frictionless contact.
    """
    d = -np.asarray(normals, dtype=np.float64)
    if model.type == "frictionless":
        return d[:, None, :].copy()
    tangents = tangent_frame(d)
    u = model.tangent_directions()
    mu = float(model.friction)
    along = u[None, :, 0, None] * tangents[:, None, 0, :]
    for j in range(1, u.shape[1]):
        along = along + u[None, :, j, None] * tangents[:, None, j, :]
    return d[:, None, :] + mu * along


def moments_of(r: NDArray[np.float64], forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """``r x f`` of forces (S, L, dim) at lever arms ``r`` (S, dim): shape (S, L, 3) in 3-D,
    (S, L, 1) in 2-D (``rx fy - ry fx``, the moment about the plane's normal)."""
    if r.shape[-1] == 3:
        return cross3(r[:, None, :], forces)
    return (r[:, None, 0] * forces[..., 1] - r[:, None, 1] * forces[..., 0])[..., None]


def point_wrenches(
    positions: ArrayLike,
    forces: NDArray[np.float64],
    center_of_mass: ArrayLike,
    torque_scale: float,
    moments: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Wrenches ``[f, ((p - com) x f + m) / torque_scale]`` of forces (S, L, dim) at ``positions`` (S, dim).

    Shape (S, L, 6) in 3-D, (S, L, 3) in 2-D (``[fx, fy, tau]``). ``moments``
    (torsion, 3-D only) is added to the lever-arm moments when given.
    """
    dim = forces.shape[-1]
    p = np.asarray(positions, dtype=np.float64).reshape(-1, dim)
    r = p - np.asarray(center_of_mass, dtype=np.float64)
    torques = moments_of(r, forces)
    if moments is not None:
        torques = torques + moments
    return np.concatenate([forces, torques / float(torque_scale)], axis=-1)


def contact_forces(
    normals: ArrayLike, model: ContactModel
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Force and torsional-moment extremes of ``model`` at outward ``normals``.

    Parameters
    ----------
    normals : array_like, shape (S, 3)
        Outward unit surface normals.
    model : ContactModel

    Returns
    -------
    forces : ndarray, shape (S, L, 3)
        Each with unit component along ``d = -normal``.
    moments : ndarray, shape (S, L, 3)
        Torsional moments (zero except the two soft-contact extremes).
    """
    d = -np.asarray(normals, dtype=np.float64)
    s = d.shape[0]
    big_l = model.n_extremes
    forces = np.empty((s, big_l, 3))
    moments = np.zeros((s, big_l, 3))
    if model.type == "frictionless":
        forces[:, 0] = d
        return forces, moments
    edges = int(model.edges)
    forces[:, :edges] = friction_forces(normals, model)
    if model.type == "soft":
        forces[:, edges:] = d[:, None, :]
        moments[:, edges] = model.torsion * d
        moments[:, edges + 1] = -model.torsion * d
    return forces, moments


def contact_wrenches(
    positions: ArrayLike,
    normals: ArrayLike,
    model: ContactModel,
    center_of_mass: ArrayLike = (0.0, 0.0, 0.0),
    torque_scale: float = 1.0,
) -> NDArray[np.float64]:
    """Unit wrench extremes ``Y(c)`` of contacts at ``positions`` (eq. 1).

    Parameters
    ----------
    positions, normals : array_like, shape (S, 3)
        Contact points (length units) and outward unit normals.
    model : ContactModel
    center_of_mass : array_like, shape (3,)
        Torques are taken about this point.
    torque_scale : float
        Torques are divided by it (a length), so that force and torque have
        comparable magnitudes.

    Returns
    -------
    ndarray, shape (S, L, 6)
        Rows ``[f, ((p - com) x f + m) / torque_scale]``: the numbers of
        :func:`point_wrenches` of :func:`contact_forces`, computed by
        :func:`wrench_components` (C-contiguous).
    """
    w = wrench_components(positions, normals, model, center_of_mass, torque_scale)
    return np.ascontiguousarray(np.transpose(w, (2, 1, 0)))


def wrench_components(
    positions: ArrayLike,
    normals: ArrayLike,
    model: ContactModel,
    center_of_mass: ArrayLike = (0.0, 0.0, 0.0),
    torque_scale: float = 1.0,
) -> NDArray[np.float64]:
    """:func:`contact_wrenches` component-major: shape (6, L, S), C-contiguous.

    Every number is the one :func:`point_wrenches` of :func:`contact_forces`
    gives (the same products, sums and quotients in the same order, element by
    element, down to the sign of zero), but each step works on whole rows of
    ``S`` candidates instead of 3-vectors, which is several times faster. From
    :data:`COMPILED_MIN` candidates, where the compiled kernel runs
    (:func:`~exgrasp.core.membership.kernel.kernel_enabled`), one compiled loop does
    the same operations candidate by candidate (no temporaries; the same numbers).
    """
    normals = np.asarray(normals, dtype=np.float64)
    positions = np.asarray(positions, dtype=np.float64)
    if normals.ndim != 2 or normals.shape[1] != 3 or positions.size != normals.size:
        # the library's own candidate arrays, never a file's: a bug, not bad input (as the
        # numpy errors the old 3-vector formulas raised here)
        raise ValueError(f"contact wrenches: positions and normals: expected (S, 3) each, got "
                         f"shapes {positions.shape} and {normals.shape}")
    if len(normals) >= COMPILED_MIN and HAVE_NUMBA and kernel_enabled():
        return compiled_wrench_components(positions, normals, model, center_of_mass,
                                          torque_scale)
    return numpy_wrench_components(positions, normals, model, center_of_mass, torque_scale)


def numpy_wrench_components(
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    model: ContactModel,
    center_of_mass: ArrayLike = (0.0, 0.0, 0.0),
    torque_scale: float = 1.0,
) -> NDArray[np.float64]:
    """:func:`wrench_components` in numpy, a few operations on whole rows of candidates.

    ``positions`` (S, 3) or (3 S,) and ``normals`` (S, 3), float64, checked by the caller.
    """
    d = -np.ascontiguousarray(normals.T)  # (3, S)
    p = np.ascontiguousarray(positions.reshape(-1, 3).T)
    com = np.asarray(center_of_mass, dtype=np.float64).reshape(3)
    s = d.shape[1]
    big_l = model.n_extremes
    out = np.empty((6, big_l, s))
    f = out[:3]  # (3, L, S): the forces
    if model.type == "frictionless":
        f[:, 0] = d
    else:
        edges = int(model.edges)
        t1, t2 = _tangents(d)
        u = model.tangent_directions()
        mu = float(model.friction)
        tmp = np.empty((edges, s))
        for i in range(3):
            # friction_forces: d + mu ((u_0 t1) + (u_1 t2)), edge by edge, in place
            along = f[i, :edges]
            np.multiply(u[:, 0, None], t1[i][None, :], out=along)
            np.multiply(u[:, 1, None], t2[i][None, :], out=tmp)
            along += tmp
            along *= mu
            along += d[i][None, :]
        if model.type == "soft":
            f[:, edges:] = d[:, None, :]
    r = p - com[:, None]  # (3, S)
    scale = float(torque_scale)
    tmp = np.empty((big_l, s))
    for i, (j, k) in enumerate(((1, 2), (2, 0), (0, 1))):
        torque = out[3 + i]  # (r x f)_i, as cross3, in place
        np.multiply(r[j][None, :], f[k], out=torque)
        np.multiply(r[k][None, :], f[j], out=tmp)
        torque -= tmp
        # + the moments: contact_forces' zeros (which turn -0.0 into 0.0), but a soft
        # contact's two torsion rows
        if model.type == "soft":
            torque[:edges] += 0.0
            torque[edges] += model.torsion * d[i]
            torque[edges + 1] += -model.torsion * d[i]
        else:
            torque += 0.0
        if scale != 1.0:  # x / 1 is x, exactly
            torque /= scale
    return out


_KINDS = {"frictionless": 0, "hard": 1, "soft": 2}


def _wrenches_py(normals, positions, com, u, mu, kind, edges, torsion, scale, out):  # noqa: ANN001, ANN202
    """The operations of :func:`numpy_wrench_components` into ``out`` (6, L, S): the
    tangents candidate by candidate, then each row of forces and torques over the
    candidates (element-wise, so the compiler may vectorise it without reordering a
    single operation). ``kind``: 0 frictionless, 1 hard, 2 soft. False (``out``
    unfinished) at a zero normal, whose tangent numpy divides by zero."""
    n = normals.shape[0]
    big_l = out.shape[1]
    d = np.empty((3, n))
    r = np.empty((3, n))
    for s in range(n):
        for i in range(3):
            d[i, s] = -normals[s, i]
            r[i, s] = positions[s, i] - com[i]
    if kind == 0:
        for i in range(3):
            for s in range(n):
                out[i, 0, s] = d[i, s]
    else:
        t1 = np.empty((3, n))
        t2 = np.empty((3, n))
        for s in range(n):
            # _tangents: cross3(d, a) with a = (a0, a1, 0), normalised, then cross3(d, t1)
            d0, d1, d2 = d[0, s], d[1, s], d[2, s]
            a0 = 1.0 if abs(d0) < 0.9 else 0.0
            a1 = 1.0 - a0
            x0 = d1 * 0.0 - d2 * a1
            x1 = d2 * a0 - d0 * 0.0
            x2 = d0 * a1 - d1 * a0
            length = math.sqrt((x0 * x0 + x1 * x1) + x2 * x2)
            if length == 0.0:  # a zero normal: numpy's 0 / 0, which numba would raise on
                return False
            x0 /= length
            x1 /= length
            x2 /= length
            t1[0, s], t1[1, s], t1[2, s] = x0, x1, x2
            t2[0, s] = d1 * x2 - d2 * x1
            t2[1, s] = d2 * x0 - d0 * x2
            t2[2, s] = d0 * x1 - d1 * x0
        for i in range(3):
            for e in range(edges):
                u0, u1 = u[e, 0], u[e, 1]
                for s in range(n):
                    out[i, e, s] = (u0 * t1[i, s] + u1 * t2[i, s]) * mu + d[i, s]
            for e in range(edges, big_l):
                for s in range(n):
                    out[i, e, s] = d[i, s]
    for i in range(3):
        j = (i + 1) % 3
        k = (i + 2) % 3
        for e in range(big_l):
            if kind == 2 and e >= edges:  # the torsion rows: + (+-torsion) d_i
                w = torsion if e == edges else -torsion
                for s in range(n):
                    out[3 + i, e, s] = (r[j, s] * out[k, e, s] - r[k, s] * out[j, e, s]
                                        + w * d[i, s])
            else:
                for s in range(n):
                    out[3 + i, e, s] = (r[j, s] * out[k, e, s] - r[k, s] * out[j, e, s]) + 0.0
            if scale != 1.0:
                for s in range(n):
                    out[3 + i, e, s] /= scale
    return True


def compiled_wrench_components(
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    model: ContactModel,
    center_of_mass: ArrayLike = (0.0, 0.0, 0.0),
    torque_scale: float = 1.0,
) -> NDArray[np.float64]:
    """:func:`wrench_components` by one compiled loop (numba): the same numbers.

    ``positions`` (S, 3) or (3 S,) and ``normals`` (S, 3), float64, checked by the
    caller. A zero normal or a zero ``torque_scale`` (divisions by zero, which numba
    raises on) go to :func:`numpy_wrench_components`. Raises :class:`RuntimeError`
    without numba.
    """
    nrm = np.ascontiguousarray(normals, dtype=np.float64)
    pos = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 3)
    com = np.ascontiguousarray(center_of_mass, dtype=np.float64).reshape(3)
    kind = _KINDS[model.type]
    edges = 0 if kind == 0 else int(model.edges)
    u = (np.zeros((0, 2)) if kind == 0
         else np.ascontiguousarray(model.tangent_directions(), dtype=np.float64))
    scale = float(torque_scale)
    if scale == 0.0:  # numpy's x / 0 (inf, NaN), which numba would raise on
        return numpy_wrench_components(pos, nrm, model, com, scale)
    out = np.empty((6, model.n_extremes, len(nrm)))
    if not compiled_loop(_wrenches_py, "contact wrenches")(
            nrm, pos, com, u, float(model.friction), kind, edges, float(model.torsion),
            scale, out):
        return numpy_wrench_components(pos, nrm, model, com, scale)  # a zero normal
    return out


def _tangents(d: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`tangent_basis` of component-major pushing directions ``d`` (3, S): t1, t2 (3, S),
    by the same operations."""
    use_x = np.abs(d[0]) < 0.9
    a0 = use_x.astype(np.float64)
    a1 = (~use_x).astype(np.float64)
    # cross3(d, a) with a = (a0, a1, 0)
    t1 = np.stack([d[1] * 0.0 - d[2] * a1, d[2] * a0 - d[0] * 0.0, d[0] * a1 - d[1] * a0])
    sq = t1 * t1
    t1 /= np.sqrt((sq[0] + sq[1]) + sq[2])  # np.linalg.norm's order of the sum
    t2 = np.stack([d[1] * t1[2] - d[2] * t1[1], d[2] * t1[0] - d[0] * t1[2],
                   d[0] * t1[1] - d[1] * t1[0]])
    return t1, t2

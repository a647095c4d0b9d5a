"""Contact models and the wrench extremes they give (eqs. 1-2).

Conventions (fixed; other tools rely on them):

* a contact has a ``position`` and the OUTWARD unit surface ``normal`` of the
  object there; the finger pushes INTO the object along ``d = -normal``;
* tangent basis: ``a = (1,0,0)`` if ``|d_x| < 0.9`` else ``(0,1,0)``,
  ``t1 = normalize(d x a)``, ``t2 = d x t1``;
* every extreme has unit normal force;
* the wrench of force ``f`` at ``p`` is ``[f, ((p - com) x f + m) / torque_scale]``
  with ``m`` the torsional moment (soft contacts only).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

ContactType = Literal["frictionless", "hard", "soft"]
CONTACT_TYPES: tuple[str, ...] = ("frictionless", "hard", "soft")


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
    t1 = np.cross(d, a)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(d, t1)
    return t1, t2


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
    t1, t2 = tangent_basis(d)
    edges = int(model.edges)
    theta = 2.0 * np.pi * np.arange(edges) / edges
    mu = float(model.friction)
    forces[:, :edges] = d[:, None, :] + mu * (
        np.cos(theta)[None, :, None] * t1[:, None, :] + np.sin(theta)[None, :, None] * t2[:, None, :]
    )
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
        Rows ``[f, ((p - com) x f + m) / torque_scale]``.
    """
    p = np.asarray(positions, dtype=np.float64)
    r = p - np.asarray(center_of_mass, dtype=np.float64)
    forces, moments = contact_forces(normals, model)
    torques = (np.cross(r[:, None, :], forces) + moments) / float(torque_scale)
    return np.concatenate([forces, torques], axis=-1)

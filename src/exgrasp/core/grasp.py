"""Grasps: sets of contacts with their models, and their wrench extremes ``G`` (eq. 3)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .contact import ContactModel, contact_wrenches
from .grasplike import classes_by_model


def stack_extremes(
    blocks: list[NDArray[np.float64]], dim: int
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Stack per-contact wrench extremes (block ``n`` of shape (L_n, dim)) contact by contact.

    Returns ``(wrenches (M, dim), contact (M,), extreme (M,))``: the extremes, the
    contact ``n`` each belongs to and its index ``l`` within that contact (shared by
    the 3-D and the planar grasps).
    """
    if not blocks:
        return np.zeros((0, dim)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    wrenches = np.concatenate(blocks, axis=0)
    sizes = np.array([len(b) for b in blocks], dtype=np.int64)
    contact = np.repeat(np.arange(len(blocks), dtype=np.int64), sizes)
    extreme = np.arange(len(wrenches), dtype=np.int64) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    return wrenches, contact, extreme


def frozen(a: ArrayLike, shape: tuple[int, ...] | None = None) -> NDArray[np.float64]:
    """A read-only float64 copy of ``a`` (reshaped to ``shape`` when given)."""
    arr = np.array(a, dtype=np.float64)
    if shape is not None:
        arr = arr.reshape(shape)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Grasp:
    """A grasp: N point contacts on an object.

    Parameters
    ----------
    positions : ndarray, shape (N, 3)
        Contact points, in the object's frame (length units).
    normals : ndarray, shape (N, 3)
        Outward unit surface normals at the contacts.
    models : tuple of ContactModel, length N
    center_of_mass : ndarray, shape (3,)
    torque_scale : float
        Length that divides torques (default 1).
    links : tuple of str or None
        The hand link each contact belongs to (hand examples, issue 13), or None.
    hand : mapping or None
        The hand posture the contacts were read from (``{"model", "wrist",
        "joints"}``, see :mod:`exgrasp.hands.pose`), or None. Kept, never used
        by the method itself.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    models: tuple[ContactModel, ...]
    center_of_mass: NDArray[np.float64] = field(default_factory=lambda: frozen([0.0, 0.0, 0.0]))
    torque_scale: float = 1.0
    links: tuple[str, ...] | None = None
    hand: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", frozen(self.positions).reshape(-1, 3))
        object.__setattr__(self, "normals", frozen(self.normals).reshape(-1, 3))
        object.__setattr__(self, "center_of_mass", frozen(self.center_of_mass, (3,)))
        models = tuple(self.models)
        if len(models) == 1 and len(self.positions) > 1:
            models = models * len(self.positions)
        object.__setattr__(self, "models", models)
        object.__setattr__(self, "torque_scale", float(self.torque_scale))
        if not (len(self.positions) == len(self.normals) == len(self.models)):
            raise InputError(
                f"grasp: positions, normals and models must have one entry per contact, got "
                f"{len(self.positions)} positions, {len(self.normals)} normals and "
                f"{len(self.models)} models"
            )
        if self.links is not None:
            object.__setattr__(self, "links", tuple(str(v) for v in self.links))
            if len(self.links) != len(self.positions):
                raise InputError(f"grasp: links must have one entry per contact, got {len(self.links)} "
                                 f"links for {len(self.positions)} contacts")
        if self.hand is not None:
            object.__setattr__(self, "hand", MappingProxyType(dict(self.hand)))

    @property
    def n_contacts(self) -> int:
        return len(self.positions)

    @property
    def wrench_dim(self) -> int:
        """6: wrenches ``[f, tau / torque_scale]`` (see :class:`~exgrasp.core.grasplike.GraspLike`)."""
        return 6

    def candidate_classes(self) -> list[list[int]]:
        """Contacts with equal models, grouped: their candidates share ``Y(c)``.

        One centre of mass and torque scale serve every contact, so ``Y(c)``
        depends on the model alone. A subclass that overrides
        :meth:`candidate_wrenches` gets one class per contact.
        """
        if type(self).candidate_wrenches is not Grasp.candidate_wrenches:
            return [[n] for n in range(self.n_contacts)]
        return classes_by_model(self.models)

    def contact_extremes(self, n: int) -> NDArray[np.float64]:
        """``Y(g_n)`` as rows: the unit wrench extremes of contact ``n``, shape (L_n, 6)."""
        return contact_wrenches(
            self.positions[n : n + 1],
            self.normals[n : n + 1],
            self.models[n],
            self.center_of_mass,
            self.torque_scale,
        )[0]

    def extremes(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """All wrench extremes of the grasp.

        Returns
        -------
        wrenches : ndarray, shape (M, 6)
            ``M = sum_n L_n``, contact by contact.
        contact : ndarray of int, shape (M,)
            Index ``n`` of the contact each extreme belongs to.
        extreme : ndarray of int, shape (M,)
            Index ``l`` of the extreme within its contact.
        """
        if type(self).contact_extremes is not Grasp.contact_extremes:
            return stack_extremes([self.contact_extremes(n) for n in range(self.n_contacts)], 6)
        # one contact_wrenches call per distinct model: row by row the same arithmetic as
        # contact_extremes (every step is elementwise over contacts), so the same numbers
        classes = classes_by_model(self.models)
        if len(classes) == 1:  # one model: its (N, L, 6) block is already contact by contact
            y = contact_wrenches(self.positions, self.normals, self.models[0],
                                 self.center_of_mass, self.torque_scale)
            n, big_l = y.shape[:2]
            return (y.reshape(n * big_l, 6), np.repeat(np.arange(n, dtype=np.int64), big_l),
                    np.tile(np.arange(big_l, dtype=np.int64), n))
        blocks: list[NDArray[np.float64]] = [np.zeros((0, 6))] * self.n_contacts
        for members in classes:
            y = contact_wrenches(self.positions[members], self.normals[members],
                                 self.models[members[0]], self.center_of_mass, self.torque_scale)
            for n, block in zip(members, y, strict=True):
                blocks[n] = block
        return stack_extremes(blocks, 6)

    def candidate_wrenches(
        self, n: int, positions: ArrayLike, normals: ArrayLike
    ) -> NDArray[np.float64]:
        """``Y(c)`` of candidate contacts that take the role of contact ``n``.

        The candidates get contact ``n``'s model, this grasp's centre of mass and
        torque scale. Shape (S, L_n, 6). Any grasp type (planar ones too) offers
        this method and :meth:`extremes`; that is all a family needs of it.
        """
        return contact_wrenches(positions, normals, self.models[n], self.center_of_mass,
                                self.torque_scale)

    def with_contacts(self, positions: ArrayLike, normals: ArrayLike) -> Grasp:
        """The same models, centre of mass and torque scale at new contact points."""
        return Grasp(
            np.asarray(positions), np.asarray(normals), self.models, self.center_of_mass,
            self.torque_scale,
        )

    def translated(self, offset: ArrayLike) -> Grasp:
        """The grasp moved rigidly by ``offset`` (centre of mass and hand wrist included)."""
        off = np.asarray(offset, dtype=np.float64)
        hand = None
        if self.hand is not None:
            hand = dict(self.hand)
            wrist = dict(hand["wrist"])
            wrist["position"] = (np.asarray(wrist["position"], dtype=np.float64) + off).tolist()
            hand["wrist"] = wrist
        return Grasp(
            self.positions + off, self.normals, self.models, self.center_of_mass + off,
            self.torque_scale, self.links, hand,
        )

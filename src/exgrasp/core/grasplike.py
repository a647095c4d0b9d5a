"""What the family and the region code need of an example grasp: the :class:`GraspLike` protocol.

A :class:`~exgrasp.core.family.Family`, the region samplers and the grasp
drawer work on any grasp that offers these members, whatever the dimension of
its contacts (3 for :class:`~exgrasp.core.grasp.Grasp`, 2 for
:class:`~exgrasp.planar.model.PlanarGrasp`) and of its wrench space (6, or 3
and 2 in the plane). Nothing here sniffs types: a grasp says itself which of
its contacts share candidate wrenches (:meth:`GraspLike.candidate_classes`).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray


@runtime_checkable
class GraspLike(Protocol):
    """An example grasp as the family and the region code see it.

    Attributes
    ----------
    positions, normals : ndarray, shape (N, d)
        Contact points (length units) and outward unit normals, ``d`` = 3 or 2.
    models : sequence, length N
        The contact model of each contact (hashable: equal models give equal wrenches).
    center_of_mass : ndarray, shape (d,)
        Torques are taken about it.
    torque_scale : float
        The length that divides torques.
    wrench_dim : int
        ``D``, the dimension of the wrench space (6; 3 or 2 in the plane).
    n_contacts : int
        ``N``.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    center_of_mass: NDArray[np.float64]
    torque_scale: float

    @property
    def models(self) -> Sequence[Hashable]: ...

    @property
    def n_contacts(self) -> int: ...

    @property
    def wrench_dim(self) -> int: ...

    def contact_extremes(self, n: int) -> NDArray[np.float64]:
        """``Y(g_n)``: the unit wrench extremes of contact ``n``, shape (L_n, D)."""
        ...

    def extremes(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """``(wrenches (M, D), contact (M,), extreme (M,))``, contact by contact."""
        ...

    def candidate_wrenches(
        self, n: int, positions: ArrayLike, normals: ArrayLike
    ) -> NDArray[np.float64]:
        """``Y(c)`` of candidates taking the role of contact ``n``, shape (S, L_n, D)."""
        ...

    def candidate_classes(self) -> list[list[int]]:
        """Contacts whose candidates get the same wrenches ``Y(c)``, grouped (every contact once)."""
        ...

    def with_contacts(self, positions: ArrayLike, normals: ArrayLike) -> Any:
        """The same models, centre of mass and torque scale at new contacts (same type)."""
        ...


def classes_by_model(models: Sequence[Hashable]) -> list[list[int]]:
    """Contact indices grouped by equal model, groups in order of first appearance.

    For a grasp whose candidate wrenches depend only on the contact's model and
    on the grasp's own centre of mass and torque scale (both grasp types here),
    these are its :meth:`GraspLike.candidate_classes`.
    """
    classes: dict[Hashable, list[int]] = {}
    for n, model in enumerate(models):
        classes.setdefault(model, []).append(n)
    return list(classes.values())

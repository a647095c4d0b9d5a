"""The quality of many grasps at once (``exgrasp quality grasps.jsonl``).

Grasps drawn from one family share their contact models, centre of mass and
torque scale; their wrench extremes are computed in one vectorised call per
contact for each such group, then each grasp's hull is built on one BLAS
thread (the products are 6-D: threads only cost). Each grasp is evaluated by
:func:`exgrasp.quality.assess`, so grasps that do not span the wrench space
are evaluated in their own span, as for a single grasp.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateExampleError, InputError
from .quality import QualityReport, assess
from .task import Task


class GraspWithWrenches(Protocol):
    """What this module needs of a grasp (3-D :class:`~exgrasp.grasp.Grasp` or planar)."""

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    models: tuple[Any, ...]
    center_of_mass: NDArray[np.float64]
    torque_scale: float

    def candidate_wrenches(self, n: int, positions: ArrayLike,
                           normals: ArrayLike) -> NDArray[np.float64]: ...


def _group_key(g: GraspWithWrenches) -> tuple:
    """Grasps with equal keys have the same wrench map (models, frame, torque scale, type)."""
    return (type(g), getattr(g, "dim", None), tuple(g.models), g.center_of_mass.tobytes(),
            float(g.torque_scale), g.positions.shape)


def grasp_extremes(grasps: Sequence[GraspWithWrenches]) -> list[NDArray[np.float64]]:
    """Wrench extremes of each grasp, contact by contact, as ``grasp.extremes()[0]`` gives them.

    Returns
    -------
    list of ndarray, shape (M_i, D) each
        Computed once per contact for every group of grasps that share their
        contact models, centre of mass and torque scale.
    """
    groups: dict[tuple, list[int]] = {}
    for i, g in enumerate(grasps):
        groups.setdefault(_group_key(g), []).append(i)
    out: list[NDArray[np.float64] | None] = [None] * len(grasps)
    for members in groups.values():
        first = grasps[members[0]]
        pos = np.stack([grasps[i].positions for i in members])  # (G, N, d)
        nor = np.stack([grasps[i].normals for i in members])
        blocks = [first.candidate_wrenches(n, pos[:, n], nor[:, n])  # (G, L_n, D)
                  for n in range(pos.shape[1])]
        stacked = np.concatenate(blocks, axis=1)  # (G, M, D)
        for k, i in enumerate(members):
            out[i] = stacked[k]
    return out  # type: ignore[return-value]


def assess_many(
    grasps: Sequence[GraspWithWrenches],
    task: Task,
    progress: Callable[[int], None] | None = None,
    names: Sequence[str] | None = None,
) -> list[QualityReport]:
    """:func:`~exgrasp.quality.assess` of every grasp, in order.

    Parameters
    ----------
    grasps : sequence of Grasp (or PlanarGrasp)
    task : Task
        Of the grasps' wrench dimension.
    progress : callable, optional
        Called with the number of grasps done so far.
    names : sequence of str, optional
        How errors name each grasp (default ``grasp I``, its index).

    Raises
    ------
    InputError
        The task's dimension differs from a grasp's.
    DegenerateExampleError
        A grasp whose hull cannot be built (the message names the grasp).
    """
    from .membership.blas import single_threaded_blas

    reports: list[QualityReport] = []
    with single_threaded_blas():
        for i, w in enumerate(grasp_extremes(grasps)):
            try:
                reports.append(assess(w, task))
            except (InputError, DegenerateExampleError) as exc:
                label = f"grasp {i}" if names is None else names[i]
                raise type(exc)(f"{label}: {exc}") from None
            if progress is not None:
                progress(i + 1)
    return reports


def qualities(
    grasps: Sequence[GraspWithWrenches],
    task: Task,
    progress: Callable[[int], None] | None = None,
) -> NDArray[np.float64]:
    """``Q`` of every grasp (Definition 5), shape (len(grasps),); see :func:`assess_many`."""
    return np.array([r.quality for r in assess_many(grasps, task, progress)], dtype=np.float64)

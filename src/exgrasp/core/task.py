"""Tasks: the wrench sets a grasp must apply to the object (Definition 4).

A task is either a ball about the origin of wrench space (the unknown-task case)
or the convex hull of ``K`` wrenches ``s_k``. The only thing the method needs of
it is its support function ``sigma_T(n) = max_{s in T} s . n``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..tol import TOL
from .contact import tangent_basis


@dataclass(frozen=True, eq=False)
class Task:
    """A task in a wrench space of dimension ``dim``.

    Parameters
    ----------
    kind : {"ball", "polytope"}
    dim : int
        Wrench dimension (6 for spatial grasps).
    radius : float
        Radius of the ball (``kind == "ball"``).
    points : ndarray, shape (K, dim)
        The task wrenches ``s_k`` (``kind == "polytope"``).
    spec : dict
        The JSON form it was built from (``type`` and parameters).
    """

    kind: str
    dim: int
    radius: float = 0.0
    points: NDArray[np.float64] | None = None
    spec: dict | None = None

    def __post_init__(self) -> None:
        if self.points is not None:  # copy, then freeze: neither the caller's array nor ours moves
            p = np.array(self.points, dtype=np.float64)
            p.flags.writeable = False
            object.__setattr__(self, "points", p)

    def support(self, normals: ArrayLike) -> NDArray[np.float64]:
        """``sigma_T(n_h)`` for each row of ``normals``, shape (H,)."""
        n = np.asarray(normals, dtype=np.float64)
        if self.kind == "ball":
            return self.radius * np.linalg.norm(n, axis=-1)
        assert self.points is not None
        prod = n @ self.points.T
        if prod.ndim != 2 or not 0 < prod.shape[1] <= 64:
            return prod.max(axis=-1)
        # a running maximum over the K columns: numpy's max along a short last axis
        # costs ~50 ns a row (97 us for 1,958 facets and K = 4), this ~2 us a column
        if prod.shape[1] == 1:
            return prod[:, 0].copy()
        out = np.maximum(prod[:, 0], prod[:, 1])
        for k in range(2, prod.shape[1]):
            np.maximum(out, prod[:, k], out=out)
        return out

    @property
    def scale(self) -> float:
        """Size of the task: the ball's radius or the largest task wrench norm."""
        cached = self.__dict__.get("_scale")  # the task never changes: measured once
        if cached is None:
            cached = self._size()
            object.__setattr__(self, "_scale", cached)
        return cached

    def _size(self) -> float:
        if self.kind == "ball":
            return self.radius
        assert self.points is not None
        s = float(np.linalg.norm(self.points, axis=1).max())
        return s if s > 0 else 1.0

    def to_dict(self) -> dict:
        if self.spec is not None:
            return dict(self.spec)
        if self.kind == "ball":
            return {"type": "ball", "radius": self.radius}
        assert self.points is not None
        return {"type": "polytope", "wrenches": self.points.tolist()}


def unit_direction(v: ArrayLike, field: str, dim: int = 3) -> NDArray[np.float64]:
    """``v`` normalised, shape ``(dim,)``; :class:`InputError` naming ``field`` and the
    value (as a plain list, not a numpy repr) when it is not ``dim`` finite numbers, not
    all zero. Shared by the 3-D tasks and the planar ones (``dim=2``)."""
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.full(0, np.nan)
    if a.shape != (dim,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        try:
            shown = repr(np.asarray(v).tolist())
        except (TypeError, ValueError):  # pragma: no cover - ragged input
            shown = repr(v)
        what = "not both zero" if dim == 2 else "not all zero"
        raise InputError(f"{field}: expected {dim} finite numbers, {what}, got {shown}")
    return a / np.linalg.norm(a)


def _rotate(v: NDArray[np.float64], axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Rodrigues rotation of ``v`` about unit ``axis``."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1 - c)


def ball_task(radius: float = 1.0, dim: int = 6) -> Task:
    """The ball of ``radius`` about the origin of wrench space."""
    if not np.isfinite(radius) or radius <= 0:
        raise InputError(f"task.radius: expected a number > 0, got {radius!r}")
    spec: dict = {"type": "ball", "radius": float(radius)}
    if dim != 6:
        spec["dim"] = int(dim)
    return Task("ball", dim, radius=float(radius), spec=spec)


def _cone_forces(axis: NDArray[np.float64], cone_deg: float, magnitude: float, samples: int):
    t1, t2 = tangent_basis(axis[None, :])
    phi = 2 * np.pi * np.arange(samples) / samples
    half = np.radians(cone_deg)
    return magnitude * (
        np.cos(half) * axis[None, :]
        + np.sin(half) * (np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2)
    )


def _check_gravity(cone_deg: float, magnitude: float, samples: int) -> None:
    if not np.isfinite(cone_deg) or not 0 <= cone_deg < 90:
        raise InputError(f"task.cone_deg: expected a number in [0, 90), got {cone_deg!r}")
    if not np.isfinite(magnitude) or magnitude <= 0:
        raise InputError(f"task.magnitude: expected a number > 0, got {magnitude!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InputError(f"task.samples: expected an integer >= 1, got {samples!r}")


def gravity_task(
    up: ArrayLike = (0, 0, 1), cone_deg: float = 20.0, magnitude: float = 1.0, samples: int = 4
) -> Task:
    """Support against gravity: forces of ``magnitude`` within ``cone_deg`` of ``up``.

    The cone is represented by ``samples`` force vectors on its boundary (zero
    torque), the paper's ``K = 4`` by default. The grasp APPLIES these forces.
    """
    axis = unit_direction(up, "task.up")
    _check_gravity(cone_deg, magnitude, samples)
    forces = _cone_forces(axis, cone_deg, magnitude, int(samples))
    points = np.concatenate([forces, np.zeros_like(forces)], axis=1)
    spec = {"type": "gravity", "up": axis.tolist(), "cone_deg": float(cone_deg),
            "magnitude": float(magnitude), "samples": int(samples)}
    return Task("polytope", 6, points=points, spec=spec)


def rotation_task(
    up: ArrayLike = (0, 0, 1),
    toward: ArrayLike = (1, 0, 0),
    sweep_deg: float = 90.0,
    steps: int = 4,
    cone_deg: float = 20.0,
    magnitude: float = 1.0,
    samples: int = 4,
) -> Task:
    """A pouring task: the gravity set swept from ``up`` toward ``toward``.

    The axis turns through ``sweep_deg`` in ``steps`` equal steps (``steps + 1``
    axis positions, both ends included); at each, the gravity cone's
    ``samples`` vectors.
    """
    axis = unit_direction(up, "task.up")
    tow = unit_direction(toward, "task.toward")
    _check_gravity(cone_deg, magnitude, samples)
    if not np.isfinite(sweep_deg) or not 0 <= sweep_deg <= 180:
        raise InputError(f"task.sweep_deg: expected a number in [0, 180], got {sweep_deg!r}")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise InputError(f"task.steps: expected an integer >= 1, got {steps!r}")
    rot_axis = np.cross(axis, tow)
    if np.linalg.norm(rot_axis) < TOL.parallel:
        raise InputError(f"task.toward: must not be parallel to up, got {list(toward)!r}")
    rot_axis /= np.linalg.norm(rot_axis)
    forces = []
    for i in range(int(steps) + 1):
        a = _rotate(axis, rot_axis, np.radians(sweep_deg) * i / steps)
        forces.append(_cone_forces(a, cone_deg, magnitude, int(samples)))
    f = np.concatenate(forces, axis=0)
    points = np.concatenate([f, np.zeros_like(f)], axis=1)
    spec = {"type": "rotation", "up": axis.tolist(), "toward": tow.tolist(),
            "sweep_deg": float(sweep_deg), "steps": int(steps), "cone_deg": float(cone_deg),
            "magnitude": float(magnitude), "samples": int(samples)}
    return Task("polytope", 6, points=points, spec=spec)


def polytope_task(wrenches: ArrayLike) -> Task:
    """The convex hull of explicit task wrenches, shape (K, dim)."""
    w = np.array(wrenches, dtype=np.float64)  # a copy: the caller's array stays writable
    if w.ndim != 2 or w.shape[0] < 1 or not np.all(np.isfinite(w)):
        raise InputError("task.wrenches: expected a non-empty list of finite wrench rows")
    w.flags.writeable = False
    return Task("polytope", w.shape[1], points=w,
                spec={"type": "polytope", "wrenches": w.tolist()})

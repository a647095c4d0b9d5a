"""The test each grasp goes through: task directions, ramp, hold criteria.

For each task direction ``s`` (:func:`task_directions`) the grasp must apply
the wrench ``lambda * s`` (``lambda`` = :attr:`SimParams.load_scale`, by
default the object's weight ``m g``; torques are ``lambda * s_tau *
torque_scale`` N m). The simulator applies the opposite, ``-lambda * s``, to
the object as an external load at its centre of mass, with gravity off, and
the fingers push with the normal forces of the budgeted LP
(:mod:`exgrasp.sim.forces`). Load and finger forces ramp up together,
linearly over :attr:`SimParams.ramp` seconds, then stay for the rest of
:attr:`SimParams.duration`.

A direction is *held* when the object moves less than
:attr:`SimParams.max_translation` (5 mm) and turns less than
:attr:`SimParams.max_rotation_deg` (5 degrees) over the whole run (the largest
displacement seen, sampled every :attr:`SimParams.check_every` steps). The
looser criterion used for hands (2 cm, 15 degrees) is reported beside it; a
run stops early once it is exceeded. A direction whose LP is infeasible or
over budget fails without simulating. A grasp is held when every direction is.

Solver: elliptic friction cones (the pyramid lies inside), condim 3 (1 for a
frictionless example), Newton solver, implicit-fast integration, and stiff
contacts (:attr:`SimParams.solref`, :attr:`SimParams.solimp`) so that
penetration stays well under 1 mm; ``impratio`` makes friction as stiff as the
normal direction so that static friction does not creep.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exgrasp.errors import InputError
from exgrasp.objects import ObjectMesh
from exgrasp.sim.fingers import FingerModel, PointFingers
from exgrasp.sim.forces import ForceSolution, budgeted_forces
from exgrasp.sim.scene import ObjectInfo, add_object, decompose

if TYPE_CHECKING:
    import mujoco

    from exgrasp.task import Task

__all__ = [
    "DirectionResult",
    "GraspResult",
    "PointFingerSim",
    "SimParams",
    "held",
    "pose_change",
    "run_direction",
    "task_directions",
]

GRAVITY: float = 9.81
"""m/s^2, for the default load scale ``m g``."""


@dataclass(frozen=True)
class SimParams:
    """Every setting of the physics check (SI units); stored in ``simulate.json``.

    Attributes
    ----------
    mass : float
        Object mass, kg.
    load_scale : float or None
        ``lambda``, N per unit task wrench; None: ``mass * 9.81`` (the weight).
    duration, ramp : float
        Seconds simulated, and of the linear ramp of load and forces.
    timestep : float
        s.
    max_translation, max_rotation_deg : float
        Hold criterion: m and degrees over the run.
    loose_translation, loose_rotation_deg : float
        The looser criterion for hands (2 cm, 15 degrees).
    shrink : float
        The LP's ``mu`` is ``mu (1 - shrink)``, its budget ``budget / (1 - shrink)``.
    finger_radius, finger_mass, finger_damping : float
        m, kg, N s/m.
    spring_fraction : float
        All finger springs together, each displaced 5 mm, give this fraction of
        the load's force scale: stiffness ``spring_fraction * lambda / (N * 0.005)`` N/m.
    torsional, rolling : float
        MuJoCo's torsional and rolling friction coefficients (condim 3 uses neither).
    solref, solimp : tuples
        MuJoCo contact softness (time constant s, damping ratio; impedance).
    impratio : float
        Ratio of frictional to normal constraint impedance (elliptic cones).
    iterations : int
        Newton solver iterations.
    check_every : int
        Steps between pose checks.
    """

    mass: float = 0.1
    load_scale: float | None = None
    duration: float = 1.0
    ramp: float = 0.2
    timestep: float = 0.002
    max_translation: float = 0.005
    max_rotation_deg: float = 5.0
    loose_translation: float = 0.02
    loose_rotation_deg: float = 15.0
    shrink: float = 0.05
    finger_radius: float = 0.004
    finger_mass: float = 0.01
    finger_damping: float = 0.5
    spring_fraction: float = 0.1
    torsional: float = 0.0
    rolling: float = 0.0
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.0005, 0.5, 2.0)
    impratio: float = 10.0
    iterations: int = 50
    check_every: int = 10

    def __post_init__(self) -> None:
        for name in ("mass", "duration", "ramp", "timestep", "max_translation", "max_rotation_deg",
                     "loose_translation", "loose_rotation_deg", "finger_radius", "finger_mass",
                     "impratio"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
                raise InputError(f"sim params: {name}: expected a number > 0, got {v!r}")
        if self.load_scale is not None and not (np.isfinite(self.load_scale) and self.load_scale > 0):
            raise InputError(f"sim params: load_scale: expected a number > 0, got {self.load_scale!r}")
        if not 0 <= self.shrink < 1:
            raise InputError(f"sim params: shrink: expected a number in [0, 1), got {self.shrink!r}")
        if self.ramp > self.duration:
            raise InputError(f"sim params: ramp: {self.ramp!r} s is longer than the run "
                             f"({self.duration!r} s)")

    @property
    def scale(self) -> float:
        """``lambda``, N per unit task wrench."""
        return float(self.load_scale) if self.load_scale is not None else self.mass * GRAVITY

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["load_scale"] = self.scale
        out["solref"] = list(self.solref)
        out["solimp"] = list(self.solimp)
        return out


@dataclass(frozen=True)
class DirectionResult:
    """One task direction of one grasp.

    ``translation`` (m) and ``rotation_deg`` are the largest seen during the
    run (None when not simulated); ``status`` is ``"simulated"`` or the LP's
    reason (``"infeasible"``, ``"over budget"``).
    """

    wrench: NDArray[np.float64]
    held: bool
    held_loose: bool
    translation: float | None
    rotation_deg: float | None
    status: str
    total_force: float
    budget: float
    penetration: float
    seconds: float
    shrink: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        def num(x: float | None) -> float | None:
            return None if x is None or not np.isfinite(x) else float(x)

        return {"wrench": [float(x) for x in self.wrench], "held": self.held,
                "held_loose": self.held_loose, "translation": num(self.translation),
                "rotation_deg": num(self.rotation_deg), "status": self.status,
                "total_force": num(self.total_force), "budget": num(self.budget),
                "penetration": float(self.penetration), "seconds": float(self.seconds),
                "shrink": float(self.shrink)}


@dataclass(frozen=True)
class GraspResult:
    """Every direction of one grasp."""

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    quality: float
    directions: tuple[DirectionResult, ...]
    seconds: float

    @property
    def held(self) -> bool:
        return all(d.held for d in self.directions)

    @property
    def held_loose(self) -> bool:
        return all(d.held_loose for d in self.directions)

    @property
    def penetration(self) -> float:
        return max((d.penetration for d in self.directions), default=0.0)

    @property
    def translation(self) -> float:
        """Largest translation over the simulated directions (inf if one was not simulated), m."""
        t = [d.translation for d in self.directions]
        return float("inf") if any(x is None for x in t) else float(max(t, default=0.0))

    @property
    def rotation_deg(self) -> float:
        r = [d.rotation_deg for d in self.directions]
        return float("inf") if any(x is None for x in r) else float(max(r, default=0.0))


# --------------------------------------------------------------------------- directions


def task_directions(task: Task) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The wrenches ``s`` (K, 6), task units, each simulated as one run, and their budgets.

    * polytope tasks: every task wrench ``s_k``; for gravity and rotation tasks
      also the cone axis (``magnitude * up``, the plain weight);
    * the ball of radius ``r``: the twelve ``+-r e_i`` (a pure force or pure
      torque along each axis of the object frame).

    Returns
    -------
    wrenches : (K, 6) float64 array
    gauges : (K,) float64 array
        ``gamma(s) = min { sum(beta) : s = sum_k beta_k s_k, beta >= 0 }``, the
        size of ``s`` measured by the task (1 for each ``s_k`` and each ball
        direction). A grasp of quality ``Q`` resists ``s`` with total normal
        force at most ``gamma(s) / Q`` (the gauge is sublinear), so that is
        its budget: for the cone axis of a 4-sample gravity cone of half-angle
        ``theta``, ``1 / (Q cos theta)``.
    """
    if task.kind == "ball":
        eye = np.eye(6) * task.radius
        return np.concatenate([eye, -eye]), np.ones(12)
    assert task.points is not None
    pts = np.array(task.points, dtype=np.float64)
    spec = task.spec or {}
    if spec.get("type") in ("gravity", "rotation") and "up" in spec:
        axis = np.asarray(spec["up"], dtype=np.float64)
        axis = axis / np.linalg.norm(axis) * float(spec.get("magnitude", 1.0))
        pts = np.vstack([pts, np.r_[axis, 0.0, 0.0, 0.0]])
    from exgrasp.quality import gauge_lp

    gauges = np.minimum(gauge_lp(task.points, pts), 1.0)
    gauges[len(task.points):] = gauge_lp(task.points, pts[len(task.points):])
    return pts, gauges


# --------------------------------------------------------------------------- criteria


def pose_change(pos0: ArrayLike, quat0: ArrayLike, pos: ArrayLike, quat: ArrayLike) -> tuple[float, float]:
    """Translation (m) and rotation angle (degrees) between two poses (quaternions w, x, y, z)."""
    t = float(np.linalg.norm(np.asarray(pos, dtype=np.float64) - np.asarray(pos0, dtype=np.float64)))
    c = abs(float(np.dot(np.asarray(quat0, dtype=np.float64), np.asarray(quat, dtype=np.float64))))
    c /= float(np.linalg.norm(quat0) * np.linalg.norm(quat))
    return t, float(np.degrees(2.0 * np.arccos(min(1.0, c))))


def held(translation: float, rotation_deg: float, max_translation: float, max_rotation_deg: float) -> bool:
    """The hold criterion: moved less than ``max_translation`` m and turned less than ``max_rotation_deg``."""
    return translation < max_translation and rotation_deg < max_rotation_deg


# --------------------------------------------------------------------------- one run


def configure(spec: mujoco.MjSpec, params: SimParams, frictionless: bool) -> None:
    """Solver options of the check on ``spec`` (gravity off)."""
    import mujoco

    opt = spec.option
    opt.timestep = params.timestep
    opt.gravity = [0.0, 0.0, 0.0]
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.impratio = 1.0 if frictionless else params.impratio
    opt.iterations = params.iterations


def soften(spec: mujoco.MjSpec, geoms: list[str] | tuple[str, ...], params: SimParams) -> None:
    """Give the named geoms the check's contact softness (solref, solimp) and no margin."""
    for name in geoms:
        g = spec.geom(name)
        g.solref = list(params.solref)
        g.solimp = list(params.solimp)
        g.margin = 0.0


def run_direction(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    fingers: FingerModel,
    body: int,
    load: ArrayLike,
    params: SimParams,
    penetration: Any = None,
) -> tuple[bool, bool, float, float, float]:
    """Simulate one load on a placed, commanded grasp.

    Parameters
    ----------
    model, data : the compiled scene (``data`` is reset here)
    fingers : FingerModel
        Already placed, with its full-load forces set.
    body : int
        The object's body id.
    load : (6,) array_like
        The wrench the grasp must apply, ``[N, N m]``; the object gets its opposite.
    penetration : callable (model, data) -> (k,) array, optional
        Penetration depths of the finger contacts (m); the largest is returned.

    Returns
    -------
    held, held_loose : bool
    translation : float
        Largest translation of the object during the run, m.
    rotation_deg : float
        Largest rotation, degrees.
    penetration : float
        Largest finger penetration, m.
    """
    import mujoco

    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    pos0 = np.array(data.xipos[body])
    quat0 = np.array(data.xquat[body])
    w = -np.asarray(load, dtype=np.float64).reshape(6)
    steps = int(round(params.duration / params.timestep))
    ramp_steps = max(1, int(round(params.ramp / params.timestep)))
    chunk = max(1, int(params.check_every))
    done, worst_t, worst_r, worst_p = 0, 0.0, 0.0, 0.0
    while done < steps:
        fraction = min(1.0, (done + chunk / 2) / ramp_steps)
        fingers.command(model, data, fraction)
        data.xfrc_applied[body] = fraction * w
        n = min(chunk, steps - done)
        mujoco.mj_step(model, data, nstep=n)
        done += n
        t, r = pose_change(pos0, quat0, data.xipos[body], data.xquat[body])
        worst_t, worst_r = max(worst_t, t), max(worst_r, r)
        if penetration is not None:
            depth = penetration(model, data)
            if len(depth):
                worst_p = max(worst_p, float(np.max(depth)))
        if not held(worst_t, worst_r, params.loose_translation, params.loose_rotation_deg):
            break
    return (held(worst_t, worst_r, params.max_translation, params.max_rotation_deg),
            held(worst_t, worst_r, params.loose_translation, params.loose_rotation_deg),
            worst_t, worst_r, worst_p)


# --------------------------------------------------------------------------- point fingers


@dataclass
class PointFingerSim:
    """A compiled scene of the object and ``N`` point fingers, reused for every grasp.

    Parameters
    ----------
    obj : ObjectMesh
    n_fingers : int
    mu : float
        Simulator friction (0: frictionless, condim 1).
    params : SimParams
    pieces : sequence of (k, 3) arrays, optional
        Convex pieces of ``obj`` (else :func:`exgrasp.sim.scene.decompose`).
    method, cache_dir : see :func:`exgrasp.sim.scene.decompose`
    """

    obj: ObjectMesh
    n_fingers: int
    mu: float
    params: SimParams = field(default_factory=SimParams)
    pieces: tuple[NDArray[np.float64], ...] | None = None
    method: str = "auto"
    cache_dir: str | None = None
    info: ObjectInfo = field(init=False)
    pieces_used: tuple[NDArray[np.float64], ...] = field(init=False, repr=False)
    fingers: PointFingers = field(init=False)
    model: Any = field(init=False, repr=False)
    data: Any = field(init=False, repr=False)
    body_id: int = field(init=False)

    def __post_init__(self) -> None:
        from exgrasp.sim import require_mujoco

        mujoco = require_mujoco()
        frictionless = self.mu == 0
        condim = 1 if frictionless else 3
        p = self.params
        friction = (float(self.mu), p.torsional, p.rolling)
        spec = mujoco.MjSpec()
        configure(spec, p, frictionless)
        if self.pieces is None:
            dec = decompose(self.obj, method=self.method, cache_dir=self.cache_dir)
            self.pieces_used, how = dec.pieces, dec.method
        else:
            self.pieces_used, how = tuple(np.asarray(x, dtype=np.float64) for x in self.pieces), "given"
        info = add_object(spec, self.obj, mass=p.mass, friction=friction, pieces=self.pieces_used,
                          condim=condim)
        self.info = replace(info, method=how)
        stiffness = p.spring_fraction * p.scale / (self.n_fingers * p.max_translation)
        self.fingers = PointFingers(self.n_fingers, radius=p.finger_radius, mass=p.finger_mass,
                                    stiffness=stiffness, damping=p.finger_damping, friction=friction,
                                    condim=condim)
        self.fingers.add_to(spec)
        soften(spec, list(self.info.geoms) + [f"finger{i}_tip" for i in range(self.n_fingers)], p)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.fingers.bind(self.model)
        self.body_id = self.model.body(self.info.body).id

    def run(
        self, positions: ArrayLike, normals: ArrayLike, wrenches: ArrayLike, gauges: ArrayLike, *,
        budget_per_unit: float, lp_mu: float, edges: int, torque_scale: float = 1.0,
        quality: float = float("nan"), force_all: bool = False,
    ) -> GraspResult:
        """Every direction of one grasp.

        Parameters
        ----------
        positions, normals : (N, 3) array_like
            Contacts, m, outward normals, object frame.
        wrenches : (K, 6) array_like
            Task directions ``s`` in task units (torque divided by ``torque_scale``).
        gauges : (K,) array_like
            Their sizes measured by the task (:func:`task_directions`).
        budget_per_unit : float
            Total normal force allowed per unit of ``lambda`` and of gauge:
            ``1 / guaranteed_quality``.
        lp_mu, edges : float, int
            The guarantee's friction pyramid.
        force_all : bool
            Simulate also the directions whose LP fails, with zero finger force
            (for tests: the object must then move).
        """
        t0 = time.perf_counter()
        p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        self.fingers.place(self.model, p, n)
        lam = self.params.scale
        results = []
        ws = np.atleast_2d(np.asarray(wrenches, dtype=np.float64))
        for s, gauge in zip(ws, np.asarray(gauges, dtype=np.float64).reshape(len(ws)), strict=True):
            ts = time.perf_counter()
            load = lam * np.r_[s[:3], s[3:] * torque_scale]
            sol: ForceSolution = budgeted_forces(
                p, n, self.info.center_of_mass, load, mu=lp_mu, edges=edges,
                budget=lam * gauge * budget_per_unit, shrink=self.params.shrink)
            if not sol.feasible and not force_all:
                results.append(DirectionResult(s, False, False, None, None, sol.status, sol.total,
                                               sol.budget, 0.0, time.perf_counter() - ts, sol.shrink))
                continue
            self.fingers.set_forces(sol.normal)
            ok, ok_loose, tr, rot, pen = run_direction(self.model, self.data, self.fingers, self.body_id,
                                                       load, self.params, self.fingers.tip_contacts)
            status = "simulated" if sol.feasible else f"simulated ({sol.status}, no finger force)"
            results.append(DirectionResult(s, ok and sol.feasible, ok_loose and sol.feasible, tr, rot,
                                           status, sol.total, sol.budget, pen, time.perf_counter() - ts,
                                           sol.shrink))
        return GraspResult(p, n, float(quality), tuple(results), time.perf_counter() - t0)

"""Hand grasps from regions: ``exgrasp hand fit``.

For each try (seeded):

1. *Targets from the regions.* The example's wrist is turned about the
   object's centre of mass by a random rotation (angle up to
   :data:`MAX_TURN`) and shifted by up to :data:`MAX_SHIFT`; every example
   contact, moved with it, picks at random one of the :data:`DEEPER` deepest
   (:func:`sample_depth`) of the :data:`NEAREST` samples of its own region
   nearest to it. A rigid fit (Kabsch) of the example
   contacts onto these targets gives the starting wrist; the joints start at
   the example's.
2. *Inverse kinematics* (:mod:`exgrasp.hands.ik`): every example contact's
   link point goes onto its target with its surface normal against the
   object's, penetrations are pushed out.
3. *Checks, on MuJoCo's collision of the final configuration* (whatever the IK
   reached: its own errors are only reported, the contacts decide): joints within
   limits (clipped by construction, checked again), hand-object penetration at
   most ``PHYSICS.penetration``, no self-collision
   (hand-hand penetration beyond ``PHYSICS.self_penetration``; body pairs touching
   at rest excluded), and the certificate (:mod:`exgrasp.hands.certify`).

4. *Repair* (:data:`REPAIR_ITERATIONS`): a configuration whose only fault is a contact
   outside its region gets a few more IK iterations from where it is, with the targets'
   error along the surface weighted more (:data:`REPAIR_TANGENT_WEIGHT`), and step 3 runs
   again on the new configuration, from scratch (MuJoCo's collision, every check, the
   certificate on the contacts read back). Likewise a configuration that penetrates the
   object deeper than ``PHYSICS.penetration`` is *pushed out* (:data:`PUSH_ITERATIONS`):
   a few more IK iterations with the penetration rows weighted more, stopping at the first
   configuration no deeper than :data:`PUSH_STOP_DEPTH` (the IK's steps may alternate
   between a penetration row on and off), then step 3 from scratch. Each kind at most once
   a try, in the order the faults come.

A configuration that fails any check is not returned; the try is counted under the
first reason its last configuration failed.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from ..errors import InputError
from .certify import Certificate, ContactTable, certify, contact_tables, model_groups, simplex_margins
from .example import scale_warning
from .ik import IKResult, Target, position_pass, solve_ik
from .model import Hand, hand_size, import_mujoco
from .pose import check_posture, compose
from .scene import Pose, Scene, build_scene, read_contacts, rest_self_pairs
from .upstream import PHYSICS, Family, Grasp, ObjectMesh, single_threaded_blas

MAX_TURN = 0.25
"""Largest random turn (rad) of the example's wrist about the centre of mass."""
MAX_SHIFT = 0.01
"""Largest random shift (m) of the example's wrist."""
NEAREST = 8
"""Targets are drawn among this many region samples nearest to the moved example contact."""
DEEPER = 2
"""... and among the DEEPER of those that lie deepest inside the region (largest simplex-vertex
margin bound, :func:`sample_depth`): a contact that slides a little stays inside
(``DEEPER = NEAREST``: any of the nearest). On the benchmark's five cases, seeds 0-2: 285
tries for 150 grasps against 385 with any of the 8 nearest."""
IK_ITERATIONS = 8
"""IK iterations of a try. With the targets drawn deep in the regions and the repair below,
as many grasps per try as 12 (which was as good as 20): on the benchmark's five cases, seeds
0-5, 300 grasps in 374 tries against 375 with 10 and 382 with 12, 389 with 6."""
DEPTH_CHUNK = 32
"""When a moved example contact's NEAREST samples lack their depth, the DEPTH_CHUNK nearest get
theirs (:func:`fill_depths`): one call's cost is mostly fixed, and the next tries come near
the same samples."""
REPAIR_ITERATIONS = 6
"""IK iterations of a try's repair (0: none): when its first configuration has a contact
outside its region, the IK goes on from there for this many iterations with the error along
the surface weighted :data:`REPAIR_TANGENT_WEIGHT` (the first stage:
:data:`~exgrasp.hands.ik.TANGENT_WEIGHT`), and the new configuration is checked from scratch.
On the benchmark's five cases, seeds 0-3: 246 tries for 200 grasps against 278 without
(a second repair, or repairing penetrations as well: 242 and 246)."""
REPAIR_TANGENT_WEIGHT = 0.3
PUSH_ITERATIONS = 4
"""IK iterations of a try's push-out (0: none): when a configuration of the try penetrates the
object deeper than ``PHYSICS.penetration``, the IK goes on from there for this many
iterations with the penetration rows weighted :data:`PUSH_PENETRATION_WEIGHT` (the first
stage: :data:`~exgrasp.hands.ik.PENETRATION_WEIGHT`), and the new configuration is checked
from scratch. Most such tries on the cylinder ended with the Allegro palm 1.0-1.4 mm deep:
the steps alternated between 0.5 and 1.2 mm as the palm's penetration row went off and on.
On the benchmark's cases, 150 tries of one fit each (seed 0), grasps found without / with:
exhand cylinder 100 / 110, mug 109 / 125, box 148 / 150, Allegro cylinder 104 / 134, mug
119 / 123."""
PUSH_PENETRATION_WEIGHT = 10.0
"""Weight of the penetration rows in a push-out (3 to 30 tried: 10 found the most grasps on the
Allegro cylinder case)."""
PUSH_STOP_DEPTH = 0.8 * PHYSICS.penetration
"""A push-out stops at the first configuration whose deepest hand-object penetration is at
most this (m): below the limit, with room (0.6 and 0.95 of it found as many grasps)."""
REASONS = ("penetration over 1 mm",
           "self-collision", "joint out of limits", "a labelled link does not touch",
           "a contact lies outside its region")


@dataclass(frozen=True)
class HandGrasp:
    """One certified hand grasp: configuration, certificate, measurements."""

    wrist: Pose
    joints: dict[str, float]
    certificate: Certificate
    penetration: float
    ik: IKResult
    simulation: dict[str, Any] | None = None


@dataclass(frozen=True)
class FitResult:
    """What ``hand fit`` found: grasps and the summary (tried, found, rejected by reason)."""

    grasps: tuple[HandGrasp, ...]
    requested: int
    tried: int
    rejected: dict[str, int]
    timings: dict[str, float] = field(default_factory=dict)
    empty: tuple[int, ...] = ()
    """Example contacts whose region has no sample: nothing can be tried."""

    @property
    def dominant_reason(self) -> str | None:
        if not self.rejected:
            return None
        return max(self.rejected.items(), key=lambda kv: kv[1])[0]


def kabsch(src: NDArray[np.float64], dst: NDArray[np.float64]
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rotation ``r`` (3, 3) and translation ``t`` (3,) minimising ``sum |r src_i + t - dst_i|^2``."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    if len(src) < 3:
        return np.eye(3), cd - cs
    h = (src - cs).T @ (dst - cd)
    u, _, vt = np.linalg.svd(h)
    s = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    r = vt.T @ s @ u.T
    return r, cd - r @ cs


def example_links(example: Grasp, source: str) -> tuple[tuple[str, ...], dict[str, Any]]:
    """The links and posture of a hand example, or a refusal that says how to make one."""
    if example.links is None or example.hand is None:
        what = "link labels" if example.links is None else "a hand posture"
        raise InputError(
            f"{source}: example: the example has no {what}; make a hand example with "
            "`exgrasp hand example HAND --object OBJ --close --out example.json`, then "
            "`exgrasp regions example.json --object OBJ --out DIR`")
    return example.links, dict(example.hand)


def link_targets(scene: Scene, example: Grasp, links: tuple[str, ...]) -> list[tuple[int, NDArray, NDArray]]:
    """Per example contact: (body id, contact point and inward normal in the body frame).

    Computed by forward kinematics at the example's posture (``scene.data`` is
    left there).
    """
    mujoco = import_mujoco()
    m, d = scene.model, scene.data
    mujoco.mj_kinematics(m, d)
    out = []
    for n, link in enumerate(links):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link)
        if b < 0:
            raise InputError(f"example: contacts[{n}].link: the hand {scene.hand.source} has no "
                             f"link {link!r}")
        rot = d.xmat[b].reshape(3, 3)
        a = rot.T @ (example.positions[n] - d.xpos[b])
        u = rot.T @ (-example.normals[n])
        out.append((b, a, u))
    return out


def fit_hand_grasps(
    family: Family,
    regions: tuple[Any, ...],
    hand: Hand,
    obj: ObjectMesh,
    count: int,
    *,
    source: str = "<regions>",
    seed: int = 0,
    max_tries: int | None = None,
    iterations: int = IK_ITERATIONS,
    progress: Callable[[int], None] | None = None,
) -> FitResult:
    """Up to ``count`` certified hand grasps of ``obj`` (in the regions' frame).

    Parameters
    ----------
    family : Family
        Rebuilt from the regions file's example, task, goal and beta.
    regions : tuple of RegionPoints
        Region samples (positions, normals) per example contact.
    max_tries : int or None
        Default ``20 * count``.
    iterations : int
        IK iterations per try (:data:`IK_ITERATIONS`).
    progress : callable or None
        Called with the number of grasps found so far, after each one.

    In one process; :func:`exgrasp.hands.parallel.fit_with_workers` splits the tries
    across worker processes.
    """
    with single_threaded_blas():  # small products: BLAS threads only cost here
        return _fit(family, regions, hand, obj, count, source, seed, max_tries, iterations,
                    progress)


def _fit(family: Family, regions: tuple[Any, ...], hand: Hand, obj: ObjectMesh, count: int,
         source: str, seed: int, max_tries: int | None, iterations: int,
         progress: Callable[[int], None] | None) -> FitResult:
    tries = max_tries if max_tries is not None else 20 * count
    empty = check_fit_inputs(family, regions, hand, obj, source)
    if empty:
        return FitResult((), count, 0, {}, {}, empty)
    t0 = time.perf_counter()
    setup = prepare_fit(family, regions, hand, obj, source, iterations)
    timings = {"setup": time.perf_counter() - t0, "ik": 0.0, "collision": 0.0, "certify": 0.0}
    rng = np.random.default_rng(seed)
    found: list[HandGrasp] = []
    rejected: Counter[str] = Counter()
    tried = 0
    while tried < tries and len(found) < count:
        tried += 1
        outcome = fit_try(setup, rng, timings)
        if isinstance(outcome, str):
            rejected[outcome] += 1
            continue
        found.append(outcome)
        if progress is not None:
            progress(len(found))
    timings["total"] = time.perf_counter() - t0
    return FitResult(tuple(found), count, tried, dict(rejected), timings)


def check_fit_inputs(family: Family, regions: tuple[Any, ...], hand: Hand, obj: ObjectMesh,
                     source: str) -> tuple[int, ...]:
    """Refuse an example without links or posture, warn on a scale mismatch; the example
    contacts whose region is empty (nothing can be tried when there is one)."""
    import warnings

    from ..errors import ExgraspWarning

    links, posture = example_links(family.example, source)
    check_posture(posture, hand, f"{source}: example.hand")
    text = scale_warning(obj, hand_size(hand), obj.source)
    if text:
        warnings.warn(text, ExgraspWarning, stacklevel=3)
    return tuple(n for n, r in enumerate(regions) if len(r.positions) == 0)


@dataclass
class FitSetup:
    """What every try of one fit shares: the compiled scene (mutated by each try), the
    example's link targets, the membership tables and the cache of sample depths (filled
    as samples come near; a cache of values that depend only on the sample, so that the
    order of tries never changes a result). Mutable, one per process: MuJoCo models do not
    pickle, so every worker of :mod:`exgrasp.hands.parallel` builds its own."""

    family: Family
    regions: tuple[Any, ...]
    hand: Hand
    obj: ObjectMesh
    links: tuple[str, ...]
    wrist0: Pose
    q_ref: NDArray[np.float64]
    scene: Scene
    per_contact: list[tuple[int, NDArray, NDArray]]
    tables: list[ContactTable | None]
    depth: list[NDArray[np.float64]]
    iterations: int
    groups: NDArray[np.int64] | None = None
    """:func:`~exgrasp.hands.certify.model_groups` of the family."""
    acceptance: NDArray[np.float64] | None = None
    """``family.acceptance`` (the family's read-only bounds), or None to read it there."""


def prepare_fit(family: Family, regions: tuple[Any, ...], hand: Hand, obj: ObjectMesh,
                source: str = "<regions>", iterations: int = IK_ITERATIONS) -> FitSetup:
    """Compile the scene and prepare the per-fit tables (the fit's set-up, 30-100 ms)."""
    example = family.example
    links, posture = example_links(example, source)
    wrist0, joints0 = check_posture(posture, hand, f"{source}: example.hand")
    scene = build_scene(hand, obj, margin=PHYSICS.detect_margin, excludes=rest_self_pairs(hand))
    q_ref = scene.joint_vector(joints0)
    scene.set_configuration(wrist0, q_ref)
    per_contact = link_targets(scene, example, links)
    acceptance = family.acceptance
    tables = contact_tables(family, acceptance)
    depth = [np.full(len(r.positions), np.nan) for r in regions]
    return FitSetup(family, regions, hand, obj, links, wrist0, q_ref, scene, per_contact,
                    list(tables), depth, iterations, model_groups(family), acceptance)


def fit_try(setup: FitSetup, rng: np.random.Generator, timings: dict[str, float]
            ) -> HandGrasp | str:
    """One try (module docstring, steps 1-3): the certified grasp, or the reason
    (one of :data:`REASONS` or the certificate's) it was rejected. Adds its times (s) to
    ``timings["ik"]``, ``["collision"]`` and ``["certify"]``."""
    family, regions, scene = setup.family, setup.regions, setup.scene
    example, depth = family.example, setup.depth
    acceptance = family.acceptance if setup.acceptance is None else setup.acceptance
    com = setup.obj.center_of_mass
    t1 = time.perf_counter()
    turn = Rotation.from_rotvec(_random_rotvec(rng, MAX_TURN)).as_matrix()
    shift = rng.uniform(-MAX_SHIFT, MAX_SHIFT, 3)
    moved = (example.positions - com) @ turn.T + com + shift
    nearest, todo = [], []
    for n in range(len(setup.per_contact)):
        order = np.argsort(np.linalg.norm(regions[n].positions - moved[n], axis=1))
        nearest.append(order[:NEAREST])
        # when one of the NEAREST lacks its depth, the DEPTH_CHUNK nearest get theirs
        chunk = order[:DEPTH_CHUNK] if np.isnan(depth[n][nearest[n]]).any() else order[:0]
        todo.append(chunk[np.isnan(depth[n][chunk])])
    fill_depths(setup, todo, acceptance)
    targets, tpts = [], []
    for n, (b, a, u) in enumerate(setup.per_contact):
        pts, nrm = regions[n].positions, regions[n].normals
        near = nearest[n]
        near = near[np.argsort(-depth[n][near], kind="stable")[:DEEPER]]
        k = int(rng.choice(near))
        targets.append(Target(b, a, u, pts[k], nrm[k]))
        tpts.append(pts[k])
    r, t = kabsch(example.positions, np.array(tpts))
    scene.set_configuration(compose(r, t, setup.wrist0), setup.q_ref)
    ik = solve_ik(scene, targets, setup.q_ref, iterations=setup.iterations)
    timings["ik"] += time.perf_counter() - t1
    outcome = check_configuration(setup, ik, timings)
    done: set[str] = set()  # each repair at most once a try, in the order the faults come
    while isinstance(outcome, str) and outcome not in done and (
            (outcome == REASONS[4] and REPAIR_ITERATIONS)
            or (outcome == REASONS[0] and PUSH_ITERATIONS)):
        done.add(outcome)
        t1 = time.perf_counter()
        if outcome == REASONS[4]:
            # a contact slid out of its region: from where the IK ended, the link points are
            # pulled onto their targets harder
            ik = solve_ik(scene, targets, setup.q_ref, iterations=REPAIR_ITERATIONS,
                          tangent_weight=REPAIR_TANGENT_WEIGHT)
            timings["repairs"] = timings.get("repairs", 0) + 1
        else:
            # a penetration over the limit: from where the IK ended, the penetration rows
            # weigh more, and the IK stops at the first configuration shallow enough
            ik = solve_ik(scene, targets, setup.q_ref, iterations=PUSH_ITERATIONS,
                          penetration_weight=PUSH_PENETRATION_WEIGHT, stop_depth=PUSH_STOP_DEPTH)
            timings["pushes"] = timings.get("pushes", 0) + 1
        timings["ik"] += time.perf_counter() - t1
        # then every check again, on the new configuration
        outcome = check_configuration(setup, ik, timings)
    return outcome


def check_configuration(setup: FitSetup, ik: IKResult, timings: dict[str, float]
                        ) -> HandGrasp | str:
    """Step 3 of the module docstring on the configuration in ``setup.scene.data``: the
    certified grasp, or the first reason it fails. Adds to ``timings["collision"]`` and
    ``["certify"]``."""
    scene, hand = setup.scene, setup.hand
    t2 = time.perf_counter()
    position_pass(scene.model, scene.data)  # kinematics and collision: all read here
    contacts, self_pen = read_contacts(scene)
    t3 = time.perf_counter()
    timings["collision"] += t3 - t2
    q = scene.data.qpos[scene.qadr]
    penetration = max(0.0, -float(contacts.distances.min())) if len(contacts) else 0.0
    if penetration > PHYSICS.penetration:
        return REASONS[0]
    if self_pen > PHYSICS.self_penetration:
        return REASONS[1]
    if np.any(q < hand.lower) or np.any(q > hand.upper):  # pragma: no cover - clipped in IK
        return REASONS[2]
    acceptance = setup.family.acceptance if setup.acceptance is None else setup.acceptance
    cert = certify(setup.family, setup.links, contacts, acceptance,
                   tables=setup.tables, model_groups_of=setup.groups)
    timings["certify"] += time.perf_counter() - t3
    if isinstance(cert, str):
        return cert
    return HandGrasp(scene.wrist(), scene.joints(), cert, penetration, ik)


def fill_depths(setup: FitSetup, todo: list[NDArray[np.int64]],
                acceptance: NDArray[np.float64]) -> None:
    """Fill ``setup.depth[n][todo[n]]`` (:func:`sample_depth`) for every example contact
    ``n``, with one ``Family.candidate_wrenches`` call per contact model
    (:func:`~exgrasp.hands.certify.model_groups`) over the contacts that share it: the
    wrenches are computed row by row, so the values are those of :func:`sample_depth` on
    each sample alone."""
    family, regions = setup.family, setup.regions
    groups = setup.groups if setup.groups is not None else model_groups(family)
    for g in np.unique(groups):
        ns = [n for n in np.flatnonzero(groups == g) if len(todo[n])]
        if not ns:
            continue
        pts = np.concatenate([regions[n].positions[todo[n]] for n in ns])
        nrm = np.concatenate([regions[n].normals[todo[n]] for n in ns])
        y = family.candidate_wrenches(int(g), pts, nrm)
        start = 0
        for n in ns:
            stop = start + len(todo[n])
            setup.depth[n][todo[n]] = simplex_margins(family, n, y[start:stop], acceptance,
                                                      table=setup.tables[n])
            start = stop


def sample_depth(family: Family, n: int, region: Any, acceptance: NDArray[np.float64],
                 table: ContactTable | None = None, index: NDArray[np.int64] | None = None
                 ) -> NDArray[np.float64]:
    """How deep inside ``W_n`` region samples lie: their simplex-vertex margin bound
    (:func:`~exgrasp.hands.certify.simplex_margins`, in the family's wrench units), shape
    (k,) for all k samples, or for ``region.positions[index]`` (the fit computes only the
    samples that come near a moved example contact)."""
    pts, nrm = region.positions, region.normals
    if index is not None:
        pts, nrm = pts[index], nrm[index]
    y = family.candidate_wrenches(n, pts, nrm)
    return simplex_margins(family, n, y, acceptance, table=table)


def _random_rotvec(rng: np.random.Generator, max_angle: float) -> NDArray[np.float64]:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return axis * rng.uniform(0.0, max_angle)


def fit_message(result: FitResult) -> str:
    """``F of K found in M tries`` with the dominant rejection reason."""
    text = f"{len(result.grasps)} of {result.requested} found in {result.tried} tries"
    if result.empty:
        return text + (f": region(s) {', '.join(map(str, result.empty))} are empty (no sample of "
                       "the object is a member), so no hand grasp can be certified")
    if result.dominant_reason is not None:
        text += (f"; most rejected: {result.dominant_reason} "
                 f"({result.rejected[result.dominant_reason]})")
    return text

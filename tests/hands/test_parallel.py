"""hand fit across worker processes (``exgrasp.hands.parallel``).

* two workers return K certified grasps; each is rebuilt in a fresh MuJoCo model and its
  certified contacts are re-checked by the LP of Definition 5 (``quality_lp``, HiGHS,
  independent of the hull and membership code);
* the result is the in-process replay of the per-try streams (same grasps, same tried and
  rejected counts), and the same for 2 and 3 workers;
* a worker's error is one error in the parent; ^C (KeyboardInterrupt) in the parent and
  errors leave no process behind.
"""

from __future__ import annotations

import os
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from exgrasp.core.family import Family
from exgrasp.core.quality import quality_lp
from exgrasp.errors import ArgumentError
from exgrasp.hands.fit import fit_try, prepare_fit
from exgrasp.hands.model import load_hand
from exgrasp.hands.parallel import WorkerError, fit_with_workers, try_rng
from exgrasp.mesh.builtin import builtin_object
from exgrasp.regions.draw import RegionPoints
from exgrasp.regions.file import load_regions
from exgrasp.tol import PHYSICS

K, SEED, TRIES = 4, 5, 60


@pytest.fixture(scope="module")
def inputs(cylinder_regions):
    rf = load_regions(str(cylinder_regions))
    family = Family.build(rf.example, rf.task, rf.goal, rf.beta)
    return rf, family, load_hand("builtin:exhand"), builtin_object("cylinder")


def _fit(inputs, workers, **kw):
    rf, family, hand, obj = inputs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fit_with_workers(family, kw.pop("regions", rf.regions), hand, obj,
                                kw.pop("count", K), workers=workers, seed=SEED,
                                max_tries=TRIES, source=rf.source, **kw)


@pytest.fixture(scope="module")
def two(inputs):
    return _fit(inputs, 2)


def _descendants(pid: int) -> dict[int, int]:
    """Every live process below ``pid``: {pid: parent pid} (from /proc)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:  # gone meanwhile
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    below: dict[int, int] = {}
    todo = [pid]
    while todo:
        p = todo.pop()
        for child, parent in parents.items():
            if parent == p and child not in below:
                below[child] = parent
                todo.append(child)
    return below


def _strays() -> list[int]:
    """Processes below this one other than multiprocessing's own helpers (the forkserver and
    the resource tracker, direct children that end with this process): workers left over."""
    me = os.getpid()
    out = []
    for pid, parent in _descendants(me).items():
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        helper = parent == me and (b"multiprocessing.forkserver" in cmd
                                   or b"multiprocessing.resource_tracker" in cmd)
        if not helper:
            out.append(pid)
    return out


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="the stray-process check reads /proc")
def test_no_worker_outlives_a_fit(two):
    assert len(two.grasps) == K
    assert _strays() == []


def test_two_workers_return_k_grasps_certified_by_an_independent_lp(inputs, two):
    import mujoco

    from exgrasp.hands.scene import build_scene, read_contacts, rest_self_pairs

    rf, family, hand, obj = inputs
    example, task_points = rf.example, rf.task.points
    beta_q = rf.beta * quality_lp(example.extremes()[0], task_points)
    assert len(two.grasps) == K
    for g in two.grasps:
        cert = g.certificate
        pos, nor = cert.contacts.points[cert.chosen], cert.contacts.normals[cert.chosen]
        assert [cert.contacts.links[i] for i in cert.chosen] == list(example.links)
        assert quality_lp(example.with_contacts(pos, nor).extremes()[0], task_points) \
            >= beta_q * (1 - 1e-7)
        assert cert.quality >= beta_q * (1 - 1e-7)
        assert 0.0 <= g.penetration <= PHYSICS.penetration
        # the configuration rebuilt in a fresh model (wrist fixed): MuJoCo reports the
        # certified contacts there, and nothing deeper than 1 mm
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = build_scene(hand, obj, wrist=g.wrist, margin=2e-3,
                                excludes=rest_self_pairs(hand), object_free=True)
        scene.data.qpos[scene.qadr] = [g.joints[j.name] for j in hand.joints]
        mujoco.mj_forward(scene.model, scene.data)
        contacts, self_pen = read_contacts(scene)
        assert self_pen <= 1e-4
        assert -contacts.distances.min() <= PHYSICS.penetration + 1e-9
        for link, p in zip(example.links, pos, strict=True):
            d = [np.linalg.norm(q - p) for lk, q in zip(contacts.links, contacts.points,
                                                        strict=True) if lk == link]
            assert min(d) <= 1e-6


def test_result_is_the_in_process_replay_of_the_per_try_streams(inputs, two):
    """What the workers return is what the same tries give here, counted in try order."""
    rf, family, hand, obj = inputs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = prepare_fit(family, rf.regions, hand, obj, rf.source)
    spent = {"ik": 0.0, "collision": 0.0, "certify": 0.0}
    found, rejected, tried = [], Counter(), 0
    while len(found) < K and tried < TRIES:
        outcome = fit_try(setup, try_rng(SEED, tried), spent)
        tried += 1
        if isinstance(outcome, str):
            rejected[outcome] += 1
        else:
            found.append(outcome)
    assert (two.tried, two.rejected) == (tried, dict(rejected))
    assert len(two.grasps) + sum(two.rejected.values()) == two.tried
    for a, b in zip(two.grasps, found, strict=True):
        np.testing.assert_allclose(a.wrist.position, b.wrist.position, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.wrist.quaternion, b.wrist.quaternion, rtol=0, atol=1e-12)
        assert a.joints.keys() == b.joints.keys()
        np.testing.assert_allclose(list(a.joints.values()), list(b.joints.values()),
                                   rtol=0, atol=1e-12)


def test_three_workers_find_the_same_grasps_and_progress_counts_them(inputs, two):
    seen: list[int] = []
    three = _fit(inputs, 3, progress=seen.append)
    assert seen == list(range(1, K + 1))
    assert (three.tried, three.rejected) == (two.tried, two.rejected)
    for a, b in zip(three.grasps, two.grasps, strict=True):
        assert a.wrist == b.wrist and a.joints == b.joints
    assert three.timings["workers"] == 3
    assert three.timings["computed"] >= three.tried


def test_an_error_in_a_worker_is_one_error_in_the_parent(inputs):
    rf = inputs[0]
    # normals of the wrong width: only a worker's try (never the parent) indexes them
    bad = tuple(RegionPoints(r.positions, r.normals[:, :2]) for r in rf.regions)
    with pytest.raises(WorkerError, match=r"^hand fit: worker \d of 2 failed on tries \d+-\d+: "
                                          r"\w+Error: ") as info:
        _fit(inputs, 2, regions=bad)
    assert "\n" not in str(info.value)
    assert "fit_try" in info.value.remote_traceback  # the worker's traceback is kept
    if Path("/proc").is_dir():
        assert _strays() == []


def test_keyboard_interrupt_in_the_parent_stops_every_worker(inputs):
    def interrupt(found: int) -> None:  # ^C arriving while the fit runs
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _fit(inputs, 2, count=50, progress=interrupt)
    if Path("/proc").is_dir():
        assert _strays() == []


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_workers_must_be_a_positive_integer(inputs, workers):
    with pytest.raises(ArgumentError, match=r"workers: expected an integer >= 1, got"):
        _fit(inputs, workers)


def test_one_worker_is_the_one_process_fit(inputs):
    """workers=1 starts no process and keeps the single stream of earlier versions."""
    from exgrasp.hands.fit import fit_hand_grasps

    rf, family, hand, obj = inputs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = fit_hand_grasps(family, rf.regions, hand, obj, 2, seed=SEED, max_tries=TRIES)
    one = _fit(inputs, 1, count=2)
    assert (one.tried, one.rejected) == (ref.tried, ref.rejected)
    assert [g.wrist for g in one.grasps] == [g.wrist for g in ref.grasps]
    assert "workers" not in one.timings


def test_cli_hand_fit_with_two_workers(tmp_path, capsys, cylinder_regions, two):
    """``--workers 2``: the same grasps as the Python call with the same seed and tries."""
    import json

    from exgrasp.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["-q", "hand", "fit", str(cylinder_regions), "--hand", "builtin:exhand", "--count",
              str(K), "--tries", str(TRIES), "--seed", str(SEED), "--workers", "2",
              "--no-simulate", "--out", str(tmp_path / "fit")])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    summary = json.loads(out)
    doc = json.loads((tmp_path / "fit" / "handgrasps.json").read_text())
    assert (summary["found"], summary["tried"], summary["rejected"]) == (K, two.tried, two.rejected)
    assert doc["summary"]["timings"]["workers"] == 2
    for entry, g in zip(doc["grasps"], two.grasps, strict=True):
        np.testing.assert_allclose(entry["wrist"]["position"], g.wrist.position, rtol=0, atol=1e-12)
    with pytest.raises(SystemExit) as exc:
        main(["hand", "fit", str(cylinder_regions), "--hand", "builtin:exhand", "--workers", "0",
              "--out", str(tmp_path / "fit0")])
    assert exc.value.code == 2
    assert "--workers" in capsys.readouterr().err

"""The simulated check: a grasp that trivially holds, one that trivially fails."""

from __future__ import annotations

import warnings

from exgrasp.mesh.builtin import builtin_object


def _simulate(*args, **kwargs):
    from exgrasp.hands.simulate import simulate_grasp

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_grasp(*args, **kwargs)


def test_power_grasp_of_the_cylinder_holds_in_every_direction(exhand, cylinder_example):
    r = _simulate(exhand, builtin_object("cylinder"), cylinder_example.wrist,
                  cylinder_example.joints)
    assert r["success"]
    for v in r["directions"].values():
        assert v["held"] and v["shift"] < 0.05 and v["turn"] < 15.0
    assert r["protocol"]["mass"] == 0.1 and r["protocol"]["force_per_mass"] == 10.0
    assert r["protocol"]["friction"][:2] == (0.6, 0.02)


def test_open_hand_away_from_the_object_fails(exhand):
    from exgrasp.hands.scene import Pose

    r = _simulate(exhand, builtin_object("cylinder"), Pose((0.3, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
                  {})
    assert not r["success"]
    # nothing holds the object: a 1 N push on 0.1 kg moves it 5 m in 1 s
    far = [v for v in r["directions"].values() if v["shift"] > 1.0]
    assert len(far) >= 5


def test_without_friction_the_fingertip_grasp_slips(exhand):
    """The same fingertip grasp of the box that holds with mu = 0.6 lets go with mu = 0.01 (the
    side faces are vertical: only friction carries a force along them)."""
    from dataclasses import replace

    from exgrasp.hands.app import builtin_hand_example
    from exgrasp.hands.simulate import Protocol

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ex, _ = builtin_hand_example("exhand-box-fingertip")
    box = builtin_object("box")
    held = _simulate(exhand, box, ex.wrist, ex.joints)
    slick = _simulate(exhand, box, ex.wrist, ex.joints,
                      replace(Protocol(), friction=(0.01, 0.0, 0.0)))
    assert held["success"]
    assert not slick["success"]

"""The built-in hand (:mod:`exgrasp.hands.builtin`): the MJCF compiles to the documented hand."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.hands.builtin import BUILTIN_HANDS, HandParameters, builtin_hand_xml

mujoco = pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

FINGERS = ("index", "middle", "ring")


def _model(params: HandParameters | None = None):
    return mujoco.MjModel.from_xml_string(builtin_hand_xml("exhand", params))


def test_joints_and_ranges_are_the_documented_ones() -> None:
    m = _model()
    names = [m.joint(j).name for j in range(m.njnt)]
    want = [f"{f}_{j}" for f in FINGERS for j in ("abd", "mcp", "pip", "dip")]
    want += ["thumb_abd", "thumb_mcp", "thumb_pip", "thumb_dip"]
    assert names == want and m.njnt == 16
    for j, name in enumerate(names):
        lo, hi = m.jnt_range[j]
        if name.endswith("_abd"):
            assert_allclose([lo, hi], [-0.5, 0.5] if name.startswith("thumb") else [-0.3, 0.3], rtol=0)
            assert_allclose(m.jnt_axis[j], [0, 0, 1], rtol=0)
        else:
            assert_allclose([lo, hi], [0.0, 1.6], rtol=0)
            assert_allclose(m.jnt_axis[j], [-1, 0, 0] if name.startswith("thumb") else [1, 0, 0], rtol=0)


def test_palm_box_and_finger_bases_where_documented() -> None:
    p = HandParameters()
    m = _model()
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    palm = m.geom("palm_geom")
    assert_allclose(palm.size, p.palm_half, rtol=1e-12)
    for f, x in zip(FINGERS, p.finger_x, strict=True):
        assert_allclose(d.xpos[m.body(f"{f}_base").id], [x, p.palm_half[1], 0], atol=1e-12)
    assert_allclose(d.xpos[m.body("thumb_base").id], [p.thumb_x, -p.palm_half[1], 0], atol=1e-12)
    # at rest the fingers point along +y, the thumb along -y
    tip = d.xpos[m.body("index_distal").id]
    assert_allclose(tip[1], p.palm_half[1] + sum(p.finger_links[:2]), rtol=1e-12)


def test_closing_moves_the_fingertips_toward_the_palm_side() -> None:
    """Positive mcp/pip/dip close toward +z for the fingers and for the thumb (it opposes them)."""
    m = _model()
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    rest = {b: d.xpos[m.body(b).id].copy() for b in ("index_distal", "thumb_distal")}
    for j in range(m.njnt):
        if not m.joint(j).name.endswith("_abd"):
            d.qpos[m.jnt_qposadr[j]] = 0.8
    mujoco.mj_kinematics(m, d)
    for b, before in rest.items():
        assert d.xpos[m.body(b).id][2] > before[2] + 0.01


def test_parameters_change_the_geometry_and_unknown_names_raise() -> None:
    thick = _model(HandParameters(finger_radius=0.012))
    assert_allclose(thick.geom("index_proximal_geom").size[0], 0.012, rtol=1e-12)
    assert BUILTIN_HANDS == ("exhand",)
    with pytest.raises(KeyError):
        builtin_hand_xml("robohand")
    # inertia from geometry and density: the palm box's mass
    p = HandParameters()
    palm_mass = p.density * 8 * np.prod(p.palm_half)
    m = _model()
    assert_allclose(m.body_mass[m.body("palm").id], palm_mass, rtol=1e-9)  # the box alone

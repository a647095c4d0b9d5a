"""Loading hands: the built-in MJCF, the Allegro URDF (no inertials), bad files."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.hands.model import hand_info, load_hand
from exgrasp.tol import LIMITS

from .conftest import ALLEGRO


def test_builtin_hand_has_palm_three_fingers_and_thumb(exhand):
    assert exhand.root == "palm"
    assert len(exhand.joints) == 16
    for f in ("index", "middle", "ring", "thumb"):
        assert {f"{f}_abd", f"{f}_mcp", f"{f}_pip", f"{f}_dip"} <= set(exhand.joint_names)
        assert f"{f}_distal" in exhand.links
    assert "palm" in exhand.links
    info = hand_info(exhand)
    assert {g for link in info["links"] for g in link["geoms"]} == {"box", "capsule", "sphere"}
    assert np.all(exhand.lower < exhand.upper)


def test_allegro_urdf_without_inertials_warns_and_bounds_masses():
    import mujoco

    with pytest.warns(ExgraspWarning, match=r"21 of 21 URDF links have no <inertial>"):
        hand = load_hand(str(ALLEGRO))
    assert len(hand.joints) == 16
    assert hand.root == "base_link"
    assert "link_3.0_tip" in hand.links  # the fingertip spheres stay their own links
    model = hand.spec().compile()
    assert model.body_mass[1:].min() >= LIMITS.link_mass * (1 - 1e-9)
    assert isinstance(model, mujoco.MjModel)
    lo, hi = hand.joints[1].range  # joint_1.0 of the URDF: -0.196 .. 1.61
    np.testing.assert_allclose([lo, hi], [-0.196, 1.61], atol=1e-9)


def _urdf(tmp_path, inertial_on_first: bool, joint: bool = True):
    inertial = ('<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" '
                'ixy="0" ixz="0" iyz="0"/></inertial>')
    text = f"""<robot name="t">
  <link name="base">{inertial if inertial_on_first else ""}
    <collision><geometry><box size="0.04 0.04 0.02"/></geometry></collision></link>
  <link name="finger"><collision><geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision><visual><geometry><mesh filename="missing_visual.stl"/></geometry></visual></link>
  {'<joint name="j" type="revolute"><parent link="base"/><child link="finger"/>'
   '<origin xyz="0 0 0.04"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>'
   '</joint>' if joint else
   '<joint name="j" type="fixed"><parent link="base"/><child link="finger"/></joint>'}
</robot>"""
    p = tmp_path / "t.urdf"
    p.write_text(text)
    return p


def test_urdf_partly_without_inertials_and_missing_visual_mesh(tmp_path):
    p = _urdf(tmp_path, inertial_on_first=True)
    with pytest.warns(ExgraspWarning, match=r"1 of 2 URDF links have no <inertial>"):
        hand = load_hand(str(p))
    assert hand.joint_names == ("j",)
    assert hand.links == ("base", "finger")
    model = hand.spec().compile()
    base = [model.body(i).name for i in range(model.nbody)].index("base")
    np.testing.assert_allclose(model.body_mass[base], 0.1, rtol=1e-9)


def test_urdf_with_all_inertials_does_not_warn(tmp_path):
    p = _urdf(tmp_path, inertial_on_first=True)
    text = p.read_text().replace('<link name="finger">', '<link name="finger"><inertial><mass '
                                 'value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" '
                                 'ixz="0" iyz="0"/></inertial>')
    p.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_hand(str(p))


def test_mjcf_missing_visual_mesh_falls_back_to_collision(tmp_path):
    (tmp_path / "h.xml").write_text("""<mujoco><asset><mesh name="v" file="nowhere.stl"/></asset>
  <worldbody><body name="root"><geom type="box" size="0.02 0.02 0.01"/>
    <body name="f" pos="0 0 0.03"><joint name="j" axis="1 0 0" range="0 1"/>
      <geom type="capsule" size="0.008" fromto="0 0 0 0 0 0.04"/>
      <geom type="mesh" mesh="v" contype="0" conaffinity="0"/></body></body></worldbody></mujoco>""")
    with pytest.warns(ExgraspWarning, match="visual mesh file.*missing.*collision geometry only"):
        hand = load_hand(str(tmp_path / "h.xml"))
    assert hand.links == ("root", "f")


@pytest.mark.parametrize("content,match", [
    (None, "no such file"),
    ("<robot", "cannot read the hand"),
    ("<mujoco><worldbody><body name='a'><geom size='0.01'/></body></worldbody></mujoco>",
     "has no joints"),
])
def test_bad_hand_files(tmp_path, content, match):
    p = tmp_path / "hand.xml"
    if content is not None:
        p.write_text(content)
    with pytest.raises(InputError, match=match):
        load_hand(str(p))


def test_unknown_builtin_hand():
    with pytest.raises(InputError, match="unknown built-in hand.*builtin:exhand"):
        load_hand("builtin:shadow")


@pytest.mark.parametrize("ext", ["obj", "stl"])
def test_mesh_collision_geoms_from_obj_and_stl(tmp_path, ext):
    import trimesh

    trimesh.creation.box(extents=(0.02, 0.02, 0.05)).export(tmp_path / f"finger.{ext}")
    (tmp_path / "h.xml").write_text(f"""<mujoco><asset><mesh name="f" file="finger.{ext}"/></asset>
  <worldbody><body name="root"><geom type="box" size="0.03 0.03 0.01"/>
    <body name="finger" pos="0 0 0.04"><joint name="j" axis="1 0 0" range="0 1.2"/>
      <geom type="mesh" mesh="f"/></body></body></worldbody></mujoco>""")
    hand = load_hand(str(tmp_path / "h.xml"))
    info = hand_info(hand)
    assert {link["name"]: link["geoms"] for link in info["links"]} == {"root": ["box"],
                                                                        "finger": ["mesh"]}
    model = hand.spec().compile()
    np.testing.assert_allclose(model.mesh_vert.max(axis=0) - model.mesh_vert.min(axis=0),
                               [0.02, 0.02, 0.05], atol=1e-6)

"""hand.png (:mod:`exgrasp.hands.picture`): the hand's geoms as triangles, where MuJoCo puts them."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from exgrasp.mesh.builtin import builtin_object

mujoco = pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.hands.picture import hand_link_meshes, hand_triangles, primitive_mesh, render_hand_grasp  # noqa: E402
from exgrasp.hands.scene import Pose  # noqa: E402

UP = Pose((0.0, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize(("kind", "size", "extent"), [
    ("mjGEOM_SPHERE", [0.01, 0, 0], [0.02, 0.02, 0.02]),
    ("mjGEOM_CAPSULE", [0.01, 0.03, 0], [0.02, 0.02, 0.08]),
    ("mjGEOM_CYLINDER", [0.01, 0.03, 0], [0.02, 0.02, 0.06]),
    ("mjGEOM_BOX", [0.01, 0.02, 0.03], [0.02, 0.04, 0.06]),
    ("mjGEOM_ELLIPSOID", [0.01, 0.02, 0.03], [0.02, 0.04, 0.06]),
])
def test_primitive_meshes_have_mujoco_s_sizes(kind, size, extent) -> None:
    """MuJoCo sizes are half sizes; capsules and cylinders run along their own z."""
    mesh = primitive_mesh(getattr(mujoco.mjtGeom, kind), np.array(size, dtype=float), mujoco, None, 0)
    assert isinstance(mesh, trimesh.Trimesh) and mesh.is_watertight
    assert_allclose(mesh.extents, extent, rtol=2e-2)
    assert primitive_mesh(mujoco.mjtGeom.mjGEOM_PLANE, np.ones(3), mujoco, None, 0) is None


def test_link_meshes_follow_the_configuration(exhand) -> None:
    box = builtin_object("box")
    links = dict((name, v) for name, v, _ in hand_link_meshes(exhand, box, UP, {}))
    assert {"palm", "index_distal", "thumb_distal"} <= set(links)
    # the palm box |x| <= 0.04, |y| <= 0.045, |z| <= 0.01 around the wrist
    assert_allclose(links["palm"].min(axis=0), [-0.04, -0.045, 0.19], atol=1e-9)
    assert_allclose(links["palm"].max(axis=0), [0.04, 0.045, 0.21], atol=1e-9)
    closed = dict((name, v) for name, v, _ in hand_link_meshes(exhand, box, UP, {"index_mcp": 1.2}))
    assert_allclose(closed["palm"], links["palm"], rtol=0)  # the wrist did not move
    assert closed["index_distal"][:, 2].mean() > links["index_distal"][:, 2].mean() + 0.02  # closes to +z
    v, f = hand_triangles(exhand, box, UP, {})
    assert len(v) == sum(len(x) for x in links.values()) and f.max() == len(v) - 1


def test_render_hand_grasp_draws_both_views(fitted, cylinder_regions, exhand) -> None:
    _, doc = fitted
    obj = builtin_object("cylinder").translated(-np.asarray(doc["object"]["to_mesh"]))
    img = render_hand_grasp(str(cylinder_regions), exhand, obj, doc["grasps"][0], size=(96, 96))
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[1] >= 2 * 96  # front and back
    sand = np.abs(img.astype(int) - np.array([0.87, 0.75, 0.58]) * 255).max(axis=-1) < 60
    assert sand.sum() > 50  # the hand is in the picture

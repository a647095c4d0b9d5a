"""One contact-wrench formula for 3-D and the plane (core/contact.py, issue 10).

The planar wrenches (planar/model.py, now thin wrappers) are checked against the 3-D
wrenches of the same contacts embedded in the z = 0 plane and projected onto
``(fx, fy, tz)``: the planar friction cone is the 3-D cone cut by the plane, so the
3-D extremes whose force lies in the plane must be the planar extremes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.core.contact import (
    ContactModel,
    contact_wrenches,
    friction_forces,
    moments_of,
    point_wrenches,
    tangent_frame,
)
from exgrasp.errors import InputError
from exgrasp.planar.model import (
    PlanarContactModel,
    planar_contact_forces,
    planar_contact_wrenches,
    planar_tangent,
)

finite = st.floats(-0.2, 0.2, allow_nan=False)


def _sorted_rows(a: np.ndarray) -> np.ndarray:
    return a[np.lexsort(a.T[::-1])]


def _embedded(positions2: np.ndarray, normals2: np.ndarray, com2: np.ndarray):
    z = np.zeros((len(positions2), 1))
    return np.hstack([positions2, z]), np.hstack([normals2, z]), np.append(com2, 0.0)


@settings(max_examples=60, deadline=None)
@given(angle=st.floats(0.0, 2 * math.pi), px=finite, py=finite, cx=finite, cy=finite,
       mu=st.floats(0.01, 2.0), scale=st.floats(0.01, 2.0), quarter=st.integers(1, 4))
def test_planar_wrenches_are_the_3d_wrenches_in_the_plane(angle, px, py, cx, cy, mu, scale, quarter):
    normal2 = np.array([[math.cos(angle), math.sin(angle)]])
    pos2 = np.array([[px, py]])
    com2 = np.array([cx, cy])
    planar = planar_contact_wrenches(pos2, normal2, PlanarContactModel("hard", mu), com2, scale, 3)[0]
    # a pyramid with a multiple of 4 edges has two edges in the plane (theta = 90, 270 deg;
    # with mu > 0 the others leave it)
    pos3, nor3, com3 = _embedded(pos2, normal2, com2)
    spatial = contact_wrenches(pos3, nor3, ContactModel("hard", mu, 4 * quarter), com3, scale)[0]
    in_plane = spatial[np.abs(spatial[:, 2]) <= 1e-12 * (1 + mu)]
    assert in_plane.shape == (2, 6)
    assert_allclose(in_plane[:, 3:5], 0.0, atol=1e-12)  # no torque out of the plane
    assert_allclose(_sorted_rows(in_plane[:, [0, 1, 5]]), _sorted_rows(planar), atol=1e-12)
    forces_only = planar_contact_wrenches(pos2, normal2, PlanarContactModel("hard", mu), com2, scale, 2)[0]
    assert_allclose(_sorted_rows(in_plane[:, :2]), _sorted_rows(forces_only), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(0.0, 2 * math.pi), px=finite, py=finite, cx=finite, cy=finite,
       scale=st.floats(0.01, 2.0))
def test_frictionless_planar_wrench_is_the_3d_one_projected(angle, px, py, cx, cy, scale):
    normal2 = np.array([[math.cos(angle), math.sin(angle)]])
    pos2, com2 = np.array([[px, py]]), np.array([cx, cy])
    planar = planar_contact_wrenches(pos2, normal2, PlanarContactModel("frictionless"), com2, scale)
    pos3, nor3, com3 = _embedded(pos2, normal2, com2)
    spatial = contact_wrenches(pos3, nor3, ContactModel("frictionless", 0.0, 1), com3, scale)
    assert planar.shape == (1, 1, 3) and spatial.shape == (1, 1, 6)
    assert_allclose(spatial[0, 0, [2, 3, 4]], 0.0, atol=1e-15)
    assert_allclose(planar[0, 0], spatial[0, 0, [0, 1, 5]], atol=1e-15)


@pytest.mark.parametrize("dim", [2, 3])
def test_tangent_frame_is_orthonormal_and_tangent(dim):
    rng = np.random.default_rng(5)
    d = rng.normal(size=(200, dim))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t = tangent_frame(d)
    assert t.shape == (200, dim - 1, dim)
    gram = np.einsum("sid,sjd->sij", t, t)
    assert_allclose(gram, np.broadcast_to(np.eye(dim - 1), gram.shape), atol=1e-12)
    assert_allclose(np.einsum("sid,sd->si", t, d), 0.0, atol=1e-12)
    full = np.concatenate([d[:, None, :], t], axis=1)
    assert_allclose(np.linalg.det(full), 1.0, rtol=1e-12)  # (d, t...) is right-handed


def test_planar_tangent_is_d_turned_90_degrees():
    assert_allclose(planar_tangent([[1.0, 0.0], [0.0, 1.0]]), [[0.0, 1.0], [-1.0, 0.0]], atol=0)
    with pytest.raises(InputError, match="normals: expected 2 or 3 numbers"):
        tangent_frame(np.ones((2, 4)))


@pytest.mark.parametrize("model", [ContactModel("hard", 0.7, 5), ContactModel("hard", 0.0, 3),
                                   PlanarContactModel("hard", 0.7), PlanarContactModel("hard", 0.0),
                                   ContactModel("frictionless", 0.0, 1),
                                   PlanarContactModel("frictionless")])
def test_friction_forces_have_unit_normal_part_and_lie_on_the_cone(model):
    dim = 2 if isinstance(model, PlanarContactModel) else 3
    rng = np.random.default_rng(2)
    normals = rng.normal(size=(30, dim))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    f = friction_forces(normals, model)
    assert f.shape == (30, model.n_extremes, dim)
    d = -normals
    along = np.einsum("sld,sd->sl", f, d)
    assert_allclose(along, 1.0, rtol=1e-12)
    tangential = np.linalg.norm(f - along[..., None] * d[:, None, :], axis=-1)
    assert_allclose(tangential, model.friction if model.type != "frictionless" else 0.0, atol=1e-12)


def test_planar_forces_wrapper_is_the_generic_one():
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(10, 2))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    m = PlanarContactModel("hard", 0.3)
    assert np.array_equal(planar_contact_forces(normals, m), friction_forces(normals, m))
    # d + mu t then d - mu t, t = d turned +90 degrees
    d = -normals
    t = np.stack([-d[:, 1], d[:, 0]], axis=1)
    assert_allclose(planar_contact_forces(normals, m), np.stack([d + 0.3 * t, d - 0.3 * t], axis=1),
                    atol=1e-15)


def test_moments_of_in_2d_is_the_z_moment_in_3d():
    rng = np.random.default_rng(4)
    r2, f2 = rng.normal(size=(8, 2)), rng.normal(size=(8, 3, 2))
    r3 = np.hstack([r2, np.zeros((8, 1))])
    f3 = np.concatenate([f2, np.zeros((8, 3, 1))], axis=-1)
    m3 = moments_of(r3, f3)
    assert_allclose(m3[..., :2], 0.0, atol=0)
    assert_allclose(moments_of(r2, f2)[..., 0], m3[..., 2], rtol=1e-12, atol=1e-15)


def test_point_wrenches_adds_torsion_and_divides_by_the_scale():
    forces = np.array([[[0.0, 0.0, -1.0]]])
    moments = np.array([[[0.0, 0.0, 0.2]]])
    w = point_wrenches([[1.0, 0.0, 0.0]], forces, (0.0, 0.0, 0.0), 0.5, moments)
    # r x f = (1,0,0) x (0,0,-1) = (0, 1, 0); plus the moment, over 0.5
    assert_allclose(w[0, 0], [0.0, 0.0, -1.0, 0.0, 2.0, 0.4], atol=1e-15)

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.core.contact import (
    ContactModel,
    contact_forces,
    contact_wrenches,
    cross3,
    tangent_basis,
)
from exgrasp.errors import InputError


def test_tangent_basis_rule():
    d = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.95, 0.312, 0.0]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t1, t2 = tangent_basis(d)
    # |d_x| < 0.9 -> a = x; else a = y
    a = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 1.0, 0]])
    expected = np.cross(d, a)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert_allclose(t1, expected, atol=1e-15)
    assert_allclose(t2, np.cross(d, t1), atol=1e-15)
    assert_allclose(np.einsum("ij,ij->i", t1, d), 0, atol=1e-15)
    assert_allclose(np.linalg.norm(t2, axis=1), 1, rtol=1e-15)


@pytest.mark.parametrize("kind,edges,expected", [("frictionless", 1, 1), ("hard", 6, 6),
                                                 ("hard", 3, 3), ("soft", 6, 8)])
def test_extreme_counts_and_unit_normal_force(kind, edges, expected):
    m = ContactModel(kind, 0.7, edges, torsion=0.02)
    n = np.array([[0.0, 0.6, 0.8]])
    f, mom = contact_forces(n, m)
    assert f.shape == (1, expected, 3) and m.n_extremes == expected
    assert_allclose(f[0] @ -n[0], 1.0, rtol=1e-14)  # unit normal force along d = -normal
    if kind == "hard":
        tang = f[0] - (f[0] @ -n[0])[:, None] * -n[0]
        assert_allclose(np.linalg.norm(tang, axis=1), 0.7, rtol=1e-14)
    if kind == "soft":
        assert_allclose(mom[0, -2], 0.02 * -n[0], atol=1e-15)
        assert_allclose(mom[0, -1], -0.02 * -n[0], atol=1e-15)


def test_wrench_formula():
    m = ContactModel("hard", 0.5, 4)
    p = np.array([[0.3, 0.1, -0.2]])
    n = np.array([[0.0, 0.0, 1.0]])
    com = np.array([0.1, 0.0, 0.0])
    w = contact_wrenches(p, n, m, com, torque_scale=0.5)
    f, _ = contact_forces(n, m)
    assert_allclose(w[0, :, :3], f[0], atol=0)
    assert_allclose(w[0, :, 3:], np.cross(p[0] - com, f[0]) / 0.5, rtol=1e-14)
    # first edge: d + mu t1 with d = -z, a = x: t1 = normalize(d x x) = -y
    assert_allclose(f[0, 0], [0.0, -0.5, -1.0], atol=1e-15)


@pytest.mark.parametrize("kwargs", [dict(type="hard", friction=-0.1), dict(type="hard", edges=2),
                                    dict(type="sticky"), dict(type="hard", friction=float("nan"))])
def test_bad_models(kwargs):
    with pytest.raises(InputError):
        ContactModel(**kwargs)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([((5, 3), (5, 3)), ((4, 1, 3), (4, 6, 3)),
                                                  ((3,), (7, 3)), ((2, 5, 3), (5, 3))]))
def test_cross3_is_numpys_cross_bit_for_bit(seed, shapes):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=shapes[0]) * 10.0 ** rng.integers(-8, 8), rng.normal(size=shapes[1])
    np.testing.assert_array_equal(cross3(a, b), np.cross(a, b))

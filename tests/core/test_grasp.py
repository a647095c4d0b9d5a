"""Grasps and their wrench extremes G (eq. 3), checked against wrenches written out by hand."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp, frozen, stack_extremes

FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
HARD = ContactModel("hard", 0.5, 6)


def _random_grasp(seed: int, model: ContactModel = HARD, n: int = 4) -> Grasp:
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return Grasp(rng.normal(size=(n, 3)), normals, (model,) * n, rng.normal(size=3), 0.7)


def test_frictionless_extreme_is_the_inward_push_and_its_torque() -> None:
    """One extreme per contact: force d = -normal, torque (p - com) x d / torque_scale."""
    p = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    com = np.array([0.0, 0.0, 0.05])
    g = Grasp(p, n, (FRICTIONLESS,), com, torque_scale=0.5)
    w, contact, extreme = g.extremes()
    assert w.shape == (2, 6) and contact.tolist() == [0, 1] and extreme.tolist() == [0, 0]
    for i in range(2):
        d = -n[i]
        assert_allclose(w[i, :3], d, atol=1e-15)
        assert_allclose(w[i, 3:], np.cross(p[i] - com, d) / 0.5, atol=1e-15)


def test_hard_contact_extremes_lie_on_the_friction_cone_edge() -> None:
    """Each of the L extremes: unit normal force along d, tangential part of length mu."""
    g = _random_grasp(3)
    for k in range(g.n_contacts):
        y = g.contact_extremes(k)
        assert y.shape == (HARD.edges, 6)
        d = -g.normals[k]
        f = y[:, :3]
        assert_allclose(f @ d, 1.0, rtol=1e-12)
        tangential = f - np.outer(f @ d, d)
        assert_allclose(np.linalg.norm(tangential, axis=1), HARD.friction, rtol=1e-12)
        torque = np.cross(g.positions[k] - g.center_of_mass, f) / g.torque_scale
        assert_allclose(y[:, 3:], torque, atol=1e-12)


def test_extremes_are_the_contacts_blocks_in_order() -> None:
    g = _random_grasp(5, n=3)
    w, contact, extreme = g.extremes()
    assert w.shape == (3 * HARD.edges, 6)
    for k in range(3):
        assert_allclose(w[contact == k], g.contact_extremes(k), atol=0)
        assert extreme[contact == k].tolist() == list(range(HARD.edges))


def test_candidate_wrenches_at_the_contact_itself_equal_its_extremes() -> None:
    g = _random_grasp(11)
    for k in range(g.n_contacts):
        y = g.candidate_wrenches(k, g.positions[k : k + 1], g.normals[k : k + 1])
        assert y.shape == (1, HARD.edges, 6)
        assert_allclose(y[0], g.contact_extremes(k), atol=1e-15)


def test_translation_moves_nothing_in_wrench_space() -> None:
    g = _random_grasp(13)
    moved = g.translated([1.0, -2.0, 0.5])
    assert_allclose(moved.positions, g.positions + [1.0, -2.0, 0.5], atol=1e-15)
    assert_allclose(moved.extremes()[0], g.extremes()[0], atol=1e-12)


def test_with_contacts_keeps_models_centre_and_scale() -> None:
    g = _random_grasp(17, n=2)
    h = g.with_contacts(g.positions[::-1], g.normals[::-1])
    assert h.models == g.models and h.torque_scale == g.torque_scale
    assert_allclose(h.center_of_mass, g.center_of_mass, atol=0)
    assert_allclose(h.extremes()[0][: HARD.edges], g.contact_extremes(1), atol=0)


def test_one_model_is_shared_by_every_contact() -> None:
    g = Grasp(np.zeros((3, 3)), np.tile([0.0, 0.0, 1.0], (3, 1)), (HARD,))
    assert g.models == (HARD, HARD, HARD) and g.n_contacts == 3


def test_arrays_are_read_only_copies() -> None:
    positions = np.zeros((2, 3))
    g = Grasp(positions, np.tile([1.0, 0.0, 0.0], (2, 1)), (FRICTIONLESS,))
    assert not g.positions.flags.writeable and not g.normals.flags.writeable
    assert not g.center_of_mass.flags.writeable
    assert positions.flags.writeable  # the caller's array is not frozen
    positions[0, 0] = 9.0
    assert g.positions[0, 0] == 0.0
    f = frozen([1, 2, 3, 4, 5, 6], (2, 3))
    assert f.shape == (2, 3) and f.dtype == np.float64 and not f.flags.writeable


def test_extremes_of_mixed_models_equal_each_contacts_own_bit_for_bit() -> None:
    """extremes() computes one batch per model; row by row the same as contact_extremes(n)."""
    rng = np.random.default_rng(23)
    models = (HARD, FRICTIONLESS, ContactModel("soft", 0.3, 5, 0.02), HARD, FRICTIONLESS,
              ContactModel("hard", 0.8, 4))
    normals = rng.normal(size=(6, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    g = Grasp(rng.normal(size=(6, 3)), normals, models, rng.normal(size=3), 0.3)
    w, contact, extreme = g.extremes()
    assert len(w) == sum(m.n_extremes for m in models)
    for k, m in enumerate(models):
        np.testing.assert_array_equal(w[contact == k], g.contact_extremes(k))
        assert extreme[contact == k].tolist() == list(range(m.n_extremes))
    assert contact.dtype == extreme.dtype == np.int64


def test_a_subclass_with_its_own_contact_extremes_is_used_by_extremes() -> None:
    class Shifted(Grasp):
        def contact_extremes(self, n: int) -> np.ndarray:
            return super().contact_extremes(n) + n

    g = _random_grasp(29, n=3)
    s = Shifted(g.positions, g.normals, g.models, g.center_of_mass, g.torque_scale)
    w, contact, _ = s.extremes()
    for k in range(3):
        np.testing.assert_array_equal(w[contact == k], g.contact_extremes(k) + k)


def test_stack_extremes_of_no_blocks_and_of_empty_blocks() -> None:
    w, contact, extreme = stack_extremes([], 6)
    assert w.shape == (0, 6) and contact.shape == extreme.shape == (0,)
    w, contact, extreme = stack_extremes([np.ones((2, 3)), np.zeros((0, 3)), np.ones((1, 3))], 3)
    assert w.shape == (3, 3) and contact.tolist() == [0, 0, 2] and extreme.tolist() == [0, 1, 0]


@pytest.mark.parametrize("model", [HARD, FRICTIONLESS, ContactModel("soft", 0.3, 5, 0.02)])
def test_one_model_extremes_are_the_stacked_contacts_bit_for_bit(model) -> None:
    """A grasp of one model takes its (N, L, 6) block as it is: the same arrays, values and
    dtypes as stacking each contact's own extremes."""
    rng = np.random.default_rng(31)
    normals = rng.normal(size=(7, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    g = Grasp(rng.normal(size=(7, 3)), normals, (model,), rng.normal(size=3), 0.7)
    got = g.extremes()
    want = stack_extremes([g.contact_extremes(n) for n in range(g.n_contacts)], 6)
    for a, b in zip(got, want, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    assert np.array_equal(np.signbit(got[0]), np.signbit(want[0]))  # the signs of zeros too
    one = Grasp(g.positions[:1], g.normals[:1], (model,), g.center_of_mass, 0.7)
    np.testing.assert_array_equal(one.extremes()[0], one.contact_extremes(0))

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from exgrasp.core.contact import (
    COMPILED_MIN,
    ContactModel,
    compiled_wrench_components,
    contact_forces,
    contact_wrenches,
    cross3,
    numpy_wrench_components,
    point_wrenches,
    tangent_basis,
    wrench_components,
)
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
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


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit (the sign of zero included; NaN where both are NaN)."""
    return a.shape == b.shape and bool(np.all((a.view(np.uint64) == b.view(np.uint64))
                                              | (np.isnan(a) & np.isnan(b))))


MODELS = [ContactModel("hard", 0.5, 6), ContactModel("hard", 1.0, 3), ContactModel("hard", 0.0, 4),
          ContactModel("soft", 0.7, 5, torsion=0.01), ContactModel("soft", 0.3, 8, torsion=0.0),
          ContactModel("frictionless", 0.0, 1)]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.type}-{m.edges}")
def test_contact_wrenches_are_point_wrenches_of_contact_forces_bit_for_bit(seed, model):
    """The component-major computation against the 3-vector formulas it replaces, on normals
    that hit both tangent rules, axis-aligned ones with signed zeros, and a zero normal."""
    rng = np.random.default_rng(seed)
    s = 700
    n = rng.normal(size=(s, 3))
    n[:100] = np.round(n[:100])  # axis-aligned and zero components
    n[100:200, 0] = 0.0
    n[200:300, 0] = rng.choice([-1.0, 1.0], 100) * rng.uniform(0.85, 0.95, 100)  # near |d_x| 0.9
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    zero = n == 0
    n[zero] = rng.choice([0.0, -0.0], size=int(zero.sum()))
    p = rng.normal(size=(s, 3)) * 0.1
    com = rng.normal(size=3) * 0.05
    for scale in (1.0, 0.05):
        with np.errstate(invalid="ignore", divide="ignore"):  # the zero normals give NaN
            forces, moments = contact_forces(n, model)
            want = point_wrenches(p, forces, com, scale, moments)
            got = contact_wrenches(p, n, model, com, scale)
            major = wrench_components(p, n, model, com, scale)
        assert got.flags.c_contiguous and major.flags.c_contiguous
        assert _bits_equal(got, want)
        assert _bits_equal(major, np.ascontiguousarray(np.transpose(want, (2, 1, 0))))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(MODELS), st.integers(1, 30))
def test_wrench_components_equal_the_formulas_on_any_unit_normals(seed, model, s):
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(s, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = rng.uniform(-1.0, 1.0, size=(s, 3))
    forces, moments = contact_forces(n, model)
    want = point_wrenches(p, forces, (0.1, -0.2, 0.3), 0.5, moments)
    got = wrench_components(p, n, model, (0.1, -0.2, 0.3), 0.5)
    assert _bits_equal(got, np.ascontiguousarray(np.transpose(want, (2, 1, 0))))


def test_contact_wrenches_name_positions_and_normals_of_the_wrong_shape():
    m = ContactModel("hard", 0.5, 6)
    with pytest.raises(ValueError, match=r"positions and normals: expected \(S, 3\) each, got "
                                         r"shapes \(6, 2\) and \(6, 2\)"):
        contact_wrenches(np.zeros((6, 2)), np.ones((6, 2)), m)
    with pytest.raises(ValueError, match=r"shapes \(4, 3\) and \(3, 3\)"):
        wrench_components(np.zeros((4, 3)), np.eye(3), m)
    # one contact's position may come as a flat 3-vector, as before
    assert contact_wrenches(np.zeros(3), np.eye(3)[:1], m).shape == (1, 6, 6)


# ------------------------------------------------------------- the compiled loop (issue 14)


def _odd_normals(rng: np.random.Generator, s: int) -> np.ndarray:
    """Unit normals with axis-aligned rows and signed zeros, both tangent rules, |d_x| = 0.9."""
    n = rng.normal(size=(s, 3))
    n[: s // 5] = np.round(n[: s // 5])
    n[s // 5 : 2 * s // 5, 0] = rng.choice([-0.9, 0.9, -0.9000000000000001, 0.8999999999999999],
                                           2 * s // 5 - s // 5)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    zero = n == 0
    n[zero] = rng.choice([0.0, -0.0], size=int(zero.sum()))
    return n


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra): the "
                    "compiled wrench loop cannot run; the numpy one is tested above")
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(MODELS), st.integers(1, 200),
       st.sampled_from([1.0, 0.05, 3.0, 0.0]))
def test_compiled_wrench_components_are_the_numpy_ones_bit_for_bit(seed, model, s, scale):
    """Random positions, unit normals with signed zeros and both tangent rules, every model
    kind, torque scales 1 (no division), others and 0 (numpy's x / 0); zero normals too."""
    rng = np.random.default_rng(seed)
    n = _odd_normals(rng, s)
    if s > 3 and seed % 3 == 0:
        n[rng.integers(s)] = rng.choice([0.0, -0.0], 3)  # a zero normal: numpy's 0 / 0
    p = rng.normal(size=(s, 3)) * 0.1
    p[rng.random(s) < 0.1] = 0.0
    com = rng.normal(size=3) * 0.05 if seed % 2 else np.zeros(3)
    with np.errstate(invalid="ignore", divide="ignore"):
        want = numpy_wrench_components(p, n, model, com, scale)
        got = compiled_wrench_components(p, n, model, com, scale)
    assert got.flags.c_contiguous and got.shape == (6, model.n_extremes, s)
    assert _bits_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra): "
                    "wrench_components has only its numpy path")
def test_wrench_components_take_the_compiled_loop_from_compiled_min_candidates(monkeypatch):
    """Below COMPILED_MIN, or with the kernel off, numpy; from it, the loop; same numbers."""
    import exgrasp.core.contact as contact

    calls = []
    real = contact.compiled_wrench_components
    monkeypatch.setattr(contact, "compiled_wrench_components",
                        lambda *a: calls.append(len(a[1])) or real(*a))
    rng = np.random.default_rng(3)
    m = ContactModel("soft", 0.5, 6, torsion=0.02)
    for s in (COMPILED_MIN - 1, COMPILED_MIN, 3000):
        n = _odd_normals(rng, s)
        p = rng.normal(size=(s, 3))
        with use_kernel(True), np.errstate(invalid="ignore"):  # rounded to zero normals
            on = wrench_components(p, n, m, (0.0, 0.1, 0.0), 0.2)
        with use_kernel(False), np.errstate(invalid="ignore"):
            off = wrench_components(p, n, m, (0.0, 0.1, 0.0), 0.2)
        assert _bits_equal(on, off)
    assert calls == [COMPILED_MIN, 3000]

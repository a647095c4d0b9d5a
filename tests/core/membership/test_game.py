"""The matrix games of the membership engine: HiGHS margins and the batched simplex bounds (eqs. 30-34)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from exgrasp.core.membership.game import game_bounds, lp_margins

BAND = 1e-9  # decisions are compared with HiGHS outside this band around the threshold


def _random_games(rng, b, big_l, r, near_zero=False):
    a = rng.normal(size=(b, big_l, r)) + 0.3
    if near_zero:  # shift each game so its value sits just off zero
        a -= lp_margins(a)[:, None, None]
        a += rng.choice([-1.0, 1.0], size=b)[:, None, None] * 10 ** rng.uniform(-8, -3, size=b)[
            :, None, None]
    return a


@pytest.mark.parametrize("shape", [(300, 6, 40), (200, 4, 120), (100, 8, 30), (50, 6, 300)])
@pytest.mark.parametrize("near_zero", [False, True])
def test_game_bounds_bracket_the_lp_value(shape, near_zero):
    rng = np.random.default_rng(hash((shape, near_zero)) % 2**32)
    a = _random_games(rng, *shape, near_zero=near_zero)
    value = lp_margins(a)  # HiGHS, re-certified: a lower bound within its tolerance
    lo, up = game_bounds(a)
    assert np.all(lo <= value + 1e-9)  # tolerance: HiGHS feasibility
    assert np.all(up >= value - 1e-9)
    # every game is decided, and the same way as the LP outside a 1e-9 band
    decided = (lo >= 0) | (up < 0)
    clear = np.abs(value) > BAND
    assert decided[clear].all()
    assert np.all((lo >= 0)[clear] == (value >= 0)[clear])


def test_game_bounds_single_extreme_is_exact():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 1, 20))
    lo, up = game_bounds(a)
    np.testing.assert_allclose(lo, a[:, 0].min(axis=1), rtol=0, atol=0)
    assert np.all(up >= lo)


def _two_extreme_value(a: np.ndarray) -> float:
    """``max_{alpha in [0, 1]} min_h (alpha a_0 + (1 - alpha) a_1)_h`` exactly, by enumeration.

    The objective is a concave piecewise-linear function of ``alpha``: its maximum is at
    an end of [0, 1] or where two of the lines cross. Shares nothing with the LP code.
    """
    d = a[0] - a[1]  # line h: a_1h + alpha d_h
    alphas = [0.0, 1.0]
    for i in range(len(d)):
        for j in range(i + 1, len(d)):
            if d[i] != d[j]:
                t = (a[1, j] - a[1, i]) / (d[i] - d[j])
                if 0.0 <= t <= 1.0:
                    alphas.append(t)
    return max(float(np.min(a[1] + t * d)) for t in alphas)


@pytest.mark.parametrize("seed", range(4))
def test_two_extreme_games_equal_the_enumerated_value(seed):
    rng = np.random.default_rng(100 + seed)
    a = rng.normal(size=(60, 2, int(rng.integers(2, 15))))
    exact = np.array([_two_extreme_value(g) for g in a])
    # HiGHS's certified margin is a lower bound, and within its tolerance of the value
    margin = lp_margins(a)
    assert np.all(margin <= exact + 1e-12)  # tolerance: one re-evaluated dot product
    np.testing.assert_allclose(margin, exact, rtol=0, atol=1e-7)
    lo, up = game_bounds(a)
    assert np.all(lo <= exact + 1e-12) and np.all(up >= exact - 1e-12)
    # the bounds decide each game with the sign of its exact value
    clear = np.abs(exact) > BAND
    assert np.all((lo >= 0)[clear] == (exact >= 0)[clear])
    assert np.all(((lo >= 0) | (up < 0))[clear])


@given(st.integers(0, 2**32 - 1), st.integers(1, 7), st.integers(1, 40),
       st.floats(-3.0, 3.0), st.floats(0.1, 10.0))
def test_game_value_moves_with_a_shift_and_a_scale(seed, big_l, r, shift, scale):
    """``v(s A + c) = s v(A) + c`` for s > 0: the bounds and HiGHS follow (tolerance 1e-7 s)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(5, big_l, r))
    base = lp_margins(a)
    moved = lp_margins(scale * a + shift)
    np.testing.assert_allclose(moved, scale * base + shift, rtol=0, atol=1e-7 * (scale + abs(shift)))
    lo, up = game_bounds(scale * a + shift)
    assert np.all(lo <= moved + 1e-7 * (scale + abs(shift)))
    assert np.all(up >= moved - 1e-7 * (scale + abs(shift)))


def test_game_value_is_at_least_the_best_extreme_and_at_most_the_best_column():
    """Pure strategies bound the value: ``max_j min_h A_jh <= v <= min_h max_j A_jh``."""
    rng = np.random.default_rng(8)
    a = rng.normal(size=(200, 5, 25))
    value = lp_margins(a)
    assert np.all(value >= a.min(axis=2).max(axis=1) - 1e-9)
    assert np.all(value <= a.max(axis=1).min(axis=1) + 1e-9)
    lo, up = game_bounds(a)
    assert np.all(lo >= a.min(axis=2).max(axis=1) - 1e-12)  # never worse than the best vertex
    assert np.all(up <= a.max(axis=1).min(axis=1) + 1e-12)  # never worse than the best column


def test_a_dominating_column_mixture_is_found():
    """Two extremes, two constraints crossing at alpha = 1/4: value 0.5 exactly (known value)."""
    a = np.array([[[2.0, 0.0], [0.0, 2.0 / 3.0]]])  # v = max_a min(2a, (1 - a) 2/3) at a = 1/4
    np.testing.assert_allclose(lp_margins(a), [0.5], rtol=1e-9)
    lo, up = game_bounds(a)
    assert lo[0] <= 0.5 + 1e-12 <= up[0] + 2e-12
    assert lo[0] >= 0  # decided: a member at threshold 0


def test_game_bounds_of_no_games():
    lo, up = game_bounds(np.zeros((0, 3, 4)))
    assert lo.shape == up.shape == (0,)


def test_lp_margins_solver_failure_is_an_error_not_a_rejection(monkeypatch):
    """No sentinels: a HiGHS failure used to come back as margins of -inf (every
    candidate rejected, and ``Family.margin`` reporting -inf)."""
    from types import SimpleNamespace

    import exgrasp.core.membership.game as game
    from exgrasp.errors import SolverError

    monkeypatch.setattr(game, "linprog", lambda *a, **k: SimpleNamespace(
        x=None, status=4, message="Numerical difficulties encountered"))
    blocks = np.random.default_rng(0).normal(size=(3, 4, 5))
    with pytest.raises(SolverError, match=r"lp_margins: HiGHS failed .*status 4"):
        lp_margins(blocks)

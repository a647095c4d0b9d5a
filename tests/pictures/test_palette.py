"""Region colours (:mod:`exgrasp.pictures.palette`)."""

from __future__ import annotations

import numpy as np
import pytest

from exgrasp.errors import InputError
from exgrasp.pictures.palette import OBJECT_COLOR, OKABE_ITO, TOL_MUTED, palette, to_hex


def test_palette_is_okabe_ito_up_to_seven_and_distinct_beyond():
    np.testing.assert_allclose(palette(3)[0], [0xE6 / 255, 0x9F / 255, 0x00], atol=1e-12)
    assert len(OKABE_ITO) == 7 and palette(7).shape == (7, 3)
    for n, apart in ((8, 0.08), (12, 0.08), (17, 0.08), (30, 0.03)):
        p = palette(n)
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 9
        assert d.min() > apart, f"{n} colours: two closer than {apart} in RGB"
        # none is the object's grey
        assert np.all(p.max(1) - p.min(1) > 0.15)


def test_to_hex_known_values_and_clipping() -> None:
    assert to_hex([1.0, 0.0, 0.5]) == "#FF0080"
    assert to_hex([2.0, -1.0, 0.0, 0.3]) == "#FF0000"  # clipped to [0, 1]; alpha ignored
    assert [to_hex(c) for c in palette(7)] == list(OKABE_ITO)  # the scheme, exactly
    assert to_hex(OBJECT_COLOR) == "#CCCCCC"


@pytest.mark.parametrize("n", [0, 1, 9, 17, 18, 40])
def test_palette_shape_range_and_no_repeats(n: int) -> None:
    p = palette(n)
    assert p.shape == (n, 3) and ((p >= 0) & (p <= 1)).all()
    assert len({to_hex(c) for c in p}) == n
    if n >= 9:
        assert [to_hex(c) for c in p[:9]] == list(TOL_MUTED)


def test_negative_count_is_refused() -> None:
    with pytest.raises(InputError, match=r"^palette: expected a count >= 0, got -1$"):
        palette(-1)

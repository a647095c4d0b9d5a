"""Region colours (:mod:`exgrasp.pictures.palette`)."""

from __future__ import annotations

import numpy as np

from exgrasp.pictures.palette import OKABE_ITO, palette


def test_palette_is_okabe_ito_up_to_seven_and_distinct_beyond():
    np.testing.assert_allclose(palette(3)[0], [0xE6 / 255, 0x9F / 255, 0x00], atol=1e-12)
    assert len(OKABE_ITO) == 7 and palette(7).shape == (7, 3)
    for n, apart in ((8, 0.08), (12, 0.08), (17, 0.08), (30, 0.03)):
        p = palette(n)
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 9
        assert d.min() > apart, f"{n} colours: two closer than {apart} in RGB"
        # none is the object's grey
        assert np.all(p.max(1) - p.min(1) > 0.15)

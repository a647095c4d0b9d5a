"""Colours of the pictures: one per contact region, colour-vision safe, and the object's grey."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

# --------------------------------------------------------------------------- palette

#: Okabe & Ito (2008) without black: 7 colours distinct for the common colour-vision deficiencies.
OKABE_ITO: tuple[str, ...] = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00",
                              "#CC79A7")
#: Paul Tol's 'muted' qualitative scheme (9 colours, without its pale grey for bad data).
TOL_MUTED: tuple[str, ...] = ("#CC6677", "#332288", "#DDCC77", "#117733", "#88CCEE", "#882255",
                              "#44AA99", "#999933", "#AA4499")
#: Past 9: colours from Paul Tol's 'vibrant' and 'light' schemes chosen to stay apart from
#: the muted ones (orange, pear, blue, magenta, pink, brown, red, grey-blue).
TOL_EXTRA: tuple[str, ...] = ("#EE7733", "#BBCC33", "#0077BB", "#EE3377", "#FFAABB", "#663300",
                              "#CC3311", "#77AADD")

OBJECT_COLOR = (0.80, 0.80, 0.80)
BACKGROUND = (1.0, 1.0, 1.0)


def _hex(c: str) -> tuple[float, float, float]:
    return tuple(int(c[i:i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]


def palette(n: int) -> NDArray[np.float64]:
    """``n`` colour-blind-safe region colours, RGB in [0, 1], shape (n, 3).

    Up to 7: Okabe-Ito (without black); 8 to 9: Paul Tol's 'muted' scheme; 10 to
    17: muted followed by :data:`TOL_EXTRA`; beyond: golden-angle hues with
    alternating lightness (distinct, but no scheme stays colour-blind safe with
    that many classes: the pictures also label every contact with its index).
    """
    if n < 0:
        raise InputError(f"palette: expected a count >= 0, got {n}")
    if n <= len(OKABE_ITO):
        return np.array([_hex(c) for c in OKABE_ITO[:n]], dtype=np.float64).reshape(n, 3)
    base = [_hex(c) for c in TOL_MUTED + TOL_EXTRA]
    import colorsys

    k = 0
    while len(base) < n:
        hue = (k * 0.381966) % 1.0
        light = (0.42, 0.62, 0.52)[k % 3]
        base.append(colorsys.hls_to_rgb(hue, light, 0.65))
        k += 1
    return np.array(base[:n], dtype=np.float64)


def to_hex(color: ArrayLike) -> str:
    """``#RRGGBB`` for an RGB colour in [0, 1]."""
    c = np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0)
    return "#" + "".join(f"{int(round(v * 255)):02X}" for v in c[:3])

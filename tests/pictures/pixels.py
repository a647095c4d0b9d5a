"""Pixel tests shared by the picture tests: chromaticity, colour masks, grey pixels."""

from __future__ import annotations

import numpy as np


def chroma(img: np.ndarray) -> np.ndarray:
    """Chromaticity r/(r+g+b), g/(r+g+b) of each pixel: unchanged by Lambert shading."""
    f = img.astype(np.float64)
    return f[..., :2] / np.maximum(f.sum(-1, keepdims=True), 1.0)


def near_colour(img: np.ndarray, rgb, tol: float = 0.025) -> np.ndarray:
    """Pixels whose chromaticity is within ``tol`` of ``rgb``'s and that are not grey."""
    c = np.asarray(rgb, dtype=np.float64)
    target = c[:2] / c.sum()
    f = img.astype(np.float64)
    saturated = (f.max(-1) - f.min(-1)) > 30
    return saturated & (np.abs(chroma(img) - target).max(-1) < tol)


def grey(px: np.ndarray) -> bool:
    px = px.astype(int)
    return int(px.max() - px.min()) <= 12

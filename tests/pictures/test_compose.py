"""Composition (:mod:`exgrasp.pictures.compose`): panels in a row, legend swatches, trimming, PNG files."""

from __future__ import annotations

import os
import stat

import numpy as np

from exgrasp.pictures.compose import LegendEntry, compose, save_png, trim_rows
from exgrasp.pictures.render import Rendered


def _panel(h: int, w: int, value: int) -> np.ndarray:
    return np.full((h, w, 3), value, dtype=np.uint8)


def test_panels_side_by_side_under_the_title() -> None:
    a, b = _panel(40, 30, 10), _panel(50, 20, 200)
    img = compose([a, Rendered(b)])
    assert img.dtype == np.uint8 and img.shape == (8 + 50, 50, 3)  # an 8-pixel top margin
    assert (img[:8] == 255).all()
    assert (img[8:48, :30] == 10).all() and (img[8:, 30:] == 200).all()
    assert (img[48:, :30] == 255).all()  # the shorter panel on white
    titled = compose([a, b], title="a title")
    assert titled.shape[1] == 50 and titled.shape[0] > 58
    assert (titled[-50:, 30:] == 200).all()  # the panels sit below the title


def test_legend_swatches_have_the_exact_colours() -> None:
    legend = [LegendEntry((1.0, 0.0, 0.0), "contact 0"), LegendEntry((0.0, 0.5, 1.0), "contact 1")]
    img = compose([_panel(60, 300, 128)], legend=legend, font_size=15)
    assert img.shape[0] > 60
    below = img[60:]
    for e in legend:
        c = np.round(np.asarray(e.color) * 255).astype(np.uint8)
        assert np.all(below == c, axis=-1).sum() >= 100  # the swatch's inside, 15 x 15 less its border


def test_sphere_labels_are_drawn_only_where_visible() -> None:
    xy = np.array([[20.0, 40.0], [60.0, 40.0]])
    hidden = Rendered(_panel(80, 100, 255), xy, np.array([False, False]), np.array([5.0, 5.0]))
    shown = Rendered(_panel(80, 100, 255), xy, np.array([True, False]), np.array([5.0, 5.0]))
    assert (compose([hidden]) == 255).all()
    dark = (compose([shown]) < 100).all(axis=-1)
    assert dark.any()
    assert not dark[:, 55:].any()  # nothing drawn at the hidden sphere
    assert (compose([shown], labels=False) == 255).all()


def test_trim_rows_keeps_a_margin_around_the_content() -> None:
    img = _panel(100, 10, 255)
    img[40:50] = 0
    p = Rendered(img, np.array([[5.0, 45.0]]), np.array([True]), np.array([2.0]))
    (t,) = trim_rows([p], margin=5)
    assert t.image.shape[0] == 20 and (t.image[5:15] == 0).all()
    np.testing.assert_allclose(t.sphere_xy, [[5.0, 10.0]], rtol=0)  # labels move with the rows
    blank = Rendered(_panel(30, 10, 255))
    assert trim_rows([blank])[0].image.shape == (30, 10, 3)  # nothing to trim to


def test_save_png_round_trip_and_mode(tmp_path) -> None:
    from PIL import Image

    img = np.random.default_rng(0).integers(0, 256, size=(7, 9, 3), dtype=np.uint8)
    old = os.umask(0o077)
    try:
        save_png(img, tmp_path / "x.png")
    finally:
        os.umask(old)
    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "x.png")), img)
    assert stat.S_IMODE(os.stat(tmp_path / "x.png").st_mode) == 0o600
    assert [p.name for p in tmp_path.iterdir()] == ["x.png"]  # no temporary left


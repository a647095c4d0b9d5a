"""Text and composition: panels in rows with title, labels and legend (Pillow), and PNG output."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .palette import BACKGROUND
from .render import Rendered

# --------------------------------------------------------------------------- text and composition


def _font(size: int) -> Any:
    from PIL import ImageFont

    for path in ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",):
        if os.path.exists(path):
            try:
                return ImageFont.truetype(path, size)
            except OSError:
                pass
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: bitmap font only
        return ImageFont.load_default()


@dataclass(frozen=True)
class LegendEntry:
    """One legend line: a swatch ``color`` (3,) and its ``text``."""

    color: tuple[float, float, float]
    text: str


def compose(
    panels: Sequence[Rendered | NDArray[np.uint8]],
    *,
    title: str = "",
    captions: Sequence[str] = (),
    legend: Sequence[LegendEntry] = (),
    labels: bool = True,
    label_texts: Sequence[str] = (),
    font_size: int = 15,
) -> NDArray[np.uint8]:
    """Panels side by side under a title, with captions, sphere labels and a legend below.

    Returns an (H, W, 3) uint8 image.
    """
    from PIL import Image, ImageDraw

    imgs = [p.image if isinstance(p, Rendered) else np.asarray(p, dtype=np.uint8) for p in panels]
    pw = sum(i.shape[1] for i in imgs)
    ph = max(i.shape[0] for i in imgs)
    font = _font(font_size)
    small = _font(max(10, font_size - 3))
    measure = ImageDraw.Draw(Image.new("RGB", (8, 8)))

    def text_w(s: str, f: Any) -> int:
        return int(math.ceil(measure.textlength(s, font=f)))

    line_h = int(font_size * 1.45)
    title_lines = _wrap(title, lambda s: text_w(s, font), pw - 20) if title else []
    top = 8 + line_h * len(title_lines) + (4 if title_lines else 0)
    # legend layout: as many columns as fit
    entries = list(legend)
    sw = font_size
    rows: list[list[LegendEntry]] = []
    if entries:
        col_w = max(text_w(e.text, small) for e in entries) + sw + 24
        ncol = max(1, min(len(entries), (pw - 20) // max(col_w, 1)))
        rows = [entries[i:i + ncol] for i in range(0, len(entries), ncol)]
    leg_h = (len(rows) * line_h + 12) if rows else 0
    canvas = Image.new("RGB", (pw, top + ph + leg_h), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for i, line in enumerate(title_lines):
        draw.text((10, 6 + i * line_h), line, fill=(20, 20, 20), font=font)
    x = 0
    for k, img in enumerate(imgs):
        canvas.paste(Image.fromarray(img), (x, top))
        if k < len(captions) and captions[k]:
            draw.text((x + 8, top + 4), captions[k], fill=(90, 90, 90), font=small)
        p = panels[k]
        if labels and isinstance(p, Rendered) and len(p.sphere_xy):
            for m, ((sx, sy), vis, rad) in enumerate(zip(p.sphere_xy, p.sphere_visible,
                                                         p.sphere_radius_px, strict=True)):
                if not vis:
                    continue
                text = label_texts[m] if m < len(label_texts) else str(m)
                tx, ty = x + sx + rad * 0.8 + 2, top + sy - rad * 0.8 - font_size
                for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)):
                    draw.text((tx + dx, ty + dy), text, fill=(255, 255, 255), font=small)
                draw.text((tx, ty), text, fill=(0, 0, 0), font=small)
        x += img.shape[1]
    if rows:
        y = top + ph + 6
        ncol = len(rows[0])
        col_w = (pw - 20) // ncol
        for row in rows:
            for j, e in enumerate(row):
                ex = 10 + j * col_w
                c = tuple(int(round(v * 255)) for v in e.color)
                draw.rectangle([ex, y + 2, ex + sw, y + 2 + sw], fill=c, outline=(40, 40, 40))
                draw.text((ex + sw + 6, y + 2), e.text, fill=(20, 20, 20), font=small)
            y += line_h
    return np.asarray(canvas, dtype=np.uint8)


def trim_rows(panels: Sequence[Rendered], margin: int = 22) -> list[Rendered]:
    """Cut the rows that are background in every panel (keeping ``margin`` pixels of them)."""
    bg = np.round(np.asarray(BACKGROUND) * 255).astype(np.uint8)
    used = np.zeros(panels[0].image.shape[0], dtype=bool) if panels else np.zeros(0, bool)
    for p in panels:
        if p.image.shape[0] != len(used):
            return list(panels)
        used |= (p.image != bg).any(axis=(1, 2))
    if not used.any():
        return list(panels)
    rows = np.flatnonzero(used)
    top = max(int(rows[0]) - margin, 0)
    bottom = min(int(rows[-1]) + margin + 1, len(used))
    return [Rendered(p.image[top:bottom], p.sphere_xy - np.array([0.0, top]), p.sphere_visible,
                     p.sphere_radius_px) for p in panels]


def _wrap(text: str, width_of: Any, limit: int) -> list[str]:
    parts = text.split(" · ")
    lines: list[str] = []
    cur = ""
    for p in parts:
        cand = p if not cur else cur + " · " + p
        if cur and width_of(cand) > limit:
            lines.append(cur)
            cur = p
        else:
            cur = cand
    if cur:
        lines.append(cur)
    return lines


def save_png(image: NDArray[np.uint8], path: str | os.PathLike[str]) -> None:
    """Write an (H, W, 3) uint8 image as PNG, atomically."""
    import io

    from PIL import Image

    from ..formats.atomic import write_atomic

    buf = io.BytesIO()
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(buf, format="PNG", optimize=True)
    write_atomic(path, buf.getvalue())

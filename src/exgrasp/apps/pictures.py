"""``exgrasp render`` and ``exgrasp view``: pictures of a result file.

:func:`picture_source` finds the file a command draws (``regions.json`` or a
``space.json``, or the one in a directory) and refuses a planar result, whose
pictures ``exgrasp regions`` writes. :func:`render_pictures` writes the PNG (and
the glb), :func:`write_html_viewer` the interactive page.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InputError


@dataclass(frozen=True)
class PictureSource:
    """The result file a picture is made of: ``path``, and ``kind`` ``"regions"`` (a 3-D
    ``regions.json``) or ``"space"`` (a ``space.json`` of ``exgrasp space``)."""

    path: str
    kind: str

    def beside(self, name: str) -> str:
        """The path of a file called ``name`` in the directory of :attr:`path`."""
        return os.path.join(os.path.dirname(os.path.abspath(self.path)), name)

    @property
    def default_png(self) -> str:
        """``regions.png`` or ``space.png`` beside the file."""
        return self.beside("space.png" if self.kind == "space" else "regions.png")


def picture_source(regions_file: str, command: str) -> PictureSource:
    """The file ``exgrasp COMMAND REGIONS`` draws: ``regions_file`` itself, or the
    ``regions.json`` (else ``space.json``) in it when it is a directory.

    A planar result is an :class:`~exgrasp.errors.InputError` that names the planar
    pictures (issue 11).
    """
    from ..formats.jsonfile import json_format
    from ..regions.planar import PLANAR_REGIONS_FORMAT
    from ..regions.space_file import SPACE_FORMATS

    src = regions_file
    if os.path.isdir(regions_file):
        src = os.path.join(regions_file, "regions.json")
        if not os.path.exists(src) and os.path.exists(os.path.join(regions_file, "space.json")):
            src = os.path.join(regions_file, "space.json")
    fmt = json_format(src)
    if fmt in SPACE_FORMATS:
        return PictureSource(src, "space")
    if fmt == PLANAR_REGIONS_FORMAT:
        here = os.path.dirname(os.path.abspath(src))
        raise InputError(
            f"{src}: format: {fmt} is a planar result; `exgrasp {command}` draws 3-D regions. Its "
            f"pictures are {os.path.join(here, 'force_space.png')} and "
            f"{os.path.join(here, 'outline.png')}, written by `exgrasp regions` (rerun it with "
            "--force to redraw them)")
    return PictureSource(src, "regions")


def parse_picture_options(views: str | Sequence[str], size: str | Sequence[int]
                          ) -> tuple[tuple[Any, ...], tuple[int, int]]:
    """``(views, (width, height))`` from ``"front,back"``-style views and a ``"WxH"`` size
    (:func:`exgrasp.pictures.render.parse_views`, :func:`~exgrasp.pictures.render.parse_size`)."""
    from ..pictures.render import parse_size, parse_views

    return parse_views(views), parse_size(size)


def check_render_options(source: PictureSource, object_spec: str | None,
                         glb_out: str | None) -> None:
    """Refuse an object or a glb for a ``space.json``, which has no object."""
    if source.kind == "space" and (object_spec is not None or glb_out is not None):
        raise InputError(f"{source.path}: a space.json has no object: --object and --glb apply "
                         "to regions.json only")


def render_pictures(source: PictureSource, out: str, views: Sequence[Any],
                    size: tuple[int, int], supersample: int = 3,
                    object_spec: str | None = None, glb_out: str | None = None) -> Iterator[str]:
    """Write the PNG of ``source`` at ``out`` (and, for regions, the glb at ``glb_out``),
    yielding each path as soon as it is written.

    ``views`` as :func:`parse_picture_options` returns; ``size`` pixels per view;
    ``object_spec`` a mesh instead of the file's ``object.source``.
    """
    from ..pictures.compose import save_png

    check_render_options(source, object_spec, glb_out)
    if source.kind == "space":
        from ..pictures.space_plot import render_space

        save_png(render_space(source.path, views=views, size=size, supersample=supersample), out)
        yield out
        return
    from ..pictures.scene import region_scene, render_regions

    scene = region_scene(source.path, object_spec=object_spec)
    save_png(render_regions(scene, views=views, size=size, supersample=supersample), out)
    yield out
    if glb_out:
        from ..pictures.glb import export_glb

        yield export_glb(scene, glb_out)


def viewer_source(regions_file: str) -> PictureSource:
    """The ``regions.json`` ``exgrasp view`` shows; a space.json or a planar result is an
    :class:`~exgrasp.errors.InputError` that says what draws it."""
    source = picture_source(regions_file, "view")
    if source.kind == "space":
        raise InputError(f"{source.path}: the viewer shows regions.json on an object; draw a "
                         f"space.json with: exgrasp render {regions_file}")
    return source


def write_html_viewer(source: PictureSource, out: str, object_spec: str | None = None) -> str:
    """Write the self-contained viewer page of ``source`` at ``out``; returns the path."""
    from ..pictures.viewer import write_viewer

    return write_viewer(source.path, out, object_spec=object_spec)


def open_in_browser(path: str) -> bool:
    """Open the file ``path`` in the default web browser; warns and returns False when none
    opens."""
    import pathlib
    import webbrowser

    if not webbrowser.open(pathlib.Path(path).resolve().as_uri()):
        warnings.warn(f"could not open a web browser; open {path} by hand", stacklevel=2)
        return False
    return True

"""exgrasp.apps.pictures: which file ``render``/``view`` draw, and the pictures written,
called directly."""

from __future__ import annotations

import json
import webbrowser
from pathlib import Path

import pytest
from PIL import Image

from exgrasp.apps.pictures import (
    PictureSource,
    check_render_options,
    open_in_browser,
    parse_picture_options,
    picture_source,
    render_pictures,
    viewer_source,
    write_html_viewer,
)
from exgrasp.apps.pipeline import run_planar_regions, run_regions
from exgrasp.errors import InputError


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("pictures")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4,
                "sample", 400, 0, str(root / "r"), render=False)
    run_planar_regions("builtin:disk-4-frictionless", "builtin:disk", "ball", "quality", 0.8,
                       200, str(root / "p"), plots=False)
    (root / "s").mkdir()
    (root / "s" / "space.json").write_text(json.dumps({"format": "exgrasp.space/2"}))
    return {"regions": root / "r", "planar": root / "p", "space": root / "s"}


def test_a_directory_names_its_regions_json_else_its_space_json(made) -> None:
    src = picture_source(str(made["regions"]), "render")
    assert src == PictureSource(str(made["regions"] / "regions.json"), "regions")
    assert src.default_png == str((made["regions"] / "regions.png").resolve())
    assert src.beside("x.html") == str((made["regions"] / "x.html").resolve())
    space = picture_source(str(made["space"]), "render")
    assert space.kind == "space" and space.path.endswith("space.json")
    assert space.default_png == str((made["space"] / "space.png").resolve())


def test_a_planar_result_names_its_own_pictures(made) -> None:
    with pytest.raises(InputError) as exc:
        picture_source(str(made["planar"]), "view")
    msg = str(exc.value)
    assert "exgrasp.regions2d/1 is a planar result; `exgrasp view` draws 3-D regions" in msg
    assert str((made["planar"] / "force_space.png").resolve()) in msg


def test_a_space_json_takes_no_object_or_glb_and_has_no_viewer(made) -> None:
    space = picture_source(str(made["space"]), "render")
    for obj, glb in (("builtin:octahedron", None), (None, "x.glb")):
        with pytest.raises(InputError, match="a space.json has no object: --object and --glb"):
            check_render_options(space, obj, glb)
    check_render_options(picture_source(str(made["regions"]), "render"), "builtin:octahedron",
                         "x.glb")  # a regions.json takes both
    with pytest.raises(InputError, match=f"draw a space.json with: exgrasp render {made['space']}$"):
        viewer_source(str(made["space"]))


def test_views_and_size_are_parsed_and_bad_ones_refused() -> None:
    views, size = parse_picture_options("front,+z", "80x48")
    assert [v.name for v in views] == ["front", "+z"] and size == (80, 48)
    with pytest.raises(InputError):
        parse_picture_options("nope", "80x48")
    with pytest.raises(InputError):
        parse_picture_options("front", "8x8")


def test_render_writes_the_png_then_the_glb(made, tmp_path: Path) -> None:
    src = picture_source(str(made["regions"]), "render")
    views, size = parse_picture_options("front", "64x64")
    png, glb = tmp_path / "a.png", tmp_path / "a.glb"
    paths = render_pictures(src, str(png), views, size, 1, glb_out=str(glb))
    assert next(paths) == str(png) and png.exists() and not glb.exists()
    assert list(paths) == [str(glb)]
    with Image.open(png) as im:
        assert im.format == "PNG" and im.width >= 64 and im.height >= 64
    assert glb.read_bytes()[:4] == b"glTF"


def test_viewer_page_is_one_html_file(made, tmp_path: Path) -> None:
    src = viewer_source(str(made["regions"]))
    out = tmp_path / "v.html"
    assert write_html_viewer(src, str(out)) == str(out)
    text = out.read_text()
    assert text.lstrip().lower().startswith("<!doctype html")
    assert 'src="http' not in text and "src='http" not in text  # works offline: nothing fetched


def test_open_in_browser_warns_when_no_browser_opens(monkeypatch, tmp_path: Path) -> None:
    page = tmp_path / "p.html"
    page.write_text("<html></html>")
    opened: list[str] = []
    monkeypatch.setattr(webbrowser, "open", lambda uri: opened.append(uri) or False)
    with pytest.warns(UserWarning, match=f"could not open a web browser; open {page} by hand"):
        assert open_in_browser(str(page)) is False
    monkeypatch.setattr(webbrowser, "open", lambda uri: opened.append(uri) or True)
    assert open_in_browser(str(page)) is True
    assert opened == [page.resolve().as_uri()] * 2

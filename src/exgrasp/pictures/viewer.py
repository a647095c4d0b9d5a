"""``regions.html``: a single self-contained page to look at regions in 3-D.

The page inlines its data (base64 float32 arrays) and its script
(``vendor/viewer.js``, exgrasp's own WebGL code with a 2-D canvas fallback), so
it opens offline from a file, with nothing fetched from a network: orbit by
dragging, zoom with the wheel, a checkbox per contact, a tooltip with the
contact's index and region area under the pointer.
"""

from __future__ import annotations

import base64
import html
import json
import os
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..tol import LIMITS
from .palette import OBJECT_COLOR, to_hex
from .render import NAMED_VIEWS, Frame, crease_normals
from .scene import RegionScene, fmt_area, fmt_pct, region_scene

#: Most samples per region sent to the page (beyond, an evenly spaced subset with
#: proportionally larger discs keeps the page small and quick).


def _b64(a: NDArray[Any]) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def viewer_data(scene: RegionScene) -> dict[str, Any]:
    """The JSON the page reads: object triangles, per-region discs and patches, contacts."""
    mesh = scene.mesh
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    spheres = scene.spheres()
    pts = [v, spheres.centers + spheres.radii[:, None]]
    frame = Frame.around(np.concatenate(pts + [spheres.centers - spheres.radii[:, None]]))
    regions = []
    diag = scene.diagonal
    sp = scene.splats
    for n in range(scene.n_contacts):
        entry: dict[str, Any] = {
            "index": n,
            "color": to_hex(scene.colors[n]),
            "area": float(scene.areas[n]),
            "fraction": float(scene.fractions[n]),
            "area_text": (f"{fmt_area(float(scene.areas[n]))} ({fmt_pct(float(scene.fractions[n]))})"
                          if scene.areas[n] > 0 else "empty region"),
            "offset": (1e-3 + 2e-4 * n) * diag,
        }
        if sp is not None and sp.membership[:, n].any():
            idx = np.flatnonzero(sp.membership[:, n])
            radii = sp.radii[idx]
            if len(idx) > LIMITS.discs:
                keep = np.linspace(0, len(idx) - 1, LIMITS.discs).round().astype(np.int64)
                radii = radii[keep] * np.sqrt(len(idx) / LIMITS.discs)
                idx = idx[keep]
            entry["discs"] = _b64(np.hstack([sp.positions[idx], sp.normals[idx], radii[:, None]]))
        if len(scene.patches[n]):
            entry["patches"] = _b64(scene.patches[n].reshape(-1))
            entry["patch_normals"] = _b64(np.repeat(scene.patch_normals[n][:, None, :], 3, 1).reshape(-1))
        regions.append(entry)
    az, el = NAMED_VIEWS["front"]
    return {
        "title": scene.title,
        "object": {
            "positions": _b64(v[f].reshape(-1)),
            "normals": _b64(crease_normals(v, f).reshape(-1)),
            "color": to_hex(OBJECT_COLOR),
            "faces": int(len(f)),
        },
        "regions": regions,
        "contacts": spheres.centers.tolist(),
        "sphere_radius": float(spheres.radii[0]) if len(spheres.radii) else 0.0,
        "frame": {"center": frame.center.tolist(), "radius": float(frame.radius)},
        "view": {"azimuth": az, "elevation": el},
    }


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="exgrasp {version}">
<title>{title_short}</title>
<style>
html, body {{ margin: 0; height: 100%; font: 13px/1.35 system-ui, -apple-system, "DejaVu Sans", sans-serif;
  color: #222; background: #fff; overflow: hidden; }}
body {{ display: flex; }}
#panel {{ flex: none; width: 270px; height: 100%; box-sizing: border-box; overflow: auto;
  border-right: 1px solid #ddd; padding: 8px 10px; background: #fafafa; }}
#view {{ flex: auto; min-width: 0; height: 100%; display: block; cursor: grab; }}
#panel h1 {{ font-size: 13px; margin: 0 0 6px; font-weight: 600; }}
.row {{ display: flex; align-items: center; gap: 6px; white-space: nowrap; }}
.swatch {{ width: 13px; height: 13px; border: 1px solid #333; display: inline-block; flex: none; }}
#tip {{ position: fixed; display: none; pointer-events: none; background: #222; color: #fff;
  padding: 3px 7px; border-radius: 4px; font-size: 12px; white-space: nowrap; }}
#foot {{ color: #666; font-size: 11px; margin-top: 6px; }}
button {{ font-size: 11px; }}
</style>
</head>
<body>
<div id="panel">
  <h1>{title}</h1>
  <div id="contacts"></div>
  <div style="margin-top:6px"><button id="all">all</button> <button id="none">none</button>
    <button id="reset">reset view</button></div>
  <div id="foot">drag: orbit · wheel: zoom · hover: contact and area ·
    renderer: <span id="mode">?</span></div>
</div>
<canvas id="view" aria-label="3-D view of the object and its contact regions"></canvas>
<div id="tip"></div>
<script type="application/json" id="exgrasp-data">{data}</script>
<script>
{script}
</script>
</body>
</html>
"""


def viewer_script() -> str:
    """The viewer's JavaScript (``exgrasp/vendor/viewer.js``)."""
    return resources.files("exgrasp").joinpath("vendor/viewer.js").read_text(encoding="utf-8")


def viewer_html(scene: RegionScene) -> str:
    """The complete page for a region scene (one string, no external references)."""
    return viewer_page(viewer_data(scene), scene.title)


def viewer_page(data: dict[str, Any], title: str) -> str:
    """The page for viewer data (:func:`viewer_data`, possibly with ``extra`` meshes added:
    ``[{"name", "positions", "normals", "color"}]``, drawn like the object)."""
    from .. import __version__

    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    text = text.replace("</", "<\\/")              # never close the script element early
    script = viewer_script().replace("</script", "<\\/script")
    short = title.split(" · ")[0]
    return _PAGE.format(version=html.escape(__version__), title_short=html.escape(f"exgrasp: {short}"),
                        title=html.escape(title), data=text, script=script)


def write_viewer(regions: str | os.PathLike[str] | dict | RegionScene,
                 out: str | os.PathLike[str] | None = None, *, object_spec: str | None = None) -> str:
    """Write the viewer page (default: ``regions.html`` beside ``regions.json``); returns the path."""
    from ..formats.atomic import write_atomic

    if isinstance(regions, RegionScene):
        scene = regions
    else:
        scene = region_scene(regions, object_spec=object_spec)
    if out is None:
        if isinstance(regions, (dict, RegionScene)):
            raise ValueError("write_viewer: out is required when passing a dict or a RegionScene")
        src = os.fspath(regions)
        base = src if os.path.isdir(src) else os.path.dirname(os.path.abspath(src))
        out = os.path.join(base, "regions.html")
    write_atomic(out, viewer_html(scene))
    return os.fspath(out)


__all__ = ["viewer_data", "viewer_html", "viewer_page", "viewer_script", "write_viewer"]

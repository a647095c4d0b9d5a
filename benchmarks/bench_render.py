"""Pictures of a big mesh (issue 11 item 12): an 82k-face object took 9 s of an 11.7 s run.

``run()`` returns one row per measurement; ``python benchmarks/bench_render.py``
prints them. The object is a lumpy icosphere of 81,920 faces (radius 5 cm), the
example ``builtin:mug-5-hard``, task gravity, 20,000 samples. Rows:

- ``render_regions``: the default picture (front and back, 512 x 512, 3 x 3
  supersampling), median of 5 runs after a warm-up, with the current rasteriser
  and with the one it replaced (every triangle's bounding box scanned in a Python
  loop, the code of exgrasp 0.1 kept below as the reference);
- ``exgrasp regions``: the whole command with pictures and with ``--no-pictures``
  (median of 3 runs).

Timings are wall seconds on whatever machine runs it; compare rows of one run.
"""

from __future__ import annotations

import contextlib
import io
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

FACES = 81920
RUNS = 5


def lumpy_icosphere(path: Path) -> None:
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=6, radius=0.05)
    d = m.vertices / np.linalg.norm(m.vertices, axis=1, keepdims=True)
    v = d * (0.05 * (1 + 0.15 * np.sin(5 * d[:, :1]) * np.cos(4 * d[:, 1:2])))
    trimesh.Trimesh(v, m.faces).export(path)


def rasterize_one_box_at_a_time(screen, depth, width, height):  # noqa: ANN001, ANN201
    """exgrasp 0.1's rasteriser (the reference "before"): one-pixel triangles vectorised,
    every other triangle's bounding box scanned in a Python loop."""
    s = np.asarray(screen, dtype=np.float64)
    z = np.asarray(depth, dtype=np.float64)
    x0, y0 = s[:, 0, 0], s[:, 0, 1]
    x1, y1 = s[:, 1, 0], s[:, 1, 1]
    x2, y2 = s[:, 2, 0], s[:, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    ok = np.abs(area) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, area, 1.0), 0.0)
    coef = np.empty((len(s), 3, 3))
    for k, (xa, ya, xb, yb) in enumerate(((x1, y1, x2, y2), (x2, y2, x0, y0), (x0, y0, x1, y1))):
        coef[:, k, 0] = (ya - yb) * inv
        coef[:, k, 1] = (xb - xa) * inv
        coef[:, k, 2] = (xa * yb - xb * ya) * inv
    zc = np.einsum("tk,tkj->tj", z, coef)
    lo_x = np.clip(np.ceil(s[:, :, 0].min(1) - 0.5), 0, width).astype(np.int64)
    hi_x = np.clip(np.floor(s[:, :, 0].max(1) - 0.5), -1, width - 1).astype(np.int64)
    lo_y = np.clip(np.ceil(s[:, :, 1].min(1) - 0.5), 0, height).astype(np.int64)
    hi_y = np.clip(np.floor(s[:, :, 1].max(1) - 0.5), -1, height - 1).astype(np.int64)
    todo = np.flatnonzero(ok & (hi_x >= lo_x) & (hi_y >= lo_y))
    zbuf = np.full((height, width), np.inf, dtype=np.float32)
    ids = np.full((height, width), -1, dtype=np.int32)
    tol = -1e-9
    single = todo[(hi_x[todo] == lo_x[todo]) & (hi_y[todo] == lo_y[todo])]
    px = lo_x[single] + 0.5
    py = lo_y[single] + 0.5
    lam = coef[single, :, 0] * px[:, None] + coef[single, :, 1] * py[:, None] + coef[single, :, 2]
    inside = (lam >= tol).all(1)
    t1 = single[inside]
    if len(t1):
        zz = zc[t1, 0] * px[inside] + zc[t1, 1] * py[inside] + zc[t1, 2]
        pix = lo_y[t1] * width + lo_x[t1]
        order = np.lexsort((zz, pix))
        pix, zz, t1 = pix[order], zz[order], t1[order]
        first = np.r_[True, pix[1:] != pix[:-1]]
        zbuf.ravel()[pix[first]] = zz[first]
        ids.ravel()[pix[first]] = t1[first]
    multi = np.setdiff1d(todo, single, assume_unique=True)
    lx, hx, ly, hy = lo_x.tolist(), hi_x.tolist(), lo_y.tolist(), hi_y.tolist()
    for t in multi.tolist():
        xs = np.arange(lx[t], hx[t] + 1) + 0.5
        ys = (np.arange(ly[t], hy[t] + 1) + 0.5)[:, None]
        c = coef[t]
        inside = ((c[0, 0] * xs + c[0, 1] * ys + c[0, 2] >= tol)
                  & (c[1, 0] * xs + c[1, 1] * ys + c[1, 2] >= tol)
                  & (c[2, 0] * xs + c[2, 1] * ys + c[2, 2] >= tol))
        if not inside.any():
            continue
        zz = zc[t, 0] * xs + zc[t, 1] * ys + zc[t, 2]
        zsub = zbuf[ly[t]:hy[t] + 1, lx[t]:hx[t] + 1]
        upd = inside & (zz < zsub)
        zsub[upd] = zz[upd]
        ids[ly[t]:hy[t] + 1, lx[t]:hx[t] + 1][upd] = t
    return zbuf, ids, coef


def _median(fn, runs: int) -> tuple[float, float, float]:  # noqa: ANN001
    fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), max(times)


def run() -> list[dict]:
    import exgrasp.pictures.render as render_module
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.cli import main
    from exgrasp.mesh.load import load_object
    from exgrasp.pictures.scene import region_scene, render_regions

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        mesh_path = Path(tmp) / "lumpy.stl"
        lumpy_icosphere(mesh_path)
        out = Path(tmp) / "r"
        with contextlib.redirect_stderr(io.StringIO()):
            run_regions("builtin:mug-5-hard", str(mesh_path), "gravity", "quality", 0.8, "sample",
                        20000, 0, str(out), render=False)
        scene = region_scene(out / "regions.json", mesh=load_object(str(mesh_path)))
        assert len(scene.mesh.faces) == FACES
        now = _median(lambda: render_regions(scene), RUNS)
        current = render_module.rasterize
        render_module.rasterize = rasterize_one_box_at_a_time
        try:
            before = _median(lambda: render_regions(scene), RUNS)
        finally:
            render_module.rasterize = current
        for name, (med, lo, hi) in (("vectorised (now)", now), ("one box at a time (0.1)", before)):
            rows.append({"case": f"render_regions, {FACES} faces, 2 views 512x512 ss3",
                         "rasteriser": name, "median_s": med, "min_s": lo, "max_s": hi,
                         "runs": RUNS})

        def command(*extra: str) -> None:
            with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
                main(["-q", "regions", "builtin:mug-5-hard", "--object", str(mesh_path), "--task",
                      "gravity", "--out", str(out), "--force", *extra])

        for label, extra in (("with pictures", ()), ("--no-pictures", ("--no-pictures",))):
            med, lo, hi = _median(lambda extra=extra: command(*extra), 3)
            rows.append({"case": f"exgrasp regions, {FACES} faces, 20000 samples", "pictures": label,
                         "median_s": med, "min_s": lo, "max_s": hi, "runs": 3})
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)

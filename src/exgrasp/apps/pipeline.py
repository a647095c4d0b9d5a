"""One run of the method from inputs named as on the command line to ``regions.json``.

Shared by ``exgrasp regions``, ``exgrasp demo`` and batch runs.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable


def run_regions(
    example: str, object_spec: str, task_spec: str, goal: str, beta: float, method: str,
    samples: int, seed: int, out: str, at: str = "area", epsilon: float | None = None,
    progress: Callable[[float], None] | None = None, extra_options: dict | None = None,
    render: bool = True,
) -> dict:
    """Load the inputs, compute regions and write ``out/regions.json`` atomically.

    Parameters are those of ``exgrasp regions``; ``progress`` is called with the
    fraction of candidate decisions done. With ``render`` (the default) the
    picture ``out/regions.png`` and ``out/regions.glb`` are written too; a
    failure there only warns, ``regions.json`` is kept. Returns a summary dict
    (the key ``_regions`` holds the :class:`~exgrasp.regions.Regions` object).
    """
    from ..core.family import Family
    from ..formats.fields import dumps, load_grasp, load_task, write_atomic
    from ..mesh.objects import load_object
    from ..regions import compute_regions
    from ..regions.file import regions_to_dict

    g = load_grasp(example)
    task = load_task(task_spec)
    obj = load_object(object_spec)
    fam = Family.build(g, task, goal, beta, closure_margin=epsilon)
    total = samples * g.n_contacts if at == "area" else len(obj.vertices) * g.n_contacts
    update = None
    if progress is not None:
        def update(done: int) -> None:
            progress(done / total)
    regions = compute_regions(fam, obj, method=method, samples=samples, seed=seed, at=at,
                              progress=update, **(extra_options or {}))
    doc = regions_to_dict(regions, example_source=example, task_source=task_spec,
                          object_source=object_spec)
    for stale in ("regions.png", "regions.glb"):  # never leave pictures of an older result
        try:
            os.unlink(os.path.join(out, stale))
        except FileNotFoundError:
            pass
    write_atomic(os.path.join(out, "regions.json"), dumps(doc))
    pictures = _write_pictures(doc, regions.object, out) if render else []
    if regions.empty:
        warnings.warn(
            f"the region of contact(s) {regions.empty} is empty on {object_spec}: no grasp of "
            "this family fits the object", stacklevel=1,
        )
    return {
        "out": os.path.join(out, "regions.json"),
        "example_quality": doc["example_quality"],
        "guaranteed_quality": doc["guaranteed_quality"],
        "force_closure": doc["force_closure"],
        "areas": [c["area"] for c in doc["contacts"]],
        "fractions": [c["fraction"] for c in doc["contacts"]],
        "empty_regions": regions.empty,
        "timings": doc["timings"],
        "pictures": pictures,
        "_regions": regions,
    }


def _write_pictures(doc: dict, mesh: object, out: str) -> list[str]:
    """``regions.png`` and ``regions.glb`` beside ``regions.json``; warn and go on if that fails."""
    from ..errors import ExgraspWarning

    written: list[str] = []
    try:
        from ..pictures.glb import export_glb
        from ..pictures.render import region_scene, render_regions, save_png

        scene = region_scene(doc, mesh=mesh)
        png = os.path.join(out, "regions.png")
        save_png(render_regions(scene), png)
        written.append(png)
        written.append(export_glb(scene, os.path.join(out, "regions.glb")))
    except Exception as exc:  # a picture must never cost the result
        warnings.warn(f"regions.json written, but drawing its pictures failed: "
                      f"{type(exc).__name__}: {exc}", ExgraspWarning, stacklevel=2)
    return written

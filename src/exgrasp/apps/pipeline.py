"""One run of the method from inputs named as on the command line to ``regions.json``.

Shared by ``exgrasp regions`` (3-D and planar), ``exgrasp demo`` and batch runs.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable

PICTURES = ("regions.png", "regions.glb", "force_space.png", "outline.png")
"""The pictures a run may leave beside ``regions.json`` (3-D: the first two; planar: the last two)."""


def remove_stale_pictures(out: str) -> None:
    """Delete the :data:`PICTURES` in ``out``: pictures of an older result must never outlive it."""
    for stale in PICTURES:
        try:
            os.unlink(os.path.join(out, stale))
        except FileNotFoundError:
            pass


def run_regions(
    example: str, object_spec: str, task_spec: str, goal: str, beta: float, method: str,
    samples: int, seed: int, out: str, at: str = "area", epsilon: float | None = None,
    progress: Callable[[float], None] | None = None, extra_options: dict | None = None,
    render: bool = True, info: Callable[[str], None] | None = None,
) -> dict:
    """Load the inputs, compute regions and write ``out/regions.json`` atomically.

    Parameters are those of ``exgrasp regions``; ``progress`` is called with the
    fraction of candidate decisions done. With ``render`` (the default) the
    picture ``out/regions.png`` and ``out/regions.glb`` are written too; a
    failure there only warns, ``regions.json`` is kept. ``info`` is called with
    one line per stage done (what, counts, seconds: ``exgrasp -v``). Returns a
    summary dict (the key ``_regions`` holds the :class:`~exgrasp.regions.Regions`
    object).
    """
    import time

    say = info if info is not None else (lambda text: None)
    clock = time.perf_counter()
    from ..core.family import Family
    from ..formats.atomic import write_atomic
    from ..formats.grasp import load_grasp
    from ..formats.jsonfile import dumps
    from ..formats.task import load_task
    from ..mesh.fit import check_example_on_object, check_units, example_made_on
    from ..mesh.load import load_object
    from ..regions import compute_regions
    from ..regions.file import regions_to_dict
    from ..regions.why import empty_reasons

    g = load_grasp(example)
    task = load_task(task_spec)
    say(f"example {example}: {g.n_contacts} contacts; task {task_spec}")
    t0 = time.perf_counter()
    obj = load_object(object_spec)
    say(f"object {object_spec}: {len(obj.vertices)} vertices, {len(obj.faces)} faces, "
        f"area {obj.area:.6g} ({time.perf_counter() - t0:.2f} s)")
    t0 = time.perf_counter()
    fam = Family.build(g, task, goal, beta, closure_margin=epsilon)
    say(f"family ({goal}, beta {beta}): Q(G) {fam.example_quality:.6g}, guaranteed "
        f"{fam.guaranteed_quality:.6g}, {fam.hull.n_facets} hull facets "
        f"({time.perf_counter() - t0:.2f} s)")
    check_example_on_object(g, obj, object_spec, example, example_made_on(example))
    check_units(g, obj, object_spec)
    total = samples * g.n_contacts if at == "area" else len(obj.vertices) * g.n_contacts
    update = None
    if progress is not None:
        def update(done: int) -> None:
            progress(done / total)
    regions = compute_regions(fam, obj, method=method, samples=samples, seed=seed, at=at,
                              progress=update, **(extra_options or {}))
    doc = regions_to_dict(regions, example_source=example, task_source=task_spec,
                          object_source=object_spec)
    reasons = empty_reasons(regions)
    for n, why in reasons.items():
        doc["contacts"][n]["empty_reason"] = why
    st = regions.stats
    say(f"regions ({method}): {st.candidates} candidate decisions, {st.rejected_fast} rejected "
        f"and {st.accepted_fast} accepted by the fast screens, the rest decided exactly; "
        f"points per region {[int(k) for k in regions.members.sum(axis=1)]} "
        f"({regions.timings.get('regions', 0.0):.2f} s)")
    remove_stale_pictures(out)
    write_atomic(os.path.join(out, "regions.json"), dumps(doc))
    say(f"wrote {os.path.join(out, 'regions.json')}")
    t0 = time.perf_counter()
    pictures = _write_pictures(doc, regions.object, out) if render else []
    if pictures:
        say(f"wrote {', '.join(pictures)} ({time.perf_counter() - t0:.2f} s)")
    elif not render:
        say("no pictures (--no-pictures)")
    say(f"done in {time.perf_counter() - clock:.2f} s")
    if regions.empty:
        warnings.warn(
            f"the region of contact(s) {regions.empty} is empty on {object_spec}: no grasp of "
            "this family fits the object; "
            + "; ".join(f"contact {n}: {why}" for n, why in reasons.items()), stacklevel=1,
        )
    return {
        "out": os.path.join(out, "regions.json"),
        "example_quality": doc["example_quality"],
        "guaranteed_quality": doc["guaranteed_quality"],
        "force_closure": doc["force_closure"],
        "areas": [c["area"] for c in doc["contacts"]],
        "fractions": [c["fraction"] for c in doc["contacts"]],
        "empty_regions": regions.empty,
        "empty_reasons": {str(n): why for n, why in reasons.items()},
        "timings": doc["timings"],
        "pictures": pictures,
        "_regions": regions,
    }


def _write_pictures(doc: dict, mesh: object, out: str) -> list[str]:
    """``regions.png`` and ``regions.glb`` beside ``regions.json``; warn and go on if that fails."""
    from ..errors import ExgraspWarning

    written: list[str] = []
    try:
        from ..pictures.compose import save_png
        from ..pictures.glb import export_glb
        from ..pictures.scene import region_scene, render_regions

        scene = region_scene(doc, mesh=mesh)
        png = os.path.join(out, "regions.png")
        save_png(render_regions(scene), png)
        written.append(png)
        written.append(export_glb(scene, os.path.join(out, "regions.glb")))
    except Exception as exc:  # a picture must never cost the result
        warnings.warn(f"regions.json written, but drawing its pictures failed: "
                      f"{type(exc).__name__}: {exc}", ExgraspWarning, stacklevel=2)
    return written




def run_planar_regions(
    example: str, object_spec: str, task_spec: str, goal: str, beta: float, samples: int, out: str,
    epsilon: float | None = None, progress: Callable[[float], None] | None = None, plots: bool = True,
) -> dict:
    """``exgrasp regions`` for a planar example: regions.json plus the fig. 5 B/C plots.

    Writes ``out/regions.json`` (``exgrasp.regions2d/1``) and, with ``plots``,
    ``out/force_space.png`` and ``out/outline.png``. Returns a summary dict
    (key ``_regions`` holds the :class:`PlanarRegions`).
    """
    from ..core.family import Family
    from ..errors import InputError
    from ..formats.atomic import write_atomic
    from ..formats.jsonfile import dumps
    from ..formats.planar import is_planar_example, load_planar_grasp, planar_task
    from ..formats.polygon import is_outline_spec, load_outline
    from ..regions.planar import compute_planar_regions, planar_regions_to_dict

    if not is_planar_example(example):
        raise InputError(
            f"--object {object_spec}: a planar object needs a planar example (an exgrasp.grasp2d/1 "
            f"file or a planar builtin), got {example!r}"
        )
    if not is_outline_spec(object_spec):
        raise InputError(
            f"--object {object_spec}: a planar example needs a planar object (builtin:disk, "
            "builtin:square, ..., a .svg file or an exgrasp.polygon/1 JSON file)"
        )
    g = load_planar_grasp(example)
    task = planar_task(task_spec, g.dim)
    outline = load_outline(object_spec)
    from ..planar.fit import check_planar_example_on_outline, planar_example_made_on

    check_planar_example_on_outline(g, outline, object_spec, example, planar_example_made_on(example))
    fam = Family.build(g, task, goal, beta, closure_margin=epsilon)
    total = samples * g.n_contacts
    update = None
    if progress is not None:
        def update(done: int) -> None:
            progress(done / total)
    regions = compute_planar_regions(fam, outline, samples, progress=update)
    doc = planar_regions_to_dict(regions, example_source=example, task_source=task_spec,
                                 object_source=object_spec)
    target = os.path.join(out, "regions.json")
    remove_stale_pictures(out)
    write_atomic(target, dumps(doc))
    files = {"regions": target}
    if plots:
        from ..pictures.planar_plot import save_planar_plots

        files.update(save_planar_plots(regions, out))
    if regions.empty:
        warnings.warn(f"the region of contact(s) {regions.empty} is empty on {object_spec}: no grasp "
                      "of this family fits the object", stacklevel=1)
    return {
        "out": target,
        "files": files,
        "dim": g.dim,
        "example_quality": doc["example_quality"],
        "guaranteed_quality": doc["guaranteed_quality"],
        "force_closure": doc["force_closure"],
        "lengths": [c["length"] for c in doc["contacts"]],
        "fractions": [c["fraction"] for c in doc["contacts"]],
        "empty_regions": regions.empty,
        "timings": doc["timings"],
        "_regions": regions,
    }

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
) -> dict:
    """Load the inputs, compute regions and write ``out/regions.json`` atomically.

    Parameters are those of ``exgrasp regions``; ``progress`` is called with the
    fraction of candidate decisions done. Returns a summary dict (the key
    ``_regions`` holds the :class:`~exgrasp.regions.Regions` object).
    """
    from .family import Family
    from .io import dumps, load_grasp, load_task, write_atomic
    from .objects import load_object
    from .regions import compute_regions
    from .results import regions_to_dict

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
    write_atomic(os.path.join(out, "regions.json"), dumps(doc))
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
        "_regions": regions,
    }

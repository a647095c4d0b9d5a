"""``exgrasp space``: where in 3-D space each contact's region lies (sec. 8.3, eq. 41).

:func:`run_space` builds the family of an example, computes the space regions for
the expected normals, writes ``space.json`` atomically and returns the one-line
summary the command prints.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any


def space_summary(doc: dict[str, Any], path: str) -> dict[str, Any]:
    """The summary of the ``space.json`` document ``doc`` written at ``path``: guarantee,
    per-contact volumes, status and certification, empty and failed regions, note, timings."""
    contacts = doc["contacts"]
    return {"out": path, "guaranteed_quality": doc["guaranteed_quality"],
            "volumes": [c["volume"] for c in contacts],
            "status": [c["status"] for c in contacts],
            "certified": [c["certified"] for c in contacts],
            "certified_volumes": [c["certified_volume"] for c in contacts],
            "outer_bound_volumes": [c["outer_bound"]["volume"] if "outer_bound" in c else None
                                    for c in contacts],
            "empty_regions": [c["index"] for c in contacts if c["empty"]],
            "failed_regions": [c["index"] for c in contacts if c["status"] == "failed"],
            "note": doc["note"], "timings": doc["timings"]}


def run_space(example: str, out: str, task_spec: str = "ball", goal: str = "quality",
              beta: float = 0.8, epsilon: float | None = None,
              normals: Sequence[Sequence[float]] | None = None,
              bounds: Sequence[Sequence[float]] | None = None,
              wrench_samples: int | None = None, depth: int = 2,
              info: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Space regions of the family of ``example`` (grasp file or ``builtin:NAME``).

    ``normals``: expected outward unit normals, each (3,), intersected over (None: each
    contact's own example normal); ``bounds``: ``[lower (3,), upper (3,)]`` box in the
    example's frame, length units (None: the default cube). Writes ``out/space.json``
    (``out`` must exist or be creatable) and returns :func:`space_summary`. ``info`` gets one
    line per stage (``exgrasp -v``). Raises :class:`~exgrasp.errors.InputError` on bad input.
    """
    from ..core.family import Family
    from ..formats.atomic import write_atomic
    from ..formats.grasp import load_grasp
    from ..formats.jsonfile import dumps
    from ..formats.task import load_task
    from ..regions.space import space_regions, space_to_dict

    say = info if info is not None else (lambda text: None)
    f = None if normals is None else [list(n) for n in normals]
    box = None if bounds is None else [list(b) for b in bounds]
    g = load_grasp(example)
    t0 = time.perf_counter()
    fam = Family.build(g, load_task(task_spec), goal, beta, closure_margin=epsilon)
    say(f"family of {example}: {g.n_contacts} contacts, example quality "
        f"{fam.example_quality:.6g}, guarantee {fam.guaranteed_quality:.6g} "
        f"({time.perf_counter() - t0:.2f} s)")
    t0 = time.perf_counter()
    result = space_regions(fam, f, box, wrench_samples, depth)
    say(f"space regions of {len(result.regions)} contacts (depth {depth}): "
        + ", ".join(f"{r.index} {r.status}" for r in result.regions)
        + f" ({time.perf_counter() - t0:.2f} s)")
    doc = space_to_dict(result, example_source=example, task_source=task_spec)
    path = os.path.join(out, "space.json")
    write_atomic(path, dumps(doc))
    say(f"wrote {path}")
    return space_summary(doc, path)

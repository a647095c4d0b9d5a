"""Hand jobs in a batch (issue 13): regions, then ``hand fit``, in the same job directory.

A manifest's job (or its ``defaults``, or a ``product``'s ``hands`` list) may carry

``"hand": "builtin:exhand"`` or ``"hand": {"model": HAND, "count": K, "tries": M,
"simulate": true}``

(``count`` default :data:`DEFAULT_COUNT`, ``tries`` default ``20 * count``,
``simulate`` default true). The job then writes ``handgrasps.json`` beside
``regions.json`` (as ``exgrasp hand fit``), and its summary row gets ``hand``,
``found``, ``tried``, ``certified`` (returned grasps: all are certified, so it equals
``found``; kept as its own column for the reader) and ``held`` (grasps that held in
the simulated check; empty without simulation). A job without ``hand`` is the
regions job it always was: its id is unchanged.
"""

from __future__ import annotations

import os
from typing import Any

from ...formats.fields import Ctx, as_number, as_object

HAND_FORMAT = "exgrasp.handgrasps/1"
DEFAULT_COUNT = 10
HAND_KEYS = {"model", "count", "tries", "simulate"}
HAND_COLUMNS: tuple[str, ...] = ("hand", "found", "tried", "certified", "held")
"""Summary columns of hand jobs (empty for regions-only jobs)."""


def parse_hand(ctx: Ctx, value: Any, resolve: Any) -> dict[str, Any] | None:
    """The canonical hand part of a job (``None``: no hand), or an ``InputError`` at ``ctx``.

    ``resolve(ctx, spec) -> (canonical, path)`` turns a hand file named in the manifest
    into its canonical name and loadable path (``builtin:NAME`` as is).
    """
    if value is None:
        return None
    if isinstance(value, str):
        value = {"model": value}
    obj = as_object(ctx, value)
    for key in obj:
        if key not in HAND_KEYS:
            raise ctx.at(key).fail(f"one of {', '.join(sorted(HAND_KEYS))}", key)
    if not isinstance(obj.get("model"), str) or not obj["model"].strip():
        raise ctx.at("model").fail("a hand file (MJCF .xml or URDF .urdf) or builtin:exhand",
                                   obj.get("model"))
    model = obj["model"]
    if model.startswith("builtin:"):
        from ...hands.builtin import BUILTIN_HANDS

        if model[len("builtin:"):] not in BUILTIN_HANDS:
            raise ctx.at("model").fail(f"a built-in hand ({', '.join(sorted(BUILTIN_HANDS))})", model)
        canonical, path = model, model
    else:
        canonical, path = resolve(ctx.at("model"), model)
    count = int(as_number(ctx.at("count"), obj.get("count", DEFAULT_COUNT), minimum=1, integer=True))
    tries = obj.get("tries")
    if tries is not None:
        tries = int(as_number(ctx.at("tries"), tries, minimum=1, integer=True))
    simulate = obj.get("simulate", True)
    if not isinstance(simulate, bool):
        raise ctx.at("simulate").fail("true or false", simulate)
    return {"model": canonical, "path": path, "count": count, "tries": tries, "simulate": simulate}


def identity(hand: dict[str, Any]) -> dict[str, Any]:
    """The part of a hand job that enters its id (the canonical model name, not its path)."""
    return {"model": hand["model"], "count": hand["count"], "tries": hand["tries"],
            "simulate": hand["simulate"]}


def run_hand(hand: dict[str, Any], job_dir: str, seed: int) -> dict[str, Any]:
    """``hand fit`` on ``job_dir/regions.json``: writes ``job_dir/handgrasps.json``; the counts."""
    from ...hands.app import run_fit

    run_fit(os.path.join(job_dir, "regions.json"), hand["path"], hand["count"], job_dir,
                      seed=seed, tries=hand["tries"], simulate=hand["simulate"])
    return counts_of(_read(job_dir), hand)


def counts_of(doc: dict[str, Any], hand: dict[str, Any]) -> dict[str, Any]:
    """Summary values (``HAND_COLUMNS``) of a ``handgrasps.json`` document."""
    grasps = doc["grasps"]
    sims = [g.get("simulation") for g in grasps]
    held = (sum(1 for s in sims if s and s.get("success")) if hand["simulate"] else None)
    certified = sum(1 for g in grasps if g.get("certified_quality") is not None
                    and all(c.get("margin") is None or c["margin"] >= 0 for c in g["contacts"]))
    return {"hand": hand["model"], "found": len(grasps), "tried": int(doc["summary"]["tried"]),
            "certified": certified, "held": held}


def _read(job_dir: str) -> dict[str, Any]:
    from ...formats.jsonfile import read_json

    return read_json(os.path.join(job_dir, "handgrasps.json"))


def check_hand_result(hand: dict[str, Any], job_dir: str) -> dict[str, Any] | None:
    """The hand columns of a finished hand job whose ``handgrasps.json`` matches, else None."""
    path = os.path.join(job_dir, "handgrasps.json")
    if not os.path.isfile(path):
        return None
    try:
        doc = _read(job_dir)
        simulated = {g.get("simulation") is not None for g in doc["grasps"]}
        ok = (doc.get("format") == HAND_FORMAT and doc.get("hand") == hand["path"]
              and doc["summary"]["requested"] == hand["count"]
              and simulated <= {hand["simulate"]})
        return counts_of(doc, hand) if ok else None
    except Exception:  # noqa: BLE001 - any unreadable result means: run the job again
        return None


def empty_columns() -> dict[str, Any]:
    return dict.fromkeys(HAND_COLUMNS)

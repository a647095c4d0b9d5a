"""Hand jobs in a batch (:mod:`exgrasp.apps.batch.handjob`): parsing, identity, summary counts.

The end-to-end hand batch (hand fit in a worker) is in tests/hands/test_batch_hands.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exgrasp.apps.batch.handjob import (
    DEFAULT_COUNT,
    HAND_COLUMNS,
    HAND_FORMAT,
    check_hand_result,
    counts_of,
    empty_columns,
    identity,
    parse_hand,
)
from exgrasp.errors import InputError
from exgrasp.formats.fields import Ctx

CTX = Ctx("m.json", "jobs[0].hand")


def _no_files(ctx: Ctx, spec: str) -> tuple[str, str]:
    raise AssertionError(f"resolve called for {spec}")


def test_no_hand_is_none() -> None:
    assert parse_hand(CTX, None, _no_files) is None


def test_a_builtin_name_gets_the_defaults() -> None:
    assert parse_hand(CTX, "builtin:exhand", _no_files) == {
        "model": "builtin:exhand", "path": "builtin:exhand", "count": DEFAULT_COUNT, "tries": None,
        "simulate": True}


def test_a_hand_file_is_resolved_and_its_identity_has_no_path() -> None:
    seen = []

    def resolve(ctx: Ctx, spec: str) -> tuple[str, str]:
        seen.append((ctx.where, spec))
        return "hands/h.xml", "/abs/hands/h.xml"

    hand = parse_hand(CTX, {"model": "hands/h.xml", "count": 2, "tries": 5, "simulate": False}, resolve)
    assert seen == [("m.json: jobs[0].hand.model", "hands/h.xml")]
    assert hand == {"model": "hands/h.xml", "path": "/abs/hands/h.xml", "count": 2, "tries": 5,
                    "simulate": False}
    assert identity(hand) == {"model": "hands/h.xml", "count": 2, "tries": 5, "simulate": False}


@pytest.mark.parametrize(("value", "message"), [
    ({"model": "builtin:exhand", "size": 2},
     "m.json: jobs[0].hand.size: expected one of count, model, simulate, tries, got \"size\""),
    ({"count": 2}, "m.json: jobs[0].hand.model: expected a hand file (MJCF .xml or URDF .urdf) or "
                   "builtin:exhand, got null"),
    ("builtin:nope", "m.json: jobs[0].hand.model: expected a built-in hand (exhand), got \"builtin:nope\""),
    ({"model": "builtin:exhand", "count": 0}, "m.json: jobs[0].hand.count: expected"),
    ({"model": "builtin:exhand", "tries": 1.5}, "m.json: jobs[0].hand.tries: expected"),
    ({"model": "builtin:exhand", "simulate": "yes"},
     "m.json: jobs[0].hand.simulate: expected true or false, got \"yes\""),
    (3, "m.json: jobs[0].hand: expected"),
])
def test_bad_hand_parts_give_one_line_errors(value: object, message: str) -> None:
    with pytest.raises(InputError) as info:
        parse_hand(CTX, value, _no_files)
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


def _doc(simulated: list[bool | None], margins: list[list[float | None]], tried: int = 7) -> dict:
    grasps = []
    for sim, ms in zip(simulated, margins, strict=True):
        grasps.append({"certified_quality": 0.1,
                       "contacts": [{"margin": m} for m in ms],
                       "simulation": None if sim is None else {"success": sim}})
    return {"format": HAND_FORMAT, "hand": "builtin:exhand",
            "summary": {"requested": len(grasps), "tried": tried}, "grasps": grasps}


def test_counts_of_counts_held_and_certified_grasps() -> None:
    hand = {"model": "builtin:exhand", "path": "builtin:exhand", "count": 3, "simulate": True}
    doc = _doc([True, False, True], [[0.0, None], [0.1], [-0.2]])
    assert counts_of(doc, hand) == {"hand": "builtin:exhand", "found": 3, "tried": 7,
                                    "certified": 2, "held": 2}
    assert counts_of(_doc([None], [[0.0]]), dict(hand, simulate=False))["held"] is None


def test_check_hand_result_accepts_only_a_matching_file(tmp_path: Path) -> None:
    hand = {"model": "builtin:exhand", "path": "builtin:exhand", "count": 2, "simulate": True}
    assert check_hand_result(hand, str(tmp_path)) is None  # no file
    (tmp_path / "handgrasps.json").write_text("{not json")
    assert check_hand_result(hand, str(tmp_path)) is None  # unreadable
    doc = _doc([True, False], [[0.0], [0.0]])
    (tmp_path / "handgrasps.json").write_text(json.dumps(doc))
    assert check_hand_result(hand, str(tmp_path)) == counts_of(doc, hand)
    assert check_hand_result(dict(hand, count=3), str(tmp_path)) is None  # another request
    assert check_hand_result(dict(hand, simulate=False), str(tmp_path)) is None  # was simulated
    assert check_hand_result(dict(hand, path="other.xml"), str(tmp_path)) is None


def test_empty_columns_are_the_hand_columns() -> None:
    assert empty_columns() == dict.fromkeys(HAND_COLUMNS)
    assert HAND_COLUMNS == ("hand", "found", "tried", "certified", "held")

"""exgrasp.formats.task: task files, round trips and the schema."""

from __future__ import annotations

import json

import pytest
from numpy.testing import assert_allclose

import exgrasp.io as io


@pytest.mark.parametrize("spec", [
    {"type": "ball"}, {"type": "ball", "radius": 2},
    {"type": "ball", "radius": 2, "dim": 3},
    {"type": "gravity", "up": [0, 1, 1]},
    {"type": "rotation", "toward": [0, 1, 0], "steps": 2},
    {"type": "polytope", "wrenches": [[0, 0, 1, 0, 0, 0], [0, 0, 2, 0, 0.1, 0]]},
    {"type": "polytope", "wrenches": [[0, 1, 0], [1, 0, 0.2]], "format": "exgrasp.task/1"},
])
def test_tasks_round_trip_and_match_the_schema(spec):
    task = io.task_from_dict(spec, "t")
    again = io.task_from_dict(json.loads(io.dumps(task.to_dict())), "t2")
    assert again.kind == task.kind and again.dim == task.dim
    if task.kind == "polytope":
        assert_allclose(again.points, task.points, rtol=1e-15)
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(spec, "task") == []
    assert io.schema_errors(task.to_dict(), "task") == []

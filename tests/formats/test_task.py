"""exgrasp.formats.task: task files, round trips and the schema."""

from __future__ import annotations

import json

import pytest
from numpy.testing import assert_allclose

import exgrasp.io as io
from exgrasp.core.task import ball_task, gravity_task, rotation_task
from exgrasp.errors import InputError
from exgrasp.formats.fields import TASK_DIMS
from exgrasp.formats.task import TASK_FORMAT, load_task, task_from_dict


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


@pytest.mark.parametrize(("spec", "built"), [
    ({"type": "ball"}, lambda: ball_task(1.0, 6)),
    ({"type": "ball", "radius": 2.5, "dim": 3}, lambda: ball_task(2.5, 3)),
    ({"type": "gravity"}, lambda: gravity_task([0, 0, 1], 20.0, 1.0, 4)),
    ({"type": "gravity", "up": [0, 0, 2], "cone_deg": 0, "magnitude": 9.81, "samples": 1},
     lambda: gravity_task([0, 0, 1], 0.0, 9.81, 1)),
    ({"type": "rotation", "toward": [0, 1, 0], "sweep_deg": 45, "steps": 3},
     lambda: rotation_task([0, 0, 1], [0, 1, 0], 45.0, 3, 20.0, 1.0, 4)),
])
def test_files_equal_the_python_constructors(spec, built):
    task, expected = task_from_dict(spec, "t.json"), built()
    assert (task.kind, task.dim) == (expected.kind, expected.dim)
    if expected.points is None:
        assert task.points is None and task.radius == expected.radius
    else:
        assert_allclose(task.points, expected.points, rtol=1e-15, atol=1e-15)


def test_polytope_tasks_of_every_dimension():
    for dim in TASK_DIMS:
        task = task_from_dict({"type": "polytope", "wrenches": [[1.0] * dim, [0.5] * dim]})
        assert task.dim == dim and task.points.shape == (2, dim)


@pytest.mark.parametrize(("spec", "message"), [
    ({"type": "teleport"}, "t.json: type: expected one of ball, gravity, rotation, polytope, got "
                           '"teleport"'),
    ({}, "t.json: type: expected one of ball, gravity, rotation, polytope, got nothing (the field "
         "is missing)"),
    ({"type": "ball", "format": "exgrasp.task/2"}, 't.json: format: expected "exgrasp.task/1" (or no '
                                                   'format field), got "exgrasp.task/2"'),
    ({"type": "ball", "radius": 0}, "t.json: radius: expected a finite number >= 1e-12, got 0"),
    ({"type": "ball", "dim": 7}, "t.json: dim: expected an integer >= 2 and <= 6, got 7"),
    ({"type": "ball", "up": [0, 0, 1]}, 't.json: up: unknown field "up"'),
    ({"type": "gravity", "up": [0, 0, 0]}, "t.json: up: expected a direction: 3 finite numbers, not "
                                           "all zero, got [0, 0, 0]"),
    ({"type": "gravity", "cone_deg": 90}, "t.json: cone_deg: expected a finite number >= 0 and < 90"),
    ({"type": "gravity", "samples": 1025}, "t.json: samples: expected an integer >= 1 and <= 1024"),
    ({"type": "gravity", "toward": [1, 0, 0]}, 't.json: toward: unknown field "toward"'),
    ({"type": "rotation", "toward": [0, 0, -3]}, "t.json: toward: expected a direction not parallel "
                                                 "to up, got [0, 0, -3]"),
    ({"type": "rotation", "steps": 361}, "t.json: steps: expected an integer >= 1 and <= 360"),
    ({"type": "polytope", "wrenches": []}, "t.json: wrenches: expected a non-empty list of wrenches"),
    ({"type": "polytope", "wrenches": [[1]]}, "t.json: wrenches[0]: expected a wrench of 2 to 6 "
                                              "finite numbers, got [1]"),
    ({"type": "polytope", "wrenches": [[1, 2, 3], [1, 2]]}, "t.json: wrenches[1]: expected 3 finite "
                                                            "numbers, got [1, 2]"),
    ({"type": "polytope", "wrenches": [[1, 2]] * 10_001}, "t.json: wrenches: expected at most 10000 "
                                                          'wrenches, got "10001 wrenches"'),
    ({"type": "ball", "name": 5}, "t.json: name: expected a string of at most 10000 characters"),
    ([], "t.json: expected a JSON object, got []"),
])
def test_bad_tasks_name_the_field_and_the_value(spec, message):
    with pytest.raises(InputError) as info:
        task_from_dict(spec, "t.json")
    assert str(info.value).startswith(message), str(info.value)
    assert "\n" not in str(info.value)


def test_load_task_by_name_builtin_and_file(tmp_path):
    for name in ("ball", "gravity", "rotation", "builtin:gravity"):
        assert load_task(name).dim == 6
    with pytest.raises(InputError, match=r"unknown task 'sideways'; expected ball, gravity, "
                                         r"rotation or a task JSON file"):
        load_task("sideways")
    with pytest.raises(InputError, match=r"nope.json: no such file"):
        load_task(str(tmp_path / "nope.json"))
    p = tmp_path / "t.json"
    p.write_text(json.dumps({"format": TASK_FORMAT, "type": "ball", "radius": 3}))
    assert load_task(str(p)).radius == 3.0

"""The planar formats use the 3-D field validators and limits (issue 10's drift fixes)."""

from __future__ import annotations

import json

import pytest

from exgrasp.errors import InputError
from exgrasp.formats.grasp import load_grasp
from exgrasp.formats.planar import (
    planar_grasp_from_dict,
    planar_grasp_to_dict,
    planar_task,
    planar_task_from_dict,
)
from exgrasp.formats.task import task_from_dict
from exgrasp.planar.model import PlanarGrasp, planar_example
from exgrasp.tol import LIMITS


def _square_hard() -> dict:
    return planar_grasp_to_dict(planar_example("square-3-hard"))


def test_planar_grasp_file_refuses_friction_5000() -> None:
    doc = _square_hard()
    doc["contact_model"]["friction"] = 5000
    expected = rf"g\.json: contact_model\.friction: expected .*<= {LIMITS.friction:g}"
    with pytest.raises(InputError, match=expected):
        planar_grasp_from_dict(doc, "g.json")
    doc["contact_model"]["friction"] = LIMITS.friction  # the limit itself is accepted, as in 3-D
    assert planar_grasp_from_dict(doc, "g.json").models[0].friction == LIMITS.friction


def test_planar_grasp_file_refuses_1500_contacts() -> None:
    doc = _square_hard()
    doc["contacts"] = doc["contacts"][:1] * 1500
    with pytest.raises(InputError, match=rf"g\.json: contacts: expected at most {LIMITS.contacts} contacts, "
                                         "got \"1500 contacts\""):
        planar_grasp_from_dict(doc, "g.json")


def test_planar_gravity_task_refuses_samples_10_7(tmp_path) -> None:
    expected = rf"t\.json: samples: expected an integer >= 1 and <= {LIMITS.task_samples}"
    with pytest.raises(InputError, match=expected):
        planar_task_from_dict({"type": "gravity", "samples": 10**7}, 3, "t.json")
    path = tmp_path / "task.json"
    path.write_text(json.dumps({"type": "gravity", "samples": 10**7}))
    with pytest.raises(InputError, match="samples"):
        planar_task(str(path), 3)
    with pytest.raises(InputError, match="steps"):
        planar_task_from_dict({"type": "rotation", "steps": 10**6}, 3, "t.json")
    assert len(planar_task_from_dict({"type": "gravity", "samples": LIMITS.task_samples}, 3).points) == \
        LIMITS.task_samples


def test_planar_grasp_files_round_trip_through_load_grasp(tmp_path) -> None:
    g = planar_example("square-3-hard")
    path = tmp_path / "g2d.json"
    path.write_text(json.dumps(planar_grasp_to_dict(g)))
    back = load_grasp(str(path))
    assert isinstance(back, PlanarGrasp)
    assert planar_grasp_to_dict(back) == planar_grasp_to_dict(g)
    assert isinstance(load_grasp("builtin:disk-3-frictionless"), PlanarGrasp)


# --------------------------------------------------------------------------- drift from the 3-D limits


@pytest.mark.parametrize(("spec", "message"), [
    ({"type": "ball", "radius": 1e-300}, "t.json: radius: expected a finite number >= 1e-12, "
                                         "got 1e-300"),
    ({"type": "gravity", "magnitude": 1e-300}, "t.json: magnitude: expected a finite number >= "
                                               "1e-12, got 1e-300"),
])
def test_planar_task_sizes_below_1e_12_are_refused_as_in_3d(spec, message) -> None:
    with pytest.raises(InputError) as info:
        planar_task_from_dict(spec, 3, "t.json")
    assert str(info.value) == message
    with pytest.raises(InputError, match="expected a finite number >= 1e-12"):  # the 3-D rule
        task_from_dict(spec, "t.json")


def test_planar_torque_scale_1e_300_is_refused_as_in_3d() -> None:
    doc = _square_hard()
    doc["torque_scale"] = 1e-300
    with pytest.raises(InputError) as info:
        planar_grasp_from_dict(doc, "g.json")
    assert str(info.value) == "g.json: torque_scale: expected a finite number >= 1e-12, got 1e-300"


@pytest.mark.parametrize(("spec", "message"), [
    ({"type": "gravity", "cone_deg": 120}, "t.json: cone_deg: expected a finite number >= 0 and "
                                           "< 90, got 120"),
    ({"type": "rotation", "sweep_deg": 500}, "t.json: sweep_deg: expected a finite number >= 0 and "
                                             "<= 180, got 500"),
    ({"type": "gravity", "up": [0, 0]}, "t.json: up: expected a direction: 2 finite numbers, not "
                                        "both zero, got [0, 0]"),
    ({"type": "rotation", "toward": [0.0, -0.0]}, "t.json: toward: expected a direction: 2 finite "
                                                  "numbers, not both zero, got [0.0, -0.0]"),
])
def test_planar_task_errors_name_the_field_and_the_json_value(spec, message) -> None:
    """As the 3-D task files: ``FILE: field: expected ..., got <the JSON value>`` (not a numpy
    repr, not a ``task.`` prefix)."""
    with pytest.raises(InputError) as info:
        planar_task_from_dict(spec, 3, "t.json")
    assert str(info.value) == message


@pytest.mark.parametrize(("spec", "message"), [
    ({"type": "gravity", "colour": 1}, 't.json: colour: unknown field "colour"; expected one of '),
    ({"type": "rotation", "steps": 0}, "t.json: steps: expected an integer >= 1 and <= 360, got 0"),
])
def test_planar_task_field_errors_name_the_file_once(spec, message) -> None:
    """Once these read ``t.json: t.json: colour: ...`` (a field error re-wrapped with the file)."""
    with pytest.raises(InputError) as info:
        planar_task_from_dict(spec, 3, "t.json")
    assert str(info.value).startswith(message) and str(info.value).count("t.json") == 1

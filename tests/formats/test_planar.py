"""The planar formats use the 3-D field validators and limits (issue 10's drift fixes)."""

from __future__ import annotations

import json

import pytest

from exgrasp.errors import InputError
from exgrasp.formats.fields import MAX_CONTACTS, MAX_FRICTION, MAX_TASK_SAMPLES
from exgrasp.formats.grasp import load_grasp
from exgrasp.formats.planar import (
    planar_grasp_from_dict,
    planar_grasp_to_dict,
    planar_task,
    planar_task_from_dict,
)
from exgrasp.planar.model import PlanarGrasp, planar_example


def _square_hard() -> dict:
    return planar_grasp_to_dict(planar_example("square-3-hard"))


def test_planar_grasp_file_refuses_friction_5000() -> None:
    doc = _square_hard()
    doc["contact_model"]["friction"] = 5000
    expected = rf"g\.json: contact_model\.friction: expected .*<= {MAX_FRICTION:g}"
    with pytest.raises(InputError, match=expected):
        planar_grasp_from_dict(doc, "g.json")
    doc["contact_model"]["friction"] = MAX_FRICTION  # the limit itself is accepted, as in 3-D
    assert planar_grasp_from_dict(doc, "g.json").models[0].friction == MAX_FRICTION


def test_planar_grasp_file_refuses_1500_contacts() -> None:
    doc = _square_hard()
    doc["contacts"] = doc["contacts"][:1] * 1500
    with pytest.raises(InputError, match=rf"g\.json: contacts: expected at most {MAX_CONTACTS} contacts, "
                                         "got \"1500 contacts\""):
        planar_grasp_from_dict(doc, "g.json")


def test_planar_gravity_task_refuses_samples_10_7(tmp_path) -> None:
    expected = rf"t\.json: samples: expected an integer >= 1 and <= {MAX_TASK_SAMPLES}"
    with pytest.raises(InputError, match=expected):
        planar_task_from_dict({"type": "gravity", "samples": 10**7}, 3, "t.json")
    path = tmp_path / "task.json"
    path.write_text(json.dumps({"type": "gravity", "samples": 10**7}))
    with pytest.raises(InputError, match="samples"):
        planar_task(str(path), 3)
    with pytest.raises(InputError, match="steps"):
        planar_task_from_dict({"type": "rotation", "steps": 10**6}, 3, "t.json")
    assert len(planar_task_from_dict({"type": "gravity", "samples": MAX_TASK_SAMPLES}, 3).points) == \
        MAX_TASK_SAMPLES


def test_planar_grasp_files_round_trip_through_load_grasp(tmp_path) -> None:
    g = planar_example("square-3-hard")
    path = tmp_path / "g2d.json"
    path.write_text(json.dumps(planar_grasp_to_dict(g)))
    back = load_grasp(str(path))
    assert isinstance(back, PlanarGrasp)
    assert planar_grasp_to_dict(back) == planar_grasp_to_dict(g)
    assert isinstance(load_grasp("builtin:disk-3-frictionless"), PlanarGrasp)

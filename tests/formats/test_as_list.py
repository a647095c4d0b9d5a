"""``fields.as_list``: the one list validator of the 3-D and planar grasp and task formats (issue 10)."""

from __future__ import annotations

import pytest

from exgrasp.errors import InputError
from exgrasp.formats.fields import Ctx, as_list
from exgrasp.formats.grasp import grasp_from_dict
from exgrasp.formats.planar import planar_grasp_from_dict
from exgrasp.tol import LIMITS


def test_as_list_accepts_and_refuses():
    assert as_list(Ctx("f.json", "w"), [1, 2], "wrenches", 2) == [1, 2]
    with pytest.raises(InputError, match=r"^f\.json: w: expected a non-empty list of wrenches, got \[\]$"):
        as_list(Ctx("f.json", "w"), [], "wrenches", 2)
    with pytest.raises(InputError, match=r"^f\.json: w: expected a non-empty list of wrenches, got 3$"):
        as_list(Ctx("f.json", "w"), 3, "wrenches", 2)
    with pytest.raises(InputError, match=r"^f\.json: w: expected at most 2 wrenches, got \"3 wrenches\"$"):
        as_list(Ctx("f.json", "w"), [1, 2, 3], "wrenches", 2)


@pytest.mark.parametrize("count", [0, LIMITS.contacts + 1])
def test_3d_and_planar_grasps_refuse_the_same_contact_lists_the_same_way(count):
    contact3 = {"position": [0.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}
    contact2 = {"position": [0.0, 0.0], "normal": [1.0, 0.0]}
    doc3 = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
            "contacts": [contact3] * count}
    doc2 = {"format": "exgrasp.grasp2d/1", "contact_model": {"type": "frictionless"},
            "contacts": [contact2] * count}
    messages = []
    for read, doc in ((grasp_from_dict, doc3), (planar_grasp_from_dict, doc2)):
        with pytest.raises(InputError) as info:
            read(doc, "g.json")
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert messages[0].startswith("g.json: contacts: expected ")

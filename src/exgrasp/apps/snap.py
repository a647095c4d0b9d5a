"""``exgrasp snap``: a rough hand-written example moved onto the object's surface.

The rough file is an ``exgrasp.grasp/1`` document whose contacts may lack a
``normal`` and whose positions need only be near the surface. Each position moves
to the nearest surface point and gets the outward normal there; contact models,
names and every other field are kept. Frames: with ``center_of_mass`` in the rough
file, the positions are in the example's frame (the object's centre of mass at that
point); without it, they are taken in the mesh file's own coordinates and the
snapped grasp gets the mesh's centre of mass, so the two frames coincide.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Snapped:
    """A snapped grasp: its JSON document and how far each contact moved (length units)."""

    doc: dict[str, Any]
    moved: NDArray[np.float64]

    @property
    def text(self) -> str:
        """The grasp file's text: the document as indented JSON, ending in a newline."""
        return json.dumps(self.doc, indent=1, allow_nan=False) + "\n"

    def write(self, out: str) -> None:
        """Write the grasp file (:attr:`text`) to ``out``, atomically."""
        from ..formats.atomic import write_atomic

        write_atomic(out, self.text)


def snap_example(rough: str, object_spec: str) -> Snapped:
    """Snap the contacts of the rough grasp file ``rough`` onto ``object_spec``.

    Returns the valid ``exgrasp.grasp/1`` document (validated by the grasp loader,
    with an ``object`` field naming ``object_spec``) and the distances moved, shape (N,).
    Raises :class:`~exgrasp.errors.InputError` naming the file and field of bad input.
    """
    from ..formats.fields import Ctx, as_object, as_vector
    from ..formats.grasp import GRASP_FORMAT, grasp_from_dict, grasp_to_dict
    from ..formats.jsonfile import read_json
    from ..mesh.fit import snap_points
    from ..mesh.load import load_object

    ctx = Ctx(rough)
    data = copy.deepcopy(as_object(ctx, read_json(rough)))
    if data.get("format") != GRASP_FORMAT:
        raise ctx.at("format").fail(f'"{GRASP_FORMAT}"', data.get("format"))
    contacts = data.get("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise ctx.at("contacts").fail("a non-empty list of contacts", contacts)
    obj = load_object(object_spec)
    if "center_of_mass" in data:
        com = as_vector(ctx.at("center_of_mass"), data["center_of_mass"])
    else:
        com = obj.center_of_mass
        data["center_of_mass"] = com.tolist()
    placed = obj.translated(com - obj.center_of_mass)
    points = []
    for i, c in enumerate(contacts):
        ci = ctx.at("contacts").at(i)
        c = as_object(ci, c)
        points.append(as_vector(ci.at("position"), c.get("position")))
    fit = snap_points(placed, np.array(points))
    for c, p, n in zip(contacts, fit.closest, fit.surface_normals, strict=True):
        c["position"] = p.tolist()
        c["normal"] = n.tolist()
    data["object"] = object_spec  # the object it now lies on
    grasp = grasp_from_dict(data, rough)  # validates everything else (models, torque_scale)
    out = grasp_to_dict(grasp)
    for key in ("name", "description", "object"):
        if key in data:
            out[key] = data[key]
    for c_out, c_in in zip(out["contacts"], contacts, strict=True):
        if "name" in c_in:
            c_out["name"] = c_in["name"]
    return Snapped(out, fit.distance)

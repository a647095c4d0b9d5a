"""Built-in example grasps reproducing the paper's setups.

Positions are in metres in the frame of the built-in object they were made on
(centre of mass at the origin), normals outward. Where the paper does not give
coordinates, contacts are placed as its figures show them; see each
description. Contacts on curved objects are projected onto the built-in mesh so
that they lie exactly on its surface with that face's normal.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..core.contact import ContactModel
from ..core.grasp import Grasp
from ..errors import InputError

_OCTA_R = 0.1  # circumradius of the built-in octahedron (m)


def _octahedron_faces() -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Corners (3, 3) and outward normal (3,) of each octahedron face, in +-x, +-y, +-z order."""
    out = []
    for sz in (1, -1):
        for sy in (1, -1):
            for sx in (1, -1):
                corners = np.array([[sx * _OCTA_R, 0, 0], [0, sy * _OCTA_R, 0], [0, 0, sz * _OCTA_R]])
                out.append((corners, np.array([sx, sy, sz]) / np.sqrt(3.0)))
    return out


def _on_faces(bary: list[tuple[float, float, float]], faces) -> tuple[np.ndarray, np.ndarray]:
    pos, nor = [], []
    for corners, normal in faces:
        for b in bary:
            pos.append(np.asarray(b) @ corners)
            nor.append(normal)
    return np.array(pos), np.array(nor)


def octahedron_8(model: ContactModel) -> Grasp:
    """One contact per face of the octahedron, at barycentric (0.5, 0.3, 0.2)
    of the face's (x, y, z) corners, so the grasp is mirror-symmetric through
    the centre (figs. 8-10, 12)."""
    pos, nor = _on_faces([(0.5, 0.3, 0.2)], _octahedron_faces())
    return Grasp(pos, nor, (model,))


def octahedron_12_frictionless() -> Grasp:
    """Three frictionless contacts at the same places on each of the four lower
    faces (fig. 14): not force-closure, but able to support the object."""
    lower = [f for f in _octahedron_faces() if f[1][2] < 0]
    bary = [(0.6, 0.2, 0.2), (0.2, 0.6, 0.2), (0.2, 0.2, 0.6)]
    pos, nor = _on_faces(bary, lower)
    return Grasp(pos, nor, (ContactModel("frictionless", 0.0, 1),))


def _project(object_name: str, targets: NDArray[np.float64]) -> tuple[np.ndarray, np.ndarray]:
    """Closest points on a built-in object's surface and their face normals."""
    import trimesh

    from .builtin import builtin_object

    obj = builtin_object(object_name)
    mesh = trimesh.Trimesh(obj.vertices, obj.faces, process=False)
    points, _, face = trimesh.proximity.closest_point(mesh, targets)
    return points, obj.face_normals[face]


def mug_5() -> Grasp:
    """Five hard contacts, mu 1.0, around the mug's body (fig. 11): the thumb on
    the +y side, three fingers on the -y side opposite it, one finger under the
    bottom edge away from the handle (+x)."""
    r, half = 0.045, 0.05
    targets = np.array([
        [0.0, r, 0.01],                                   # thumb
        [0.02, -r, 0.02], [0.0, -r, -0.005], [-0.02, -r, -0.03],  # fingers
        [-0.025, 0.0, -half - 0.01],                      # under the bottom
    ])
    pos, nor = _project("mug", targets)
    return Grasp(pos, nor, (ContactModel("hard", 1.0, 6),))


def basket_8() -> Grasp:
    """Eight hard contacts, mu 1.0, supporting the basket from below and the
    sides (fig. 2): four under the floor, two on each long side; contacts on
    the -y side mirror those on +y."""
    targets = np.array([
        [0.08, 0.05, -0.2], [-0.08, 0.05, -0.2], [0.08, -0.05, -0.2], [-0.08, -0.05, -0.2],
        [0.06, 0.2, 0.0], [-0.06, 0.2, 0.0], [0.06, -0.2, 0.0], [-0.06, -0.2, 0.0],
    ])
    pos, nor = _project("basket", targets)
    return Grasp(pos, nor, (ContactModel("hard", 1.0, 6),))


def basket_4(height: float) -> Grasp:
    """Four hard contacts, mu 1.0, on the two long sides of the basket at
    ``height`` (m, relative to the centre of mass), mirrored (fig. 3)."""
    targets = np.array([
        [0.07, 0.2, height], [-0.07, 0.2, height], [0.07, -0.2, height], [-0.07, -0.2, height],
    ])
    pos, nor = _project("basket", targets)
    return Grasp(pos, nor, (ContactModel("hard", 1.0, 6),))


BUILTIN_EXAMPLES: dict[str, tuple[str, str, Callable[[], Grasp]]] = {
    "octahedron-8-hard": (
        "octahedron", "8 hard contacts, mu 0.5, L 6, one per face (figs. 9, 10, 12)",
        lambda: octahedron_8(ContactModel("hard", 0.5, 6))),
    "octahedron-8-frictionless": (
        "octahedron", "8 frictionless contacts, one per face (fig. 8)",
        lambda: octahedron_8(ContactModel("frictionless", 0.0, 1))),
    "octahedron-12-frictionless": (
        "octahedron", "12 frictionless contacts on the 4 lower faces, not force-closure (fig. 14)",
        octahedron_12_frictionless),
    "mug-5-hard": (
        "mug", "5 hard contacts, mu 1.0, around the mug's body (fig. 11)", mug_5),
    "basket-8-hard": (
        "basket", "8 hard contacts, mu 1.0, under and beside the basket (fig. 2)", basket_8),
    "basket-4-low": (
        "basket", "4 hard contacts, mu 1.0, low on the long sides (fig. 3 A)",
        lambda: basket_4(-0.01)),
    "basket-4-mid": (
        "basket", "4 hard contacts, mu 1.0, half way up the long sides (fig. 3 B)",
        lambda: basket_4(0.03)),
    "basket-4-high": (
        "basket", "4 hard contacts, mu 1.0, near the rim of the long sides (fig. 3 C)",
        lambda: basket_4(0.07)),
}


def builtin_example(name: str) -> Grasp:
    """The built-in example grasp ``name`` (see ``exgrasp examples``)."""
    entry = BUILTIN_EXAMPLES.get(name)
    if entry is None:
        raise InputError(
            f"builtin:{name}: unknown example; known: {', '.join(sorted(BUILTIN_EXAMPLES))}"
        )
    return entry[2]()


def example_object(name: str) -> str:
    """The built-in object an example was made on."""
    return BUILTIN_EXAMPLES[name][0]

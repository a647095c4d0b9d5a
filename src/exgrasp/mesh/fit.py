"""Does an example grasp sit on an object? Distances to the surface, normals against it, snapping.

Frames. A mesh file has its own coordinates. An example grasp is in *the example's
frame*: the object is used moved so that its centre of mass lies at the example's
``center_of_mass`` (see :func:`exgrasp.regions.place_object`). For the built-ins, whose
centre of mass is the origin, the two frames are one; for a user's mesh whose centre
of mass is ``c``, a point picked in the mesh's own coordinates is in the example's
frame only when the example's ``center_of_mass`` is ``c`` too.

:func:`nearest_on_surface` measures points against the placed surface;
:func:`example_problems` turns that into one sentence per contact that is wrong
(and says when the positions fit the mesh's own frame instead), and
:func:`check_example_on_object` / :func:`report_example_problems` decide whether to
refuse, warn or stay silent; :func:`check_units` warns on a scale mismatch;
:func:`snap_points` moves rough points onto the surface with the outward normal there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.grasp import Grasp
from ..tol import TOL
from .objects import ObjectMesh


@dataclass(frozen=True)
class SurfaceFit:
    """Nearest surface points of some query points.

    Attributes
    ----------
    closest : ndarray, shape (k, 3)
        Nearest point of the surface to each query point (length units of the mesh).
    distance : ndarray, shape (k,)
        Distance to it.
    surface_normals : ndarray, shape (k, 3)
        Outward unit normal of the triangle that point lies on.
    """

    closest: NDArray[np.float64]
    distance: NDArray[np.float64]
    surface_normals: NDArray[np.float64]


def nearest_on_surface(mesh: ObjectMesh, points: ArrayLike) -> SurfaceFit:
    """Nearest surface point, its distance and the outward normal there, for points (k, 3)."""
    import trimesh

    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    closest, distance, face = trimesh.proximity.closest_point(tm, pts)
    return SurfaceFit(np.asarray(closest, dtype=np.float64), np.asarray(distance, dtype=np.float64),
                      mesh.face_normals[np.asarray(face, dtype=np.int64)])


def mesh_size(mesh: ObjectMesh) -> float:
    """The diagonal of the mesh's bounding box (length units), the scale of distance checks."""
    b = mesh.bounds
    return float(np.linalg.norm(b[1] - b[0]))


def snap_points(mesh: ObjectMesh, points: ArrayLike) -> SurfaceFit:
    """Rough points (k, 3) moved to the nearest surface point, with the outward normal there.

    Same as :func:`nearest_on_surface`; ``distance`` is how far each point moved.
    """
    return nearest_on_surface(mesh, points)


def example_problems(grasp: Grasp, placed: ObjectMesh, own: ObjectMesh, name: str) -> tuple[
        list[str], bool]:
    """What is wrong with each contact of ``grasp`` on the object, one sentence per contact.

    Parameters
    ----------
    grasp : Grasp
        In the example's frame.
    placed : ObjectMesh
        The object in the example's frame (centre of mass at the grasp's).
    own : ObjectMesh
        The same object in the mesh file's own coordinates.
    name : str
        How to call the object in messages (the ``--object`` argument).

    Returns
    -------
    problems : list of str
        Empty when every contact lies within ``TOL.surface_distance`` of the
        object's size from the surface with a normal within
        ``TOL.normal_angle_deg`` of the outward normal there.
    definite : bool
        True when the diagnosis is certain and the grasp cannot be meant as it is:
        the positions fit the mesh's own frame (the first sentence says so and what
        ``center_of_mass`` to give), or a contact on the surface has a normal that
        points into the object (more than ``180 - TOL.normal_angle_deg`` degrees from
        the outward normal).
    """
    size = mesh_size(placed)
    far = TOL.surface_distance * size
    cos_ok = np.cos(np.radians(TOL.normal_angle_deg))
    fit = nearest_on_surface(placed, grasp.positions)
    cos = np.einsum("ij,ij->i", fit.surface_normals, grasp.normals)
    problems: list[str] = []
    definite = False
    off = fit.distance > far
    if off.any():
        shift = placed.center_of_mass - own.center_of_mass
        if np.linalg.norm(shift) > far:
            own_fit = nearest_on_surface(own, grasp.positions)
            if not (own_fit.distance > far).any():
                c = ", ".join(f"{x:.6g}" for x in own.center_of_mass)
                problems.append(
                    f"the positions fit the mesh's own frame, not the example's: set the example's "
                    f"center_of_mass to [{c}] (the centre of mass of {name} in its own coordinates; "
                    f"the example has {[float(f'{x:.6g}') for x in grasp.center_of_mass]})")
                definite = True
    for n in range(grasp.n_contacts):
        d = float(fit.distance[n])
        if d > far:
            p = ", ".join(f"{x:.4g}" for x in fit.closest[n])
            problems.append(f"contact {n} is {d:.3g} from the surface of {name} "
                            f"({100 * d / size:.3g} % of its size; nearest surface point [{p}])")
        elif cos[n] < -cos_ok:
            problems.append(f"contact {n}'s normal points into {name} (angle "
                            f"{np.degrees(np.arccos(np.clip(cos[n], -1, 1))):.0f} deg to the outward "
                            "surface normal): normals must point OUT of the object")
            definite = True
        elif cos[n] < cos_ok:
            s = ", ".join(f"{x:.3g}" for x in fit.surface_normals[n])
            problems.append(f"contact {n}'s normal is "
                            f"{np.degrees(np.arccos(np.clip(cos[n], -1, 1))):.0f} deg from the "
                            f"surface normal of {name} there ([{s}])")
    return problems, definite


def check_example_on_object(grasp: Grasp, own: ObjectMesh, object_name: str,
                            example_name: str, made_on: str | None) -> list[str]:
    """Check an example against the object it is used on; refuse or warn, per contact.

    The rule (documented in the README, *Frames*): an example made on another object
    (``made_on`` set and not ``object_name``: a built-in example's own object, or the
    grasp file's ``object`` field) is legitimate cross-object use (the octahedron's
    example on the bowl, fig. 12): its contacts may float, nothing is said. Otherwise a certain mistake (see
    :func:`example_problems`: the positions fit the mesh's own frame, or a normal points
    into the object) raises :class:`~exgrasp.errors.InputError` naming every contact;
    smaller problems (a contact off the surface, a normal far from the surface's) warn.
    Returns the problems found.
    """
    placed = own.translated(grasp.center_of_mass - own.center_of_mass)
    problems, definite = example_problems(grasp, placed, own, object_name)
    if not problems:
        return problems
    report_example_problems(problems, definite, example_name, object_name, made_on)
    return problems


def report_example_problems(problems: list[str], definite: bool, example_name: str,
                            object_name: str, made_on: str | None) -> None:
    """Refuse, warn or stay silent about an example's contact problems (3-D and planar).

    Silent for a cross-object example (``made_on`` names another object: its
    contacts need not touch this one); :class:`InputError` when a mistake is
    ``definite``; otherwise an :class:`ExgraspWarning` naming every problem.
    """
    import warnings

    from ..errors import ExgraspWarning, InputError

    if made_on is not None and not same_object(made_on, object_name):
        return  # legitimate: the example's contacts need not touch another object
    text = "; ".join(problems)
    if definite:
        raise InputError(f"{example_name}: contacts: {text}")
    warnings.warn(f"{example_name}: {text}", ExgraspWarning, stacklevel=3)


def same_object(a: str, b: str) -> bool:
    """Whether two object names mean one object (equal, or the same file name)."""
    import os

    return a == b or os.path.basename(a) == os.path.basename(b)


def example_made_on(example: str) -> str | None:
    """The object an example was made on: a built-in's own object, a grasp file's
    ``object`` field, or None when it says nothing."""
    if example.startswith("builtin:"):
        from .examples import BUILTIN_EXAMPLES, example_object

        name = example[len("builtin:"):]
        return f"builtin:{example_object(name)}" if name in BUILTIN_EXAMPLES else None
    import json

    try:
        with open(example, encoding="utf-8-sig") as fh:
            data = json.load(fh)
    except (OSError, ValueError):
        return None
    made_on = data.get("object") if isinstance(data, dict) else None
    return made_on if isinstance(made_on, str) else None


MILLIMETRE_SIZE = 10.0
"""An object whose bounding-box diagonal exceeds this many length units looks like it is
in millimetres (an object over 10 m across is rare for a grasp)."""


def check_units(grasp: Grasp, obj: ObjectMesh, object_name: str) -> bool:
    """Warn when ``obj`` looks like millimetres while ``grasp.torque_scale`` is 1.

    With lengths in millimetres and ``torque_scale`` 1, torques (N mm) outweigh
    forces a thousandfold and the quality and regions change with the unit; the
    warning names ``"torque_scale": "auto"``. Returns whether it warned.
    """
    import warnings

    from ..errors import ExgraspWarning

    size = mesh_size(obj)
    if grasp.torque_scale == 1.0 and size > MILLIMETRE_SIZE:
        warnings.warn(
            f"{object_name} is {size:.4g} length units across, which looks like millimetres, and "
            'torque_scale is 1: torques then outweigh forces; give "torque_scale": "auto" (or '
            "the object's size) in the example, or use metres", ExgraspWarning, stacklevel=2)
        return True
    return False

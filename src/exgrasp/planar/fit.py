"""Does a planar example grasp sit on an outline? The planar twin of :mod:`exgrasp.mesh.fit`.

Frames as in 3-D: a planar example is in *the example's frame*, where the outline is
moved so that its centre of mass lies at the example's ``center_of_mass`` (see
:func:`exgrasp.regions.planar.placed_outline`); a point picked in the outline file's
own coordinates is in the example's frame only when the two centres of mass agree.

The rules are those of :func:`exgrasp.mesh.fit.check_example_on_object`, with the
same tolerances (``TOL.surface_distance`` of the outline's size, ``TOL.normal_angle_deg``):
refuse only a certain mistake (a normal pointing into the object, positions that fit
the outline's own frame but not the example's), warn for a contact off the outline or
a normal far from the edge's, say nothing for an example made on another object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..tol import TOL
from .model import PlanarGrasp
from .outline import Outline


@dataclass(frozen=True)
class OutlineFit:
    """Nearest boundary points of some query points.

    Attributes
    ----------
    closest : ndarray, shape (k, 2)
        Nearest boundary point of the outline to each query point (length units).
    distance : ndarray, shape (k,)
        Distance to it.
    edge_normals : ndarray, shape (k, 2)
        Outward unit normal of the edge that point lies on.
    """

    closest: NDArray[np.float64]
    distance: NDArray[np.float64]
    edge_normals: NDArray[np.float64]


def nearest_on_outline(outline: Outline, points: ArrayLike,
                       normals: ArrayLike | None = None) -> OutlineFit:
    """Nearest boundary point, its distance and the outward edge normal, for points (k, 2).

    At a vertex two edges are equally near; with ``normals`` (k, 2) given, the edge
    whose normal is closest to the query's normal is taken (a contact exactly on a
    corner of a square may point along either side).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    v = outline.vertices
    seg = np.roll(v, -1, axis=0) - v
    t = seg / outline.edge_lengths[:, None]
    rel = p[:, None, :] - v[None, :, :]
    along = np.clip(np.einsum("pvk,vk->pv", rel, t), 0.0, outline.edge_lengths[None, :])
    foot = v[None, :, :] + along[..., None] * t[None, :, :]
    dist = np.linalg.norm(p[:, None, :] - foot, axis=2)
    best = dist.min(axis=1)
    if normals is None:
        e = np.argmin(dist, axis=1)
    else:
        nq = np.asarray(normals, dtype=np.float64).reshape(-1, 2)
        near = dist <= best[:, None] + TOL.edge_tie * outline.size
        score = np.where(near, nq @ outline.edge_normals.T, -np.inf)
        e = np.argmax(score, axis=1)
    rows = np.arange(len(p))
    return OutlineFit(foot[rows, e], dist[rows, e], outline.edge_normals[e])


def example_problems_on_outline(grasp: PlanarGrasp, placed: Outline, own: Outline,
                                name: str) -> tuple[list[str], bool]:
    """What is wrong with each contact of ``grasp`` on the outline, one sentence per contact.

    Parameters
    ----------
    grasp : PlanarGrasp
        In the example's frame.
    placed : Outline
        The outline in the example's frame (centre of mass at the grasp's).
    own : Outline
        The same outline in its file's own coordinates.
    name : str
        How to call the object in messages (the ``--object`` argument).

    Returns
    -------
    problems : list of str
        Empty when every contact lies within ``TOL.surface_distance`` of the outline's
        size from the boundary with a normal within ``TOL.normal_angle_deg`` of the
        outward edge normal there.
    definite : bool
        True when the positions fit the outline's own frame instead (the first
        sentence says which ``center_of_mass`` to give), or a contact on the boundary
        has a normal more than ``180 - TOL.normal_angle_deg`` degrees from the outward
        normal.
    """
    size = placed.size
    far = TOL.surface_distance * size
    cos_ok = np.cos(np.radians(TOL.normal_angle_deg))
    fit = nearest_on_outline(placed, grasp.positions, grasp.normals)
    cos = np.einsum("ij,ij->i", fit.edge_normals, grasp.normals)
    problems: list[str] = []
    definite = False
    if (fit.distance > far).any():
        shift = placed.center_of_mass - own.center_of_mass
        if np.linalg.norm(shift) > far:
            own_fit = nearest_on_outline(own, grasp.positions, grasp.normals)
            if not (own_fit.distance > far).any():
                c = ", ".join(f"{x:.6g}" for x in own.center_of_mass)
                problems.append(
                    f"the positions fit the outline's own frame, not the example's: set the example's "
                    f"center_of_mass to [{c}] (the centre of mass of {name} in its own coordinates; "
                    f"the example has {[float(f'{x:.6g}') for x in grasp.center_of_mass]})")
                definite = True
    for n in range(grasp.n_contacts):
        d = float(fit.distance[n])
        angle = float(np.degrees(np.arccos(np.clip(cos[n], -1.0, 1.0))))
        if d > far:
            p = ", ".join(f"{x:.4g}" for x in fit.closest[n])
            problems.append(f"contact {n} is {d:.3g} from the outline of {name} "
                            f"({100 * d / size:.3g} % of its size; nearest boundary point [{p}])")
        elif cos[n] < -cos_ok:
            problems.append(f"contact {n}'s normal points into {name} (angle {angle:.0f} deg to the "
                            "outward edge normal): normals must point OUT of the object")
            definite = True
        elif cos[n] < cos_ok:
            s = ", ".join(f"{x:.3g}" for x in fit.edge_normals[n])
            problems.append(f"contact {n}'s normal is {angle:.0f} deg from the edge normal of "
                            f"{name} there ([{s}])")
    return problems, definite


def planar_example_made_on(example: str) -> str | None:
    """The object a planar example was made on: a built-in's own outline, a grasp2d
    file's ``object`` field, or None when it says nothing."""
    if example.startswith("builtin:"):
        from .model import PLANAR_EXAMPLES

        entry = PLANAR_EXAMPLES.get(example[len("builtin:"):])
        return f"builtin:{entry[0]}" if entry is not None else None
    from ..mesh.fit import example_made_on

    return example_made_on(example)


def check_planar_example_on_outline(grasp: PlanarGrasp, own: Outline, object_name: str,
                                    example_name: str, made_on: str | None) -> list[str]:
    """Check a planar example against the outline it is used on; refuse or warn, per contact.

    Same rule as :func:`exgrasp.mesh.fit.check_example_on_object`: an example made on
    another object is not checked; a certain mistake raises
    :class:`~exgrasp.errors.InputError` (one line naming every contact); smaller
    problems warn (:class:`~exgrasp.errors.ExgraspWarning`). Returns the problems found.
    """

    from ..mesh.fit import report_example_problems

    placed = own.translated(grasp.center_of_mass - own.center_of_mass)
    problems, definite = example_problems_on_outline(grasp, placed, own, object_name)
    if not problems:
        return problems
    report_example_problems(problems, definite, example_name, object_name, made_on)
    return problems

"""The one home for numerical tolerances.

Every tolerance is *relative*: it is multiplied by a scale computed from the data
(the largest wrench norm of the example, the size of a mesh), so results do not
change with the unit of length or with ``torque_scale``.

The policy that keeps the guarantee under floating point: every tolerance that
takes part in deciding region membership can only *shrink* regions.

* ``incidence``: a hull facet h is counted in ``rho_{n,l}`` when the extreme lies
  within ``incidence * scale`` of it. Counting a facet that the exact extreme is
  not on adds a constraint, which can only shrink ``W_n``; so this is generous.
* ``membership``: a candidate joins ``W_n`` only when its certified margin
  ``min_h (Y(c) alpha . n_h - eps_h)`` is at least ``membership * scale``, a
  strictly positive threshold above the rounding error of the dot products.
  (One documented exception, ``zero_facet_slack``, relaxes facets through the
  origin that the task does not face, where the guarantee provably survives;
  see ``Family.acceptance``.)
* ``facet_merge``: Qhull triangulates non-simplicial facets; facets whose
  (normal, offset) differ by less than this are one facet.
* ``zero_offset``: a facet with ``d_h <= zero_offset * scale`` passes through
  the origin (``rho_zero``, eq. 22).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Relative tolerances; see the module docstring for how each is used."""

    incidence: float = 1e-9
    membership: float = 1e-12
    facet_merge: float = 1e-10
    zero_offset: float = 1e-10
    unit_normal: float = 1e-3
    """Relative deviation of ``|normal|`` from 1 accepted without a warning (the normal is
    normalised either way). Hand-typed normals such as ``(0.577, 0.577, 0.577)`` (length
    0.99937) or ``(0.5, 0.866, 0)`` (0.99998) meet it."""
    surface_distance: float = 1e-3
    """An example's contact farther than this from the object's surface, relative to the
    diagonal of the object's bounding box, is reported (``exgrasp.mesh.fit``)."""
    normal_angle_deg: float = 30.0
    """An example's normal farther than this (degrees) from the outward surface normal at
    its contact is reported; one farther than ``180 -`` this points into the object."""
    rank: float = 1e-9
    """Relative singular value below which a wrench direction counts as missing."""
    lp: float = 1e-9
    """Feasibility tolerance asked of HiGHS; answers are re-certified exactly."""
    zero_facet_slack: float = 1e-9
    """Largest relaxation of a bound on a facet through the origin that the task
    does not face (quality goal only; see ``Family.acceptance``)."""
    closure_margin: float = 1e-3
    """Default ``eps`` of the ``closure`` goal, relative to the smallest ``d_h > 0``."""
    plane_distance: float = 1e-6
    """Planar faces (``--method project``): largest distance of a triangle vertex from
    its face's plane, relative to the diagonal of the mesh's bounding box. It only
    chooses where eqs. 36-39 are evaluated; patches are certified on the mesh's own
    triangles (see ``exgrasp.regions.faces`` and docs/projection.md)."""
    landing_on: float = 1e-2
    """``--connected``: an example contact within this distance of the object's surface,
    relative to the diagonal of the object's bounding box, lies *on* the object (its region
    is grown from the candidate nearest to it); farther, the example is cross-object."""
    landing_far: float = 0.25
    """``--connected``: an example contact farther than this from the surface (relative to
    the diagonal) is an input error; it names the contact and the distance."""
    touch: float = 1e-6
    """``--connected --method project``: patches closer than this (relative to the
    diagonal) touch; the seed patch holds the landing point within it."""
    plane_angle: float = 1e-5
    """Planar faces: largest angle (radians) between a triangle normal and its face's
    normal; same role as ``plane_distance``."""


TOL = Tolerances()

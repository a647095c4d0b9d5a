"""The one home for tolerances and limits: three frozen dataclasses, one instance each.

* :class:`Tolerances` (``TOL``): *relative* numerical tolerances. Each is multiplied by a
  scale computed from the data (the largest wrench norm of the example, the size of a
  mesh, the length of an outline), or compared with a dimensionless quantity (the sine of
  an angle between unit vectors), so results do not change with the unit of length or
  with ``torque_scale``. They are about floating point and geometry, and the method's
  guarantee depends on them.
* :class:`Limits` (``LIMITS``): bounds on the size and range of what the user gives us
  (file sizes, counts, magnitudes) and floors put on a hand model's links. They are not
  about rounding; they keep bad or hostile input from exhausting memory or time, and the
  error messages quote them.
* :class:`Physics` (``PHYSICS``): *absolute* lengths in metres (and one joint-space step)
  used by ``sim/`` and ``hands/`` on MuJoCo's contacts: penetration, touch, detection
  margin, clearances. A robot hand has a physical size (a 1 mm penetration is 1 mm on any
  object), so unlike ``TOL`` they do not scale with the data.

Three classes rather than one because the three kinds differ in what they multiply
(a data scale, nothing, or metres) and in who may change them: a test may shrink a
limit (``dataclasses.replace(LIMITS, faces=1000)``), while the relative tolerances
are part of the guarantee. Module code reads ``TOL.x``, ``LIMITS.x`` or ``PHYSICS.x``
at call time; no module keeps its own copy (``tests/test_tol.py`` checks for bare
tolerance literals outside this file).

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
    game_reduced_cost: float = 1e-12
    """Batched simplex of the membership games (``core.membership.game``, and the compiled
    ``kernel`` on its normalised tableau): a reduced cost above ``-this`` (times the game
    matrix's scale) counts as optimal. It only decides when to stop pivoting: every answer
    is re-certified from the game matrix, so it costs games, never soundness."""
    game_pivot: float = 1e-11
    """Batched simplex: smallest pivot (times the game matrix's scale) the ratio test takes."""
    kernel_pivot: float = 1e-12
    """Compiled game simplex (``core.membership.kernel``): smallest pivot of its ratio test,
    on the normalised tableau."""
    game_claim: float = 1e-9
    """Batched simplex: an objective below ``-this`` (times the scale) is checked as a reject
    certificate (the facet mixture is re-evaluated exactly)."""
    torque_rounding: float = 1e-14
    """Torques below this fraction of the forces are rounding, not a unit mismatch (the
    hint in a rank error; contacts pushing through the centre of mass have none)."""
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
    verify: float = 1e-9
    """A grasp meets the guarantee when ``Q(C) >= guarantee * (1 - verify)`` (relative to the
    guarantee): ``exgrasp verify``, ``draw`` and the ``guaranteed`` flag of ``simulate``."""
    parallel: float = 1e-9
    """Two unit directions count as parallel when the norm of their cross product (the sine
    of their angle) is below this: a rotation task's ``up`` and ``toward``, in 3-D and in the
    plane alike (dimensionless)."""
    antiparallel: float = 1e-12
    """A unit direction is taken as exactly opposite to +z when their dot product is below
    ``-1 + antiparallel`` (``sim.fingers``; dimensionless)."""
    weld: float = 1e-10
    """Mesh vertices closer than this, relative to the largest extent of the mesh, are one."""
    degenerate_area: float = 1e-14
    """A mesh triangle whose area is at most this times the squared extent of the mesh is
    degenerate and dropped."""
    outline_zero: float = 1e-12
    """An outline edge shorter than this times the outline's coordinate scale is a repeated
    vertex; an outline whose area is at most this times the squared scale has none."""
    flat_polyhedron: float = 1e-9
    """A region polyhedron whose inscribed ball has radius at most this times the wrench
    scale is flat (``regions.space``)."""
    refine: float = 1e-12
    """Planar regions: arc end points are refined to this fraction of the perimeter."""
    edge_tie: float = 1e-6
    """Planar fit: edges whose distance to a contact is within this of the nearest (relative
    to the outline's size) are tied, and the contact's normal picks among them."""
    convex_volume: float = 1e-6
    """A watertight mesh whose volume is within this fraction of its hull's volume is convex
    (``sim.scene``)."""
    piece_volume: float = 1e-9
    """Convex pieces smaller than this fraction of the hull's volume are dropped (flat slivers,
    ``sim.scene``)."""
    ray_interval: float = 1e-9
    """Along a contact normal, collision-piece intervals within this fraction of the mesh's
    size of the contact hold it (``sim.scene``)."""
    face_plane: float = 1e-6
    """Figures: a contact within this distance of a planar patch's plane, relative to the
    object's size, lies on the patch (``apps.figures``)."""
    raster_area: float = 1e-12
    """Pictures: a screen triangle with area at most this (pixels squared) is not drawn;
    it only guards the division by its area."""
    raster_inside: float = 1e-9
    """Pictures: a pixel centre whose barycentric coordinates are all above ``-raster_inside``
    is inside its triangle (so shared edges leave no gap)."""
    ray_det: float = 1e-18
    """Pictures: a ray and a triangle are parallel when the Moeller-Trumbore determinant is at
    most this (squared scene lengths); it only guards the division."""
    ray_offset: float = 1e-9
    """Pictures: a visibility segment stops this far (relative to the scene's radius) short
    of the point it tests, so that the surface it lies on does not hide it."""
    arc_inside: float = 1e-12
    """Planar plots: a unit wrench is drawn inside a region when it meets each bound to within
    this (wrench units of the unit circle)."""


TOL = Tolerances()
"""The relative tolerances every module reads."""


@dataclass(frozen=True)
class Limits:
    """Bounds on input size and range, and floors on a hand model; each is positive.

    The readers refuse input beyond a limit with a one-line error that states it."""

    input_bytes: int = 64 * 2**20
    """Largest JSON input file or JSON line read (bytes; 64 MiB)."""
    magnitude: float = 1e12
    """Largest absolute value of a coordinate, wrench component or parameter in grasp and
    task files (beyond it, products of coordinates overflow the double-precision range the
    method needs); ``1 / magnitude`` is the smallest positive length, radius or force
    magnitude accepted (file units)."""
    real: float = 1e300
    """Largest value of an informative result field (areas, qualities) of a regions file."""
    contacts: int = 1000
    """Most contacts in one grasp file, 3-D or planar."""
    edges: int = 64
    """Most edges of a friction-cone pyramid."""
    friction: float = 100.0
    """Largest friction coefficient (dimensionless)."""
    task_wrenches: int = 10_000
    """Most wrenches of a polytope task."""
    task_samples: int = 1024
    """Most cone samples of a gravity or rotation task."""
    task_steps: int = 360
    """Most sweep steps of a rotation task."""
    joints: int = 1000
    """Most joints in a grasp file's ``posture``."""
    outline_bytes: int = 16 * 2**20
    """Largest outline file (SVG or polygon JSON) read (bytes; 16 MiB)."""
    mesh_bytes: int = 512 * 2**20
    """Largest mesh file read (bytes; 512 MiB)."""
    faces: int = 2_000_000
    """Most triangles of a mesh (about 1.1 kB of memory each while loading)."""
    discs: int = 40_000
    """Most region discs drawn per contact in the HTML viewer (more are subsampled)."""
    attempts: int = 3
    """Most runs of one batch job whose worker died (``batch``)."""
    jobs: int = 1_000_000
    """Most jobs in one batch manifest."""
    link_mass: float = 1e-3
    """Floor on the mass of a hand link (kg), MuJoCo's ``boundmass``."""
    link_inertia: float = 1e-9
    """Floor on the principal inertias of a hand link (kg m^2), MuJoCo's ``boundinertia``."""


LIMITS = Limits()
"""The input limits every reader enforces."""


@dataclass(frozen=True)
class Physics:
    """Absolute contact lengths (m) used on MuJoCo's signed distances by ``sim/`` and
    ``hands/``; each is positive. A negative signed distance is a penetration."""

    penetration: float = 1e-3
    """Deepest hand-object or finger-object penetration (m) of an accepted grasp: a hand
    example deeper than this is warned about, a fitted hand grasp is rejected, and a
    simulated grasp that sinks deeper falls with ``moved; penetration over 1 mm``."""
    detect_margin: float = 2e-3
    """Contact detection margin (m) of the hand geoms when reading contacts."""
    touch: float = 1e-4
    """A link touches the object when its signed distance is at most this (m)."""
    close_penetration: float = 5e-4
    """Deepest penetration (m) a finger-closing step may leave."""
    self_penetration: float = 1e-4
    """Hand-hand penetration (m) counted as a self-collision: it stops the closing joints,
    rejects a fitted grasp and is warned about in a hand example."""
    finger_overlap: float = 1e-4
    """A simulated finger whose clearance is below ``-finger_overlap`` (m) overlaps the object
    away from its contact."""
    deviation: float = 1e-3
    """A contact where the collision surface is further than this (m) from the mesh is warned
    about (``sim.scene``; the default of ``deviation_tol``)."""
    quality_merge: float = 3e-3
    """Contacts of one link closer than this (m) to a kept one may be left out of a hand
    grasp's reported Q (``hands.certify``)."""
    ik_step: float = 1e-4
    """IK iterations stop when a step's norm is below this (joint space: m or rad)."""
    ik_depth: float = 3e-4
    """An IK target is reached when its link point is within this (m) of the aimed depth."""
    ik_deep: float = 2e-4
    """IK: a hand-object contact more than this (m) deeper than the aimed depth penetrates
    and gets a row pushing it out."""
    self_clearance: float = 2e-4
    """Gap (m) the IK aims at between two hand links that collide."""


PHYSICS = Physics()
"""The absolute contact lengths ``sim/`` and ``hands/`` read."""

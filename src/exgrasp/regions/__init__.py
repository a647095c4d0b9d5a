"""Contact regions ``W_n`` on an object's surface (section 8).

:func:`compute_regions` places the object in the example's frame (its centre of
mass on the example's ``center_of_mass``) and runs one of the methods:

* ``sample`` (section 8.1): candidate contacts at area-uniform surface samples
  (or at mesh vertices with vertex normals), each tested against every region;
* ``project`` (section 8.2, eqs. 36-39): region polygons on every planar face
  (coplanar triangles merged), by the certified construction by default.

:mod:`exgrasp.regions.space` maps regions into 3-D space for an expected normal
(section 8.3, eqs. 40-41).
"""

from __future__ import annotations

from .base import Regions, compute_regions, place_object

__all__ = ["Regions", "compute_regions", "place_object"]

"""Contact regions ``W_n`` on an object's surface (section 8).

:func:`compute_regions` places the object in the example's frame (its centre of
mass on the example's ``center_of_mass``) and runs one of the methods:

* ``sample`` (section 8.1): candidate contacts at area-uniform surface samples
  (or at mesh vertices with vertex normals), each tested against every region.
"""

from __future__ import annotations

from .base import Regions, compute_regions, place_object

__all__ = ["Regions", "compute_regions", "place_object"]

"""``exgrasp sample`` and ``exgrasp verify``: grasps drawn from a regions or space file.

One reader for the three results a family leaves: ``regions.json`` (3-D,
``exgrasp.regions/1``), a planar ``regions.json`` (``exgrasp.regions2d/1``) and
``space.json`` (its certified tetrahedra only, issue 9).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..formats.atomic import write_atomic


@dataclass(frozen=True)
class Drawn:
    """Grasps drawn from a result file.

    ``result`` is the loaded file (its ``example``, ``regions``, ``task`` and
    ``guaranteed_quality``); ``grasps`` the drawn grasps, one contact in each region;
    ``to_dict`` turns one of them into its grasp JSON document.
    """

    result: Any
    grasps: list[Any]
    to_dict: Callable[[Any], dict[str, Any]]

    def lines(self) -> str:
        """The grasps as JSON lines (one grasp document per line, each ending in a newline)."""
        return "".join(json.dumps(self.to_dict(g)) + "\n" for g in self.grasps)


def load_drawable(regions_file: str) -> tuple[Any, Callable[..., list[Any]],
                                              Callable[[Any], dict[str, Any]]]:
    """Read a 3-D, planar or space result file: ``(file, draw, to_dict)``, where
    ``draw(example, regions, count, seed)`` draws grasps from it and ``to_dict`` writes one.

    Raises :class:`~exgrasp.errors.InputError` naming the file and field of bad input.
    """
    from ..regions.planar import is_planar_regions_file
    from ..regions.space_file import is_space_file, load_space

    if is_space_file(regions_file):  # certified tetrahedra only (issue 9)
        from ..formats.grasp import grasp_to_dict
        from ..regions.draw import draw_grasps

        return load_space(regions_file), draw_grasps, grasp_to_dict

    if is_planar_regions_file(regions_file):
        from ..formats.planar import planar_grasp_to_dict
        from ..regions.planar import draw_planar_grasps, load_planar_regions

        return load_planar_regions(regions_file), draw_planar_grasps, planar_grasp_to_dict
    from ..formats.grasp import grasp_to_dict
    from ..regions.draw import draw_grasps
    from ..regions.file import load_regions

    return load_regions(regions_file), draw_grasps, grasp_to_dict


def draw_from_file(regions_file: str, count: int, seed: int = 0) -> Drawn:
    """``count`` grasps drawn (seeded by ``seed``) from the result file ``regions_file``."""
    rf, draw, to_dict = load_drawable(regions_file)
    return Drawn(rf, draw(rf.example, rf.regions, count, seed), to_dict)


def write_lines(drawn: Drawn, out: str) -> None:
    """Write the drawn grasps to ``out`` as JSON lines, atomically."""
    write_atomic(out, drawn.lines())


def verify_drawn(drawn: Drawn, progress: Callable[[int], None] | None = None) -> Any:
    """Check every drawn grasp against its file's guarantee (eq. 17).

    Returns :class:`exgrasp.regions.draw.VerifyReport` (``minimum``, ``median``,
    ``failures``, ``all_pass``); ``progress`` is called with the grasps checked so far.
    """
    from ..regions.draw import verify_grasps

    rf = drawn.result
    return verify_grasps(drawn.grasps, rf.task, rf.guaranteed_quality, progress)

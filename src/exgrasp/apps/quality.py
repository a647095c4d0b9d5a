"""``exgrasp quality``: the quality of one grasp, or of every grasp of a JSON-lines file.

Definition 5 (eq. 15) for any grasp, 3-D or planar: :func:`grasp_quality` for a grasp
file or ``builtin:NAME``, :func:`iter_quality_lines` for the output of ``exgrasp sample``
(one grasp JSON per line). With ``object_spec`` torques are taken about the object's
centre of mass (the grasp is in the object's frame), after the grasp is checked against
the mesh or outline.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from ..errors import InputError

LINES_CHUNK = 2048
"""Grasps read, evaluated and printed together in the many-grasps mode."""


def is_grasp_lines(spec: str) -> bool:
    """Whether ``spec`` names a file of grasp JSON lines (see :mod:`exgrasp.formats.grasp_lines`)."""
    from ..formats.grasp_lines import is_grasp_lines as lines

    return lines(spec)


def count_grasp_lines(path: str) -> int:
    """The number of lines of ``path`` (a progress bar's total)."""
    from ..formats.grasp_lines import count_lines

    return count_lines(path)


def grasp_kind(g: Any) -> str:
    """``"3-D"`` or ``"planar (D-D wrench)"``: what a message calls the grasp ``g``."""
    return f"planar ({g.dim}-D wrench)" if hasattr(g, "dim") else "3-D"


def about(g: Any, com: Any) -> Any:
    """The grasp ``g`` with torques about ``com`` (shape (3,) or (2,), length units);
    ``g`` itself when ``com`` is None."""
    if com is None:
        return g
    if hasattr(g, "dim"):  # planar
        return type(g)(g.positions, g.normals, g.models, com, g.torque_scale, g.dim)
    from ..core.grasp import Grasp

    return Grasp(g.positions, g.normals, g.models, com, g.torque_scale)


def object_com(g: Any, object_spec: str | None, example: str | None = None) -> Any:
    """The centre of mass of ``object_spec`` (planar outline or mesh), None without it.

    With ``example`` (the grasp's name), the grasp is checked against the mesh or outline
    first (:func:`exgrasp.mesh.fit.check_example_on_object`,
    :func:`exgrasp.planar.fit.check_planar_example_on_outline`): a certain mistake is an
    :class:`~exgrasp.errors.InputError`.
    """
    if object_spec is None:
        return None
    from ..planar.model import PlanarGrasp

    if isinstance(g, PlanarGrasp):
        from ..formats.polygon import load_outline

        outline = load_outline(object_spec)
        if example is not None:
            from ..planar.fit import check_planar_example_on_outline, planar_example_made_on

            check_planar_example_on_outline(g, outline, object_spec, example,
                                            planar_example_made_on(example))
        return outline.center_of_mass
    from ..mesh.load import load_object

    obj = load_object(object_spec)
    if example is not None:
        from ..mesh.fit import check_example_on_object, example_made_on

        # quality --object takes the grasp in the mesh's own frame (torques about its COM)
        check_example_on_object(about(g, obj.center_of_mass), obj, object_spec, example,
                                example_made_on(example))
    return obj.center_of_mass


def quality_inputs(g: Any, task_spec: str, com: Any) -> tuple[Any, Any]:
    """``(grasp about com, task)``: a planar task (:func:`exgrasp.formats.planar.planar_task`)
    for a planar grasp, :func:`exgrasp.formats.task.load_task` for a 3-D one."""
    from ..planar.model import PlanarGrasp

    if isinstance(g, PlanarGrasp):  # issue 4
        from ..formats.planar import planar_task

        task = planar_task(task_spec, g.dim)
    else:
        from ..formats.task import load_task

        task = load_task(task_spec)
    return about(g, com), task


def check_task_dim(task: Any, dim: int, task_spec: str) -> None:
    """An :class:`~exgrasp.errors.InputError` naming ``--task`` when the task's wrench
    dimension is not the grasp's ``dim`` (issue 5: bad input, not a crash)."""
    if task.dim != dim:
        raise InputError(f"--task {task_spec}: wrench dimension {task.dim} does not match the "
                         f"grasp's {dim}")


def grasp_quality(grasp: str, task_spec: str = "ball",
                  object_spec: str | None = None) -> dict[str, Any]:
    """The quality report of the grasp file or ``builtin:NAME`` ``grasp`` as a JSON dict.

    Keys as :meth:`exgrasp.core.quality.QualityReport.to_dict` (``quality``,
    ``force_closure``, ...). ``task_spec`` is ball, gravity, rotation or a task file;
    ``object_spec`` a mesh, outline or ``builtin:NAME`` whose centre of mass the torques
    are taken about. Raises :class:`~exgrasp.errors.InputError` on bad input.
    """
    from ..core.quality import assess
    from ..formats.grasp import load_grasp

    g = load_grasp(grasp)
    g, task = quality_inputs(g, task_spec, object_com(g, object_spec, grasp))
    w, _, _ = g.extremes()
    check_task_dim(task, w.shape[1], task_spec)
    return assess(w, task).to_dict()


def iter_quality_lines(path: str, task_spec: str = "ball", object_spec: str | None = None,
                       progress: Callable[[int], None] | None = None,
                       chunk: int = LINES_CHUNK) -> Iterator[list[dict[str, Any]]]:
    """The quality reports (JSON dicts) of every grasp line of ``path``, in order, in lists of
    at most ``chunk``: each list is yielded as soon as it is done, so that a bad line
    (an :class:`~exgrasp.errors.InputError` naming its line) stops after the lines before it.

    The file must hold one kind of grasp (3-D, or planar of one wrench dimension).
    ``progress`` is called with the number of grasps done so far.
    """
    from ..core.quality_many import assess_many
    from ..formats.grasp_lines import iter_grasp_lines

    task = first = com = None
    done = 0
    batch: list[tuple[int, Any]] = []

    def flush() -> list[dict[str, Any]]:
        nonlocal done
        step = None if progress is None else (lambda k: progress(done + k))
        reports = assess_many([g for _, g in batch], task, progress=step,
                              names=[f"{path}: line {n}" for n, _ in batch])
        done += len(batch)
        batch.clear()
        return [r.to_dict() for r in reports]

    for number, g in iter_grasp_lines(path):
        if first is None:
            first = g
            com = object_com(g, object_spec)
        elif type(g) is not type(first) or getattr(g, "dim", 6) != getattr(first, "dim", 6):
            raise InputError(f"{path}: line {number}: a {grasp_kind(g)} grasp after "
                             f"{grasp_kind(first)} ones; the file must hold one kind")
        if task is None:
            g, task = quality_inputs(g, task_spec, com)
            check_task_dim(task, g.extremes()[0].shape[1], task_spec)
        else:
            g = about(g, com)
        batch.append((number, g))
        if len(batch) == chunk:
            yield flush()
    if batch:
        yield flush()

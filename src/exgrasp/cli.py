"""The ``exgrasp`` command line.

Exit codes: 0 success, 1 a check failed (``verify``), 2 bad input or usage,
with one line ``exgrasp: error: ...`` on stderr and no traceback.
Heavy modules are imported inside the commands.
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from collections.abc import Callable
from typing import Any

import click

EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2


class _State:
    quiet = False
    verbose = False
    interrupted = False
    terminated = False


def _warn_line(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    if not _State.quiet:
        text = str(message).splitlines()[0] if str(message) else category.__name__
        sys.stderr.write(f"exgrasp: warning: {text}\n")


def _info(text: str) -> None:
    if _State.verbose:
        sys.stderr.write(f"exgrasp: {text}\n")


def _progress(total: float, desc: str) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    """A tqdm bar on a terminal (stderr), nothing when piped or with --quiet.

    The returned callable takes the amount done so far (out of ``total``).
    """
    if _State.quiet or not sys.stderr.isatty() or total <= 0:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, leave=False, file=sys.stderr,
               bar_format="{l_bar}{bar}| {elapsed}<{remaining}")

    def update(done: float) -> None:
        bar.update(done - bar.n)

    return update, bar.close


def _emit(data: Any) -> None:
    click.echo(json.dumps(data, indent=None, allow_nan=False))


def _guard_out(path: str, force: bool, name: str) -> None:
    """Refuse an --out directory that is a file, or that holds ``name`` (without --force)."""
    from .errors import InputError

    target = os.path.join(path, name)
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"--out {path}: exists and is not a directory")
    if os.path.lexists(target) and not force:
        raise InputError(f"--out {path}: {name} already exists; pass --force to overwrite it")


def _guard_file(path: str, force: bool) -> None:
    """Refuse an --out file that exists (without --force) or is a directory."""
    from .errors import InputError

    if os.path.isdir(path):
        raise InputError(f"--out {path}: is a directory, expected a file name")
    if os.path.lexists(path) and not force:
        raise InputError(f"--out {path}: already exists; pass --force to overwrite it")


def _set_quiet(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    if value:
        _State.quiet = True
        _State.verbose = False


def _set_verbose(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    if value and not _State.quiet:
        _State.verbose = True


class _Group(click.Group):
    """A group whose every command also takes ``-q``/``-v`` (issue 11: ``exgrasp regions -v``)."""

    def add_command(self, cmd: click.Command, name: str | None = None) -> None:
        cmd.params.extend([
            click.Option(["-q", "--quiet"], is_flag=True, expose_value=False, callback=_set_quiet,
                         help="No warnings, no progress bars (also before the command)."),
            click.Option(["-v", "--verbose"], is_flag=True, expose_value=False,
                         callback=_set_verbose,
                         help="Say what is being done, on stderr (also before the command)."),
        ])
        super().add_command(cmd, name)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="exgrasp")
@click.option("-q", "--quiet", is_flag=True, help="No warnings, no progress bars.")
@click.option("-v", "--verbose", is_flag=True, help="Say what is being done, on stderr.")
def cli(quiet: bool, verbose: bool) -> None:
    """Many-contact grasp families from one example (Pollard's method).

    Every grasp with one contact in each region of a family is guaranteed
    force-closure, partial force-closure or at least beta times as good as the
    example. Lengths are in the units of the input (metres recommended).
    """
    _State.quiet = quiet
    _State.verbose = verbose and not quiet


# ------------------------------------------------------------------ quality


@cli.command()
@click.argument("grasp")
@click.option("--task", "task_spec", default="ball", show_default=True,
              help="ball, gravity, rotation or a task JSON file.")
@click.option("--object", "object_spec", default=None,
              help="Mesh path or builtin:NAME: take the centre of mass from it.")
def quality(grasp: str, task_spec: str, object_spec: str | None) -> None:
    """Quality Q(G) of a grasp (Definition 5, eq. 15) and whether it is force-closure.

    GRASP is a grasp JSON file or builtin:NAME, or a file of one grasp JSON per
    line (the output of `exgrasp sample`: *.jsonl, or a file not named *.json
    whose first line is a whole grasp): then one JSON line per grasp, printed as
    they are done (a bad line stops there, exit 2). With --object, torques are
    taken about the object's centre of mass (the grasp is in the object's
    frame). A grasp whose wrenches do not span the wrench space is evaluated in
    its span (rank < 6): Q = 0 for a task that leaves it.
    """
    from .core.quality import assess
    from .formats.grasp import load_grasp
    from .formats.grasp_lines import is_grasp_lines

    if is_grasp_lines(grasp):
        _quality_lines(grasp, task_spec, object_spec)
        return
    g = load_grasp(grasp)
    g, task = _quality_inputs(g, task_spec, object_spec, _object_com(g, object_spec, grasp))
    w, _, _ = g.extremes()
    _check_task_dim(task, w.shape[1], task_spec)
    _emit(assess(w, task).to_dict())


def _object_com(g: Any, object_spec: str | None, example: str | None = None) -> Any:
    """The centre of mass of --object (planar outline or mesh), None without it.

    With ``example`` (the grasp's name), the grasp is checked against the mesh or outline
    first (:func:`exgrasp.mesh.fit.check_example_on_object`,
    :func:`exgrasp.planar.fit.check_planar_example_on_outline`).
    """
    if object_spec is None:
        return None
    from .planar.model import PlanarGrasp

    if isinstance(g, PlanarGrasp):
        from .formats.polygon import load_outline

        outline = load_outline(object_spec)
        if example is not None:
            from .planar.fit import check_planar_example_on_outline, planar_example_made_on

            check_planar_example_on_outline(g, outline, object_spec, example,
                                            planar_example_made_on(example))
        return outline.center_of_mass
    from .mesh.load import load_object

    obj = load_object(object_spec)
    if example is not None:
        from .mesh.fit import check_example_on_object, example_made_on

        # quality --object takes the grasp in the mesh's own frame (torques about its COM)
        check_example_on_object(_about(g, obj.center_of_mass), obj, object_spec, example,
                                example_made_on(example))
    return obj.center_of_mass


def _quality_inputs(g: Any, task_spec: str, object_spec: str | None, com: Any) -> tuple:
    """``(grasp about com, task)``: a planar task for a planar grasp."""
    planar = _planar_quality_inputs(g, task_spec, None)  # issue 4
    if planar is not None:
        g, task, _ = planar
    else:
        from .formats.task import load_task

        task = load_task(task_spec)
    return _about(g, com), task


def _about(g: Any, com: Any) -> Any:
    """The grasp with torques about ``com`` (unchanged when None)."""
    if com is None:
        return g
    if hasattr(g, "dim"):  # planar
        return type(g)(g.positions, g.normals, g.models, com, g.torque_scale, g.dim)
    from .core.grasp import Grasp

    return Grasp(g.positions, g.normals, g.models, com, g.torque_scale)


def _check_task_dim(task: Any, dim: int, task_spec: str) -> None:
    if task.dim != dim:  # issue 5: a mismatched task is bad input, not a crash
        from .errors import InputError

        raise InputError(f"--task {task_spec}: wrench dimension {task.dim} does not match the "
                         f"grasp's {dim}")


_LINES_CHUNK = 2048
"""Grasps read, evaluated and printed together in the many-grasps mode of ``quality``."""


def _quality_lines(path: str, task_spec: str, object_spec: str | None) -> None:
    """``exgrasp quality grasps.jsonl``: one JSON line per grasp, in order, as they are done."""
    from .core.quality_many import assess_many
    from .errors import InputError
    from .formats.grasp_lines import count_lines, iter_grasp_lines

    total = count_lines(path) if (sys.stderr.isatty() and not _State.quiet) else 0
    update, close = _progress(total, "quality")
    task = first = com = None
    done = 0
    chunk: list[Any] = []

    def flush() -> None:
        nonlocal done
        step = None if update is None else (lambda k: update(done + k))
        reports = assess_many([g for _, g in chunk], task, progress=step,
                              names=[f"{path}: line {n}" for n, _ in chunk])
        click.echo("".join(json.dumps(r.to_dict(), allow_nan=False) + "\n" for r in reports),
                   nl=False)
        done += len(chunk)
        chunk.clear()

    try:
        for number, g in iter_grasp_lines(path):
            if first is None:
                first = g
                com = _object_com(g, object_spec)
            elif type(g) is not type(first) or getattr(g, "dim", 6) != getattr(first, "dim", 6):
                raise InputError(f"{path}: line {number}: a {_kind(g)} grasp after "
                                 f"{_kind(first)} ones; the file must hold one kind")
            if task is None:
                g, task = _quality_inputs(g, task_spec, object_spec, com)
                _check_task_dim(task, g.extremes()[0].shape[1], task_spec)
            else:
                g = _about(g, com)
            chunk.append((number, g))
            if len(chunk) == _LINES_CHUNK:
                flush()
        if chunk:
            flush()
    finally:
        close()


def _kind(g: Any) -> str:
    return f"planar ({g.dim}-D wrench)" if hasattr(g, "dim") else "3-D"


def _positive(ctx: click.Context, param: click.Parameter, value: float | None) -> float | None:
    """A finite number > 0 (issue 5: a negative --epsilon would void the closure guarantee)."""
    import math

    if value is not None and not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"expected a finite number > 0, got {value}", ctx, param)
    return value


def _family_options(command: Callable) -> Callable:
    """The options that define a family: --task, --goal, --beta, --epsilon."""
    for option in reversed([
        click.option("--task", "task_spec", default="ball", show_default=True,
                     help="ball, gravity, rotation or a task JSON file."),
        click.option("--goal", type=click.Choice(["quality", "any-task", "closure"]),
                     default="quality", show_default=True),
        click.option("--beta", type=float, default=0.8, show_default=True, callback=_positive,
                     help="Guaranteed fraction of the example's quality (> 0)."),
        click.option("--epsilon", type=float, default=None, callback=_positive,
                     help="closure goal: the facet margin eps (default 1e-3 of the smallest d_h)."),
    ]):
        command = option(command)
    return command


# ------------------------------------------------------------------ regions


@cli.command()
@click.argument("example")
@click.option("--object", "object_spec", required=True, help="Mesh path or builtin:NAME.")
@_family_options
@click.option("--method", type=click.Choice(["sample", "project"]), default="sample",
              show_default=True,
              help="sample: test surface samples (sec. 8.1); project: exact polygons on the "
                   "planar faces (sec. 8.2).")
@click.option("--samples", type=click.IntRange(1, 10_000_000), default=20000, show_default=True,
              help="Surface samples (candidate contacts); with --method project, points drawn "
                   "from each region's patches (at most 2000).")
@click.option("--at", type=click.Choice(["area", "vertices"]), default="area", show_default=True,
              help="Candidates at area-uniform samples or at mesh vertices.")
@click.option("--wrench-samples", "wrench_samples", type=click.IntRange(1, 10_000), default=None,
              help="--method project: J wrench samples on the friction pyramid's boundary "
                   "[default: its edges, 6].")
@click.option("--construction", type=click.Choice(["certified", "hull"]), default="certified",
              show_default=True,
              help="--method project: certified patches (every point passes the exact test) or "
                   "the paper's hull (eqs. 38-39, not guaranteed with friction).")
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
@click.option("--connected", is_flag=True,
              help="Keep per contact the connected part of its region that holds the example's "
                   "contact (grown from it; vertices by mesh edges, area samples within "
                   "--radius, patches that touch).")
@click.option("--radius", type=float, default=None,
              help="--connected with area samples: neighbour radius, m [default: twice the mean "
                   "sample spacing].")
@click.option("--out", required=True, help="Output directory (regions.json goes there).")
@click.option("--force", is_flag=True, help="Overwrite an existing regions.json.")
@click.option("--no-pictures", "no_pictures", is_flag=True,
              help="Write regions.json only: no regions.png/.glb (planar: no plots).")
def regions(example: str, object_spec: str, task_spec: str, goal: str, beta: float,
            epsilon: float | None, method: str, samples: int, at: str,
            wrench_samples: int | None, construction: str, seed: int, connected: bool,
            radius: float | None, out: str, force: bool, no_pictures: bool) -> None:
    """Contact regions of the family of EXAMPLE on an object (section 8).

    EXAMPLE is a grasp JSON file or builtin:NAME. Writes OUT/regions.json (and
    regions.png, regions.glb unless --no-pictures) and prints a one-line JSON
    summary (an empty region's reason in empty_reasons). Each contact is first
    checked against the object's surface (distance, normal): a certain mistake
    (positions in the mesh's own frame, inward normals) exits 2.
    """
    from .errors import InputError

    if beta is not None and not beta > 0:
        raise InputError(f"--beta: expected a number > 0, got {beta}")
    if samples < 1:
        raise InputError(f"--samples: expected an integer >= 1, got {samples}")
    if epsilon is not None and not (0 < epsilon < float("inf")):
        raise InputError(f"--epsilon: expected a finite number > 0, got {epsilon}")
    if _is_planar(example, object_spec):  # planar example or polygon object (issue 4)
        if connected:
            raise InputError("--connected: only for 3-D examples and objects, not planar ones")
        _planar_regions(example, object_spec, task_spec, goal, beta, epsilon, method, samples, at,
                        out, force, plots=not no_pictures)
        return
    from .apps.pipeline import run_regions

    _guard_out(out, force, "regions.json")
    update, close = _progress(1, "regions")
    try:
        extra = ({"wrench_samples": wrench_samples, "construction": construction}
                 if method == "project" else {})
        if connected:
            extra["connected"] = True
            if radius is not None:
                if not (0 < radius < float("inf")):
                    raise InputError(f"--radius: expected a finite number > 0 (m), got {radius}")
                extra["radius"] = radius
        summary = run_regions(example, object_spec, task_spec, goal, beta, method, samples,
                              seed, out, at=at, epsilon=epsilon, progress=update,
                              extra_options=extra, render=not no_pictures, info=_info)
    finally:
        close()
    summary.pop("_regions")
    _emit(summary)


# ------------------------------------------------------------------ snap


@cli.command()
@click.argument("rough")
@click.option("--object", "object_spec", required=True, help="Mesh path or builtin:NAME.")
@click.option("--out", default=None, help="Write the grasp here instead of stdout.")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def snap(rough: str, object_spec: str, out: str | None, force: bool) -> None:
    """Move ROUGH's contacts onto the object: a valid grasp file for your own object.

    ROUGH is an exgrasp.grasp/1 file whose contacts need only a position near the
    surface (normals may be left out). Each moves to the nearest surface point and
    gets the outward normal there; contact models are kept. Without center_of_mass
    in ROUGH, positions are in the mesh file's own coordinates and the result gets
    the mesh's centre of mass. Prints {"out", "moved", "max_moved"} (--out), or the
    grasp on stdout and how far each contact moved on stderr.
    """
    from .apps.snap import snap_example
    from .formats.atomic import write_atomic

    if out:
        _guard_file(out, force)
    result = snap_example(rough, object_spec)
    text = json.dumps(result.doc, indent=1, allow_nan=False) + "\n"
    moved = [float(d) for d in result.moved]
    if out:
        write_atomic(out, text)
        _emit({"out": out, "moved": moved, "max_moved": max(moved)})
    else:
        click.echo(text, nl=False)
        if not _State.quiet:
            for n, d in enumerate(moved):
                sys.stderr.write(f"exgrasp: contact {n} moved {d:.4g}\n")


# ------------------------------------------------------------------ sample / verify


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--count", type=click.IntRange(1, 10_000_000), default=10, show_default=True)
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
@click.option("--out", default=None, help="Write the JSON lines here instead of stdout.")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def sample(regions_file: str, count: int, seed: int, out: str | None, force: bool) -> None:
    """Draw grasps from regions.json: one grasp JSON per line."""
    from .formats.atomic import write_atomic

    if out:
        _guard_file(out, force)
    rf, draw, to_dict = _drawable(regions_file)
    grasps = draw(rf.example, rf.regions, count, seed)
    _info(f"drew {len(grasps)} grasps from {regions_file} (seed {seed})")
    lines = "".join(json.dumps(to_dict(g)) + "\n" for g in grasps)
    if out:
        write_atomic(out, lines)
    else:
        click.echo(lines, nl=False)


def _drawable(regions_file: str):  # noqa: ANN202 - (file, draw function, to-JSON function)
    """Read a spatial, planar or space regions file, with the matching grasp drawer and writer."""
    from .regions.planar import is_planar_regions_file
    from .regions.space_file import is_space_file, load_space

    if is_space_file(regions_file):  # certified tetrahedra only (issue 9)
        from .formats.grasp import grasp_to_dict
        from .regions.draw import draw_grasps

        return load_space(regions_file), draw_grasps, grasp_to_dict

    if is_planar_regions_file(regions_file):
        from .formats.planar import planar_grasp_to_dict
        from .regions.planar import draw_planar_grasps, load_planar_regions

        return load_planar_regions(regions_file), draw_planar_grasps, planar_grasp_to_dict
    from .formats.grasp import grasp_to_dict
    from .regions.draw import draw_grasps
    from .regions.file import load_regions

    return load_regions(regions_file), draw_grasps, grasp_to_dict


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--count", type=click.IntRange(1, 10_000_000), default=1000, show_default=True)
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
def verify(regions_file: str, count: int, seed: int) -> None:
    """Draw grasps from regions.json and check Q(C) >= the guarantee (eq. 17).

    Prints min / median / all_pass as JSON; exits 1 if any grasp falls short.
    """
    import time

    from .regions.draw import verify_grasps

    rf, draw, _ = _drawable(regions_file)
    grasps = draw(rf.example, rf.regions, count, seed)
    _info(f"drew {len(grasps)} grasps from {regions_file} (seed {seed}); checking each against "
          f"the guarantee {rf.guaranteed_quality:.6g}")
    t0 = time.perf_counter()
    update, close = _progress(len(grasps), "verify")
    try:
        report = verify_grasps(grasps, rf.task, rf.guaranteed_quality, update)
    finally:
        close()
    _info(f"checked {len(grasps)} grasps, {report.failures} below the guarantee "
          f"({time.perf_counter() - t0:.2f} s)")
    _emit(report.to_dict())
    if not report.all_pass:
        sys.stderr.write(
            f"exgrasp: check failed: {report.failures} of {len(grasps)} grasps fall below the "
            f"guaranteed quality {rf.guaranteed_quality:.6g}\n"
        )
        sys.exit(EXIT_CHECK_FAILED)


# ------------------------------------------------------------------ listings / demo


@cli.command()
def objects() -> None:
    """List the built-in objects."""
    from .mesh.builtin import BUILTIN_OBJECTS
    from .planar.outline import BUILTIN_OUTLINES

    for name, text in BUILTIN_OBJECTS.items():
        click.echo(f"builtin:{name}\t{text}")
    for name, text in BUILTIN_OUTLINES.items():
        click.echo(f"builtin:{name}\t(planar outline) {text}")


@cli.command()
def examples() -> None:
    """List the built-in example grasps."""
    from .mesh.examples import BUILTIN_EXAMPLES
    from .planar.model import PLANAR_EXAMPLES

    for name, (obj, text, _) in BUILTIN_EXAMPLES.items():
        click.echo(f"builtin:{name}\t(on builtin:{obj})\t{text}")
    for name, (obj, text, _) in PLANAR_EXAMPLES.items():
        click.echo(f"builtin:{name}\t(planar, on builtin:{obj})\t{text}")


@cli.command()
@click.option("--out", default="demo-output", show_default=True)
@click.option("--count", type=click.IntRange(1, 10_000_000), default=1000, show_default=True,
              help="Grasps drawn per case to check the guarantee.")
@click.option("--force", is_flag=True, help="Overwrite the results of an earlier demo in OUT.")
def demo(out: str, count: int, force: bool) -> None:
    """Run the paper's main setups on built-ins and print a table."""
    from .apps.demo import run_demo

    _guard_out(out, force, "summary.json")
    ok = run_demo(out, count, echo=click.echo, progress=_progress)
    if not ok:
        sys.exit(EXIT_CHECK_FAILED)


# ------------------------------------------------------------------ projection and space (issue 3)


def _floats(text: str, count: int, option: str) -> list[float]:
    """``count`` comma-separated finite numbers from ``text``, or an InputError naming ``option``."""
    from .errors import InputError

    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != count or not all(v == v and abs(v) != float("inf") for v in vals):
        raise InputError(f"{option}: expected {count} comma-separated numbers, got {text!r}")
    return vals


@cli.command()
@click.argument("example")
@_family_options
@click.option("--normal", "normals", multiple=True, metavar="NX,NY,NZ",
              help="Expected outward surface normal for every contact; repeat to intersect over "
                   "several [default: each contact's own example normal].")
@click.option("--bounds", default=None, metavar="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
              help="Box the regions are clipped to, in the example's frame [default: a cube "
                   "about the centre of mass, 1.5 times the farthest contact away].")
@click.option("--wrench-samples", "wrench_samples", type=click.IntRange(1, 10_000), default=None,
              help="J wrench samples on the friction pyramid's boundary [default: its edges].")
@click.option("--depth", type=click.IntRange(0, 6), default=2, show_default=True,
              help="Splits of a tetrahedron the exact check could not certify whole.")
@click.option("--out", required=True, help="Output directory (space.json goes there).")
@click.option("--force", is_flag=True, help="Overwrite an existing space.json.")
def space(example: str, task_spec: str, goal: str, beta: float, epsilon: float | None,
          normals: tuple[str, ...], bounds: str | None, wrench_samples: int | None, depth: int,
          out: str, force: bool) -> None:
    """Where in 3-D space each contact's region lies for expected normals (sec. 8.3, eq. 41).

    For each contact of EXAMPLE (a grasp JSON file or builtin:NAME): the
    polyhedron of positions where a surface with the given outward normal(s)
    would be in region n, clipped to --bounds. Without --normal, contact n's
    expected normal is its own example normal. Only certified geometry is the
    region: 'pieces' (certified tetrahedra), and the polyhedron itself when
    every point of it passed ('status': certified); an uncertified polyhedron is
    kept as 'outer_bound' and never sampled. 'exgrasp sample' and 'verify'
    accept space.json and draw from the pieces only. Frictionless regions are
    infinite extrusions along the normal, clipped. Writes OUT/space.json and
    prints a one-line JSON summary.
    """
    from .core.family import Family
    from .errors import InputError
    from .formats.atomic import write_atomic
    from .formats.grasp import load_grasp
    from .formats.jsonfile import dumps
    from .formats.task import load_task
    from .regions.space import space_regions, space_to_dict

    if not beta > 0:
        raise InputError(f"--beta: expected a number > 0, got {beta}")
    _guard_out(out, force, "space.json")
    f = [_floats(t, 3, "--normal") for t in normals] or None
    _info("expected normals: " + ("each contact's own example normal" if f is None else
                                  f"{f} for every contact"))
    box = None
    if bounds is not None:
        b = _floats(bounds, 6, "--bounds")
        box = [b[:3], b[3:]]
    g = load_grasp(example)
    t0 = time.perf_counter()
    fam = Family.build(g, load_task(task_spec), goal, beta, closure_margin=epsilon)
    _info(f"family of {example}: {g.n_contacts} contacts, example quality "
          f"{fam.example_quality:.6g}, guarantee {fam.guaranteed_quality:.6g} "
          f"({time.perf_counter() - t0:.2f} s)")
    t0 = time.perf_counter()
    result = space_regions(fam, f, box, wrench_samples, depth)
    _info(f"space regions of {len(result.regions)} contacts (depth {depth}): "
          + ", ".join(f"{r.index} {r.status}" for r in result.regions)
          + f" ({time.perf_counter() - t0:.2f} s)")
    doc = space_to_dict(result, example_source=example, task_source=task_spec)
    path = os.path.join(out, "space.json")
    write_atomic(path, dumps(doc))
    _info(f"wrote {path}")
    _emit({"out": path, "guaranteed_quality": doc["guaranteed_quality"],
           "volumes": [c["volume"] for c in doc["contacts"]],
           "status": [c["status"] for c in doc["contacts"]],
           "certified": [c["certified"] for c in doc["contacts"]],
           "certified_volumes": [c["certified_volume"] for c in doc["contacts"]],
           "outer_bound_volumes": [c["outer_bound"]["volume"] if "outer_bound" in c else None
                                   for c in doc["contacts"]],
           "empty_regions": [c["index"] for c in doc["contacts"] if c["empty"]],
           "failed_regions": [c["index"] for c in doc["contacts"] if c["status"] == "failed"],
           "note": doc["note"], "timings": doc["timings"]})


# ------------------------------------------------------------------ pictures and viewer (issue 4)


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--out", default=None, help="PNG to write [default: regions.png beside REGIONS].")
@click.option("--views", default="front,back", show_default=True,
              help="Comma-separated: front, back, side, other-side, top, bottom, +x, -x, +y, -y, "
                   "+z, -z, or AZ:EL in degrees (camera azimuth from +x about z, elevation).")
@click.option("--size", default="512x512", show_default=True, help="Pixels of each view, WxH.")
@click.option("--supersample", type=int, default=3, show_default=True,
              help="Sub-samples per pixel along each axis (anti-aliasing; 1 is off).")
@click.option("--object", "object_spec", default=None,
              help="Mesh path or builtin:NAME instead of the file's object.source.")
@click.option("--glb", "glb_out", default=None,
              help="Also write the regions as glTF binary to this path.")
@click.option("--force", is_flag=True, help="Overwrite an existing PNG (and --glb file).")
def render(regions_file: str, out: str | None, views: str, size: str, supersample: int,
           object_spec: str | None, glb_out: str | None, force: bool) -> None:
    """Draw regions.json as a PNG: shaded object, regions in colour, example contacts, legend.

    REGIONS is a regions.json file or the directory holding one, or a space.json
    of `exgrasp space` (its certified pieces in 3-D, default space.png beside
    it). Headless: a software z-buffer, no display or GPU needed. Refuses to
    overwrite a file without --force. Prints the path written.
    """
    from .pictures.compose import save_png
    from .pictures.render import parse_size, parse_views
    from .pictures.scene import region_scene, render_regions

    vs = parse_views(views)
    sz = parse_size(size)
    src, kind = _picture_source(regions_file, "render")
    if kind == "space":
        from .errors import InputError
        from .pictures.space_plot import render_space

        if object_spec is not None or glb_out is not None:
            raise InputError(f"{src}: a space.json has no object: --object and --glb apply to "
                             "regions.json only")
        if out is None:
            out = os.path.join(os.path.dirname(os.path.abspath(src)), "space.png")
        _guard_file(out, force)
        _info(f"rendering {src} ({', '.join(v.name for v in vs)}, {sz[0]}x{sz[1]} per view)")
        save_png(render_space(src, views=vs, size=sz, supersample=supersample), out)
        click.echo(out)
        return
    if out is None:
        out = os.path.join(os.path.dirname(os.path.abspath(src)), "regions.png")
    _guard_file(out, force)
    if glb_out:
        _guard_file(glb_out, force)
    _info(f"rendering {src} ({', '.join(v.name for v in vs)}, {sz[0]}x{sz[1]} per view)")
    scene = region_scene(src, object_spec=object_spec)
    save_png(render_regions(scene, views=vs, size=sz, supersample=supersample), out)
    click.echo(out)
    if glb_out:
        from .pictures.glb import export_glb

        click.echo(export_glb(scene, glb_out))


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--out", default=None, help="HTML file to write [default: regions.html beside REGIONS].")
@click.option("--object", "object_spec", default=None,
              help="Mesh path or builtin:NAME instead of the file's object.source.")
@click.option("--open", "open_it", is_flag=True, help="Open the page in the default web browser.")
@click.option("--force", is_flag=True, help="Overwrite an existing HTML file.")
def view(regions_file: str, out: str | None, object_spec: str | None, open_it: bool,
         force: bool) -> None:
    """Write a self-contained interactive 3-D viewer (one HTML file, works offline).

    Orbit by dragging, zoom with the wheel, toggle each contact's region, hover
    for the contact index and region area. Refuses to overwrite a file without
    --force. Prints the path written.
    """
    from .pictures.viewer import write_viewer

    src, kind = _picture_source(regions_file, "view")
    if kind == "space":
        from .errors import InputError

        raise InputError(f"{src}: the viewer shows regions.json on an object; draw a space.json "
                         f"with: exgrasp render {regions_file}")
    if out is None:
        out = os.path.join(os.path.dirname(os.path.abspath(src)), "regions.html")
    _guard_file(out, force)
    path = write_viewer(src, out, object_spec=object_spec)
    click.echo(path)
    if open_it:
        import pathlib
        import webbrowser

        if not webbrowser.open(pathlib.Path(path).resolve().as_uri()):
            warnings.warn(f"could not open a web browser; open {path} by hand", stacklevel=1)



def _picture_source(regions_file: str, command: str) -> tuple[str, str]:
    """``(file, kind)`` for render/view: kind ``regions`` or ``space``; a planar result is an
    InputError that names the planar pictures (issue 11)."""
    from .errors import InputError
    from .formats.jsonfile import json_format
    from .regions.planar import PLANAR_REGIONS_FORMAT
    from .regions.space_file import SPACE_FORMATS

    src = regions_file
    if os.path.isdir(regions_file):
        src = os.path.join(regions_file, "regions.json")
        if not os.path.exists(src) and os.path.exists(os.path.join(regions_file, "space.json")):
            src = os.path.join(regions_file, "space.json")
    fmt = json_format(src)
    if fmt in SPACE_FORMATS:
        return src, "space"
    if fmt == PLANAR_REGIONS_FORMAT:
        here = os.path.dirname(os.path.abspath(src))
        raise InputError(
            f"{src}: format: {fmt} is a planar result; `exgrasp {command}` draws 3-D regions. Its "
            f"pictures are {os.path.join(here, 'force_space.png')} and "
            f"{os.path.join(here, 'outline.png')}, written by `exgrasp regions` (rerun it with "
            "--force to redraw them)")
    return src, "regions"

# ------------------------------------------------------------------ planar grasps and figures (issue 4)


def _is_planar(example: str, object_spec: str) -> bool:
    """Whether ``exgrasp regions`` takes the planar path (planar example or polygon object)."""
    from .formats.planar import is_planar_example
    from .formats.polygon import is_outline_spec

    return is_planar_example(example) or is_outline_spec(object_spec)


def _planar_quality_inputs(g: Any, task_spec: str, object_spec: str | None) -> tuple | None:
    """For a planar grasp: ``(grasp, planar task, None)``, the grasp moved onto the outline's
    centre of mass when ``--object`` names one; None for a 3-D grasp."""
    from .formats.planar import planar_task
    from .planar.model import PlanarGrasp

    if not isinstance(g, PlanarGrasp):
        return None
    if object_spec is not None:
        from .formats.polygon import load_outline

        com = load_outline(object_spec).center_of_mass
        g = type(g)(g.positions, g.normals, g.models, com, g.torque_scale, g.dim)
    return g, planar_task(task_spec, g.dim), None


def _planar_regions(example: str, object_spec: str, task_spec: str, goal: str, beta: float,
                    epsilon: float | None, method: str, samples: int, at: str, out: str,
                    force: bool, plots: bool = True) -> None:
    """The planar branch of ``exgrasp regions``: regions.json (exgrasp.regions2d/1) and two plots."""
    from .apps.pipeline import run_planar_regions
    from .errors import InputError

    if method != "sample":
        raise InputError(f"--method {method}: planar regions are computed by sampling the outline only")
    if at != "area":
        raise InputError(f"--at {at}: planar candidates are evenly spaced along the outline; "
                         "use the default --at area")
    _guard_out(out, force, "regions.json")
    _info(f"planar regions of {example} on {object_spec} ({samples} outline samples)")
    update, close = _progress(1, "regions")
    try:
        summary = run_planar_regions(example, object_spec, task_spec, goal, beta, samples, out,
                                     epsilon=epsilon, progress=update, plots=plots)
    finally:
        close()
    summary.pop("_regions")
    _emit(summary)


@cli.command()
@click.option("--out", default="figures", show_default=True, help="Gallery directory.")
@click.option("--only", default=None,
              help="Comma-separated figure ids to make (for example 5,7,13); all by default.")
@click.option("--fast", is_flag=True,
              help="A quick preview: fewer samples and drawn grasps, smaller pictures.")
@click.option("--samples", type=int, default=None,
              help="Surface samples per 3-D case (default 20000, 2000 with --fast).")
@click.option("--count", type=int, default=None,
              help="Grasps drawn per distribution in fig. 13 (default 1000, 100 with --fast).")
@click.option("--force", is_flag=True, help="Overwrite a gallery already in OUT.")
def figures(out: str, only: str | None, fast: bool, samples: int | None, count: int | None,
            force: bool) -> None:
    """Reproduce the paper's figures from built-ins: OUT/index.html and PNGs.

    Figures 2, 3, 5-14, with the parameters the captions state; each caption
    gives the measured numbers next to the paper's. Prints a JSON summary.
    """
    from .apps.figures import FIGURE_IDS, make_gallery, parse_only

    ids = parse_only(only)
    _guard_out(out, force, "index.html")
    total = len(ids) if ids else len(FIGURE_IDS)
    update, close = _progress(total, "figures")
    _info(f"making {total} figure(s) in {out}" + (" (--fast)" if fast else ""))
    t0 = time.perf_counter()
    try:
        summary = make_gallery(out, ids, fast=fast, samples=samples, count=count, progress=update,
                               info=_info)
    finally:
        close()
    _info(f"made {len(summary.get('figures', []))} figure(s) ({time.perf_counter() - t0:.1f} s); "
          f"wrote {os.path.join(out, 'index.html')}")
    _emit(summary)

# ------------------------------------------------------------------ schemas and robustness (issue 5)


@cli.command()
@click.argument("name", required=False)
@click.option("--check", "check_file", default=None, metavar="FILE",
              help="Instead of printing the schema, validate FILE against it (exit 2 if invalid).")
def schema(name: str | None, check_file: str | None) -> None:
    """Print the JSON Schema of a file format: grasp, task, regions, batch.

    Without NAME, list the schemas. With --check FILE, read FILE as the
    loaders do (every check of the schema and the few it cannot express) and
    print "FILE: valid"; without NAME the schema is the one FILE's "format"
    field names (planar grasps and results and space.json are read by their
    loaders too).
    """
    from .formats.jsonfile import read_json
    from .formats.schemas import load_schema, schema_names, schema_text

    if name is None and check_file is not None:
        name = _check_by_format(check_file)
        if name is None:
            click.echo(f"{check_file}: valid")
            return
    if name is None:
        for n in schema_names():
            click.echo(f"{n}\t{load_schema(n).get('title', '')}")
        return
    text = schema_text(name)
    if check_file is None:
        click.echo(text, nl=False)
        return
    data = read_json(check_file)
    if name == "grasp":
        from .formats.grasp import grasp_from_dict

        grasp_from_dict(data, check_file)
    elif name == "task":
        from .formats.task import task_from_dict

        task_from_dict(data, check_file)
    elif name == "regions":
        from .regions.file import regions_from_dict

        regions_from_dict(data, check_file)
    elif name == "batch":  # the manifest's loader: no jsonschema needed (issue 11)
        from .apps.batch.manifest import load_manifest

        load_manifest(check_file)
        _schema_errors_if_installed(data, name, check_file)
    else:
        from .errors import InputError
        from .formats.schemas import schema_errors

        try:
            errors = schema_errors(data, name, check_file)
        except ImportError:
            from .errors import install_hint

            raise InputError(
                f"schema {name}: checking it here needs the jsonschema package "
                f"({install_hint('test')})"
            ) from None
        if errors:
            raise InputError(errors[0])
    click.echo(f"{check_file}: valid")


def _schema_errors_if_installed(data: Any, name: str, check_file: str) -> None:
    """Also check ``data`` against the JSON Schema where ``jsonschema`` is installed."""
    from .errors import InputError
    from .formats.schemas import schema_errors

    try:
        errors = schema_errors(data, name, check_file)
    except ImportError:  # the loader has checked everything the schema says
        return
    if errors:
        raise InputError(errors[0])


_CHECK_FORMATS = {
    "exgrasp.grasp/1": "grasp", "exgrasp.task/1": "task", "exgrasp.regions/1": "regions",
    "exgrasp.batch/1": "batch", "exgrasp.grasp2d/1": "planar grasp",
    "exgrasp.regions2d/1": "planar regions", "exgrasp.space/1": "space", "exgrasp.space/2": "space",
}
"""``format`` -> what ``exgrasp schema --check FILE`` (no NAME) reads the file as."""


def _check_by_format(check_file: str) -> str | None:
    """``exgrasp schema --check FILE``: the schema FILE's ``format`` names, or None when FILE
    (a planar or space file, which has no schema) was validated here by its loader."""
    from .errors import InputError
    from .formats.jsonfile import read_json

    data = read_json(check_file)
    fmt = data.get("format") if isinstance(data, dict) else None
    kind = _CHECK_FORMATS.get(fmt) if isinstance(fmt, str) else None
    if kind is None:
        raise InputError(f"{check_file}: format: expected one of {', '.join(_CHECK_FORMATS)}, got "
                         f"{fmt!r}; or name the schema: exgrasp schema NAME --check {check_file}")
    if kind in ("grasp", "task", "regions", "batch"):
        return kind  # the same checks as `exgrasp schema KIND --check FILE`
    if kind == "planar grasp":
        from .formats.planar import load_planar_grasp

        load_planar_grasp(check_file)
    elif kind == "planar regions":
        from .regions.planar import load_planar_regions

        load_planar_regions(check_file)
    else:
        from .regions.space_file import load_space

        load_space(check_file)
    return None


# ------------------------------------------------------------------ batch (issue 6)


def _batch_bar() -> tuple[Callable[[int, int, int], None] | None, Callable[[], None]]:
    """One tqdm bar over jobs (ETA, failures so far) on a terminal; nothing otherwise."""
    if _State.quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    state: dict[str, Any] = {}

    def update(done: int, total: int, failed: int) -> None:
        bar = state.get("bar")
        if bar is None:
            bar = state["bar"] = tqdm(total=total, initial=done, desc="batch", unit="job",
                                      file=sys.stderr, dynamic_ncols=True)
        bar.set_postfix_str(f"failed {failed}", refresh=False)
        bar.update(done - bar.n)

    def close() -> None:
        if "bar" in state:
            state["bar"].close()

    return update, close


def _batch_info(manifest: str, engine: str, bar: Callable[[int, int, int], None] | None
                ) -> Callable[[int, int, int], None]:
    """``progress(done, total, failed)`` for ``-v``: a stage line when the jobs are known, then
    one line per finished job (and the bar, when there is one)."""
    state = {"started": False}

    def update(done: int, total: int, failed: int) -> None:
        if not state["started"]:
            state["started"] = True
            _info(f"batch {manifest}: {total} jobs, {done} kept by --resume, {total - done} to run "
                  f"(engine {engine})")
        else:
            _info(f"job {done} of {total} finished ({failed} failed so far)")
        if bar is not None:
            bar(done, total, failed)

    return update


@cli.command()
@click.argument("manifest")
@click.option("--out", required=True,
              help="Output directory: jobs/<job-id>/regions.json, summary.csv, plan.json.")
@click.option("--workers", type=int, default=None,
              help="Worker processes [default: number of cores]; with --engine dask and no "
                   "--scheduler, the LocalCluster's size.")
@click.option("--engine", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="local: a process pool here; dask: dask.distributed (pip install -e '.[dask]' "
                   "in the checkout).")
@click.option("--scheduler", default=None,
              help="Address of a running Dask scheduler (tcp://HOST:8786) [default: a LocalCluster "
                   "on this machine].")
@click.option("--resume", is_flag=True,
              help="Keep jobs whose regions.json is complete and valid; redo the rest.")
@click.option("--force", is_flag=True, help="Redo every job in an OUT that already holds a batch.")
def batch(manifest: str, out: str, workers: int | None, engine: str, scheduler: str | None,
          resume: bool, force: bool) -> None:
    """Run every job of a batch MANIFEST (exgrasp.batch/1 JSON).

    Each job writes OUT/jobs/<job-id>/regions.json; OUT/summary.csv (and
    summary.parquet with pyarrow) has one row per job. A failing job is recorded
    and never stops the others. Prints a one-line JSON summary; exits 1 if any
    job failed.
    """
    from .apps.batch.driver import run_batch

    update, close = _batch_bar()
    if _State.verbose:
        update = _batch_info(manifest, engine, update)
    try:
        report = run_batch(manifest, out, workers=workers, engine=engine, scheduler=scheduler,
                           resume=resume, force=force, progress=update)
    finally:
        close()
    _info(f"batch done: {report.ok} of {report.total} jobs ok, {report.failed} failed, "
          f"{report.resumed} kept by --resume ({report.seconds:.1f} s)")
    _emit(report.to_dict())
    if report.failed:
        sys.stderr.write(f"exgrasp: check failed: {report.failed} of {report.total} jobs failed; "
                         f"see {os.path.join(report.out, 'summary.csv')}\n")
        sys.exit(EXIT_CHECK_FAILED)


# ------------------------------------------------------------------ hands (issue 13)


@cli.group()
def hand() -> None:
    """Robot hands: models, example grasps from a hand, certified hand grasps.

    Needs the sim extra (pip install -e '.[sim]' in the checkout). HAND is an MJCF (.xml)
    or URDF (.urdf) file, or builtin:exhand. Lengths in metres.
    """


@hand.command("info")
@click.argument("hand_spec", metavar="HAND")
def hand_info_cmd(hand_spec: str) -> None:
    """Joints (with limits), root and candidate contact links of HAND, as JSON."""
    from .hands.app import run_info

    click.echo(json.dumps(run_info(hand_spec), indent=1, allow_nan=False))


@hand.command("example")
@click.argument("hand_spec", metavar="HAND")
@click.option("--object", "object_spec", default=None, help="Mesh path or builtin:NAME.")
@click.option("--pose", default=None,
              help="exgrasp.handpose/1 JSON (wrist pose in the object frame, joints by name), "
                   "or builtin:exhand-box-fingertip. Without it, --close starts from the default "
                   "pre-grasp.")
@click.option("--close", is_flag=True,
              help="Move the wrist toward the object until it touches, then close the fingers "
                   "until their links touch.")
@click.option("--out", required=True, help="Grasp file to write (exgrasp.grasp/1 with links).")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def hand_example_cmd(hand_spec: str, object_spec: str | None, pose: str | None, close: bool,
                     out: str, force: bool) -> None:
    """An example grasp from HAND on an object: contacts with their links, posture kept."""
    from .hands.app import run_example

    _guard_file(out, force)
    _emit(run_example(hand_spec, object_spec, pose, close, out))


@hand.command("fit")
@click.argument("regions_file", metavar="REGIONS")
@click.option("--hand", "hand_spec", required=True, help="MJCF/URDF file or builtin:exhand.")
@click.option("--count", type=click.IntRange(1, 100_000), default=10, show_default=True)
@click.option("--tries", type=click.IntRange(1, 10_000_000), default=None,
              help="Most configurations to try [default: 20 x count].")
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
@click.option("--object", "object_spec", default=None,
              help="The mesh, when regions.json's object.source is not readable from here.")
@click.option("--simulate/--no-simulate", default=True, show_default=True,
              help="Check every returned grasp in simulation (docs/hands.md).")
@click.option("--out", required=True, help="Output directory (handgrasps.json goes there).")
@click.option("--force", is_flag=True, help="Overwrite an existing handgrasps.json.")
def hand_fit_cmd(regions_file: str, hand_spec: str, count: int, tries: int | None, seed: int,
                 object_spec: str | None, simulate: bool, out: str, force: bool) -> None:
    """Certified hand grasps from REGIONS (whose example came from `hand example`).

    Every returned grasp's actual contacts, read back from MuJoCo, lie in their
    regions: Q(C) >= beta Q(G). Unreachable regions are not an error: the
    summary says "0 of K found in M tries" and why.
    """
    from .hands.app import run_fit

    _guard_out(out, force, "handgrasps.json")
    _emit(run_fit(regions_file, hand_spec, count, out, seed=seed, tries=tries, simulate=simulate,
                  object_spec=object_spec))


@hand.command("view")
@click.argument("handgrasps", metavar="HANDGRASPS")
@click.option("--grasp", type=click.IntRange(0, None), default=0, show_default=True,
              help="Which grasp of the file.")
@click.option("--out", default=None, help="HTML file to write [default: hand.html beside HANDGRASPS].")
@click.option("--glb", "glb_out", default=None, help="Also write the scene as glTF binary here.")
@click.option("--regions", default=None,
              help="regions.json of the fit [default: the file's regions field, else beside it].")
@click.option("--object", "object_spec", default=None,
              help="The mesh, when object.source is not readable from here.")
def hand_view_cmd(handgrasps: str, grasp: int, out: str | None, glb_out: str | None,
                  regions: str | None, object_spec: str | None) -> None:
    """Interactive 3-D viewer (one HTML file) of a hand grasp: object, regions and the hand.

    HANDGRASPS is a handgrasps.json or the directory holding one. Prints the paths written.
    """
    from .hands.app import run_view

    for path in run_view(handgrasps, grasp, out, glb_out, regions, object_spec):
        click.echo(path)


# ------------------------------------------------------------------ physics check (issue 12)


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--count", type=click.IntRange(1, 1_000_000), default=100, show_default=True,
              help="Grasps drawn from the regions (and random ones with --compare).")
@click.option("--seed", type=click.IntRange(0, 2**63 - 2), default=0, show_default=True)
@click.option("--compare", type=click.Choice(["random"]), default=None,
              help="Also simulate grasps with each contact anywhere on the surface.")
@click.option("--mass", type=float, default=0.1, show_default=True, callback=_positive,
              help="Object mass, kg (the load is its weight per unit task wrench).")
@click.option("--decompose", "method", type=click.Choice(["auto", "coacd", "hull"]), default="auto",
              show_default=True, help="Collision pieces of a concave mesh (CoACD, cached) or its hull.")
@click.option("--out", default=None, help="Directory for simulate.json and simulate.png "
                                          "[default: beside REGIONS].")
@click.option("--force", is_flag=True, help="Overwrite an existing simulate.json.")
def simulate(regions_file: str, count: int, seed: int, compare: str | None, mass: float, method: str,
             out: str | None, force: bool) -> None:
    """Run grasps drawn from regions.json in MuJoCo with the guarantee's force budget.

    Prints the hold rates; writes simulate.json and simulate.png. Needs the
    [sim] extra. See docs/simulation.md.
    """
    from .sim import require_mujoco

    require_mujoco()
    from .sim.protocol import SimParams
    from .sim.report import summary_line, write_results
    from .sim.run import simulate as run_simulation

    src = os.path.join(regions_file, "regions.json") if os.path.isdir(regions_file) else regions_file
    if out is None:
        out = os.path.dirname(os.path.abspath(src))
    _guard_out(out, force, "simulate.json")
    sets = 2 if compare else 1
    update, close = _progress(count * sets, "simulate")
    try:
        res = run_simulation(src, count=count, seed=seed, compare=compare, params=SimParams(mass=mass),
                             method=method, progress=update)
    finally:
        close()
    data = write_results(res, out)
    click.echo(f"{summary_line(data)}; wrote {os.path.join(out, 'simulate.json')}")


# ------------------------------------------------------------------ entry point


EXIT_INTERNAL = 70


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanup (temporary files) runs."""


def _on_sigterm(signum: int, frame: Any) -> None:  # noqa: ARG001
    """Raise :class:`_Terminated`, remembered: like a ^C, a SIGTERM that lands
    while trimesh imports its optional modules is swallowed there and resurfaces
    as another exception (``ImportError: initialization failed``)."""
    _State.terminated = True
    raise _Terminated()


def main(argv: list[str] | None = None) -> None:
    """Console entry point with the exit-code contract.

    0 success, 1 a check failed, 2 bad input (one line ``exgrasp: error: ...``),
    70 an internal error (a bug; one line, the traceback with
    ``EXGRASP_DEBUG=1``), 130 interrupted (SIGINT), 143 terminated (SIGTERM).
    """
    import signal
    import threading

    from .errors import ExgraspError

    warnings.showwarning = _warn_line
    warnings.simplefilter("default")
    old_term = old_int = None
    _State.interrupted = False
    _State.terminated = False
    if threading.current_thread() is threading.main_thread():
        old_term = signal.signal(signal.SIGTERM, _on_sigterm)
        old_int = signal.signal(signal.SIGINT, _on_sigint)
    try:
        _main(argv, ExgraspError)
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if old_int is not None:
            signal.signal(signal.SIGINT, old_int)


def _on_sigint(signum: int, frame: Any) -> None:
    """Python's own ^C behaviour, remembered: a library that swallows the
    KeyboardInterrupt (trimesh wraps exceptions raised while importing its
    optional modules) must not turn an interruption into an "internal error"."""
    _State.interrupted = True
    raise KeyboardInterrupt


def _main(argv: list[str] | None, ExgraspError: type) -> None:  # noqa: N803
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        # click's own main() would print a blank line on ^C even into a pipe: not one line
        with cli.make_context("exgrasp", args) as ctx:
            cli.invoke(ctx)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except (click.exceptions.Abort, KeyboardInterrupt, EOFError):
        if sys.stderr.isatty():
            sys.stderr.write("\n")  # closes the terminal's ^C echo
        sys.stderr.write("exgrasp: error: interrupted\n")
        sys.exit(130)
    except BrokenPipeError:  # stdout closed early (``exgrasp sample ... | head``)
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - nothing more is written
        except OSError:  # pragma: no cover
            pass
        sys.exit(141)
    except click.ClickException as exc:
        msg = " ".join(exc.format_message().split())
        sys.stderr.write(f"exgrasp: error: {msg}\n")
        sys.exit(EXIT_BAD_INPUT)
    except ExgraspError as exc:
        msg = " ".join(str(exc).split())
        sys.stderr.write(f"exgrasp: error: {msg}\n")
        sys.exit(EXIT_BAD_INPUT)
    except _Terminated:
        sys.stderr.write("exgrasp: error: terminated\n")
        sys.exit(143)
    except MemoryError:
        sys.stderr.write("exgrasp: error: out of memory (an input too large for this machine?)\n")
        sys.exit(EXIT_BAD_INPUT)
    except Exception as exc:  # noqa: BLE001 - the one place that turns bugs into one line
        if _State.terminated:  # the SIGTERM was swallowed below us and resurfaced as this
            sys.stderr.write("exgrasp: error: terminated\n")
            sys.exit(143)
        if _State.interrupted:  # the ^C was swallowed below us and resurfaced as this
            sys.stderr.write("exgrasp: error: interrupted\n")
            sys.exit(130)
        if os.environ.get("EXGRASP_DEBUG"):
            raise
        msg = " ".join(str(exc).split())[:300]
        sys.stderr.write(f"exgrasp: internal error: {type(exc).__name__}: {msg} (this is a bug; "
                         "EXGRASP_DEBUG=1 shows the traceback)\n")
        sys.exit(EXIT_INTERNAL)
    sys.exit(0)


if __name__ == "__main__":  # pragma: no cover
    main()

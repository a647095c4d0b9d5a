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
    from .apps.quality import grasp_quality, is_grasp_lines

    if is_grasp_lines(grasp):
        _quality_lines(grasp, task_spec, object_spec)
        return
    _emit(grasp_quality(grasp, task_spec, object_spec))


def _quality_lines(path: str, task_spec: str, object_spec: str | None) -> None:
    """``exgrasp quality grasps.jsonl``: one JSON line per grasp, in order, as they are done."""
    from .apps.quality import count_grasp_lines, iter_quality_lines

    total = count_grasp_lines(path) if (sys.stderr.isatty() and not _State.quiet) else 0
    update, close = _progress(total, "quality")
    try:
        for reports in iter_quality_lines(path, task_spec, object_spec, progress=update):
            click.echo("".join(json.dumps(r, allow_nan=False) + "\n" for r in reports), nl=False)
    finally:
        close()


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
    from .apps.regions import check_planar_options, is_planar_run, region_options
    from .errors import InputError

    if beta is not None and not beta > 0:
        raise InputError(f"--beta: expected a number > 0, got {beta}")
    if samples < 1:
        raise InputError(f"--samples: expected an integer >= 1, got {samples}")
    if epsilon is not None and not (0 < epsilon < float("inf")):
        raise InputError(f"--epsilon: expected a finite number > 0, got {epsilon}")
    if is_planar_run(example, object_spec):  # planar example or polygon object (issue 4)
        from .apps.pipeline import run_planar_regions

        check_planar_options(method, at, connected)
        _guard_out(out, force, "regions.json")
        _info(f"planar regions of {example} on {object_spec} ({samples} outline samples)")
        update, close = _progress(1, "regions")
        try:
            summary = run_planar_regions(example, object_spec, task_spec, goal, beta, samples,
                                         out, epsilon=epsilon, progress=update,
                                         plots=not no_pictures)
        finally:
            close()
        summary.pop("_regions")
        _emit(summary)
        return
    from .apps.pipeline import run_regions

    _guard_out(out, force, "regions.json")
    update, close = _progress(1, "regions")
    try:
        extra = region_options(method, wrench_samples, construction, connected, radius)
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

    if out:
        _guard_file(out, force)
    result = snap_example(rough, object_spec)
    moved = [float(d) for d in result.moved]
    if out:
        result.write(out)
        _emit({"out": out, "moved": moved, "max_moved": max(moved)})
    else:
        click.echo(result.text, nl=False)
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
    from .apps.draw import draw_from_file, write_lines

    if out:
        _guard_file(out, force)
    drawn = draw_from_file(regions_file, count, seed)
    _info(f"drew {len(drawn.grasps)} grasps from {regions_file} (seed {seed})")
    if out:
        write_lines(drawn, out)
    else:
        click.echo(drawn.lines(), nl=False)


@cli.command()
@click.argument("regions_file", metavar="REGIONS")
@click.option("--count", type=click.IntRange(1, 10_000_000), default=1000, show_default=True)
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
def verify(regions_file: str, count: int, seed: int) -> None:
    """Draw grasps from regions.json and check Q(C) >= the guarantee (eq. 17).

    Prints min / median / all_pass as JSON; exits 1 if any grasp falls short.
    """
    from .apps.draw import draw_from_file, verify_drawn

    drawn = draw_from_file(regions_file, count, seed)
    n, guarantee = len(drawn.grasps), drawn.result.guaranteed_quality
    _info(f"drew {n} grasps from {regions_file} (seed {seed}); checking each against "
          f"the guarantee {guarantee:.6g}")
    t0 = time.perf_counter()
    update, close = _progress(n, "verify")
    try:
        report = verify_drawn(drawn, update)
    finally:
        close()
    _info(f"checked {n} grasps, {report.failures} below the guarantee "
          f"({time.perf_counter() - t0:.2f} s)")
    _emit(report.to_dict())
    if not report.all_pass:
        sys.stderr.write(
            f"exgrasp: check failed: {report.failures} of {n} grasps fall below the "
            f"guaranteed quality {guarantee:.6g}\n"
        )
        sys.exit(EXIT_CHECK_FAILED)


# ------------------------------------------------------------------ listings / demo


@cli.command()
def objects() -> None:
    """List the built-in objects."""
    from .apps.builtins import builtin_objects

    for spec, text in builtin_objects():
        click.echo(f"{spec}\t{text}")


@cli.command()
def examples() -> None:
    """List the built-in example grasps."""
    from .apps.builtins import builtin_examples

    for spec, where, text in builtin_examples():
        click.echo(f"{spec}\t{where}\t{text}")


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
    from .apps.space import run_space
    from .errors import InputError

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
    _emit(run_space(example, out, task_spec, goal, beta, epsilon, f, box, wrench_samples, depth,
                    info=_info))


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
    from .apps import pictures

    vs, sz = pictures.parse_picture_options(views, size)
    source = pictures.picture_source(regions_file, "render")
    pictures.check_render_options(source, object_spec, glb_out)
    if out is None:
        out = source.default_png
    _guard_file(out, force)
    if glb_out:
        _guard_file(glb_out, force)
    _info(f"rendering {source.path} ({', '.join(v.name for v in vs)}, {sz[0]}x{sz[1]} per view)")
    for path in pictures.render_pictures(source, out, vs, sz, supersample, object_spec, glb_out):
        click.echo(path)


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
    from .apps.pictures import open_in_browser, viewer_source, write_html_viewer

    source = viewer_source(regions_file)
    if out is None:
        out = source.beside("regions.html")
    _guard_file(out, force)
    path = write_html_viewer(source, out, object_spec=object_spec)
    click.echo(path)
    if open_it:
        open_in_browser(path)


# ------------------------------------------------------------------ planar grasps and figures (issue 4)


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
    from .apps.schema import schema_list, schema_text, validate_file

    if check_file is not None:
        validate_file(check_file, name)
        click.echo(f"{check_file}: valid")
        return
    if name is None:
        for n, title in schema_list():
            click.echo(f"{n}\t{title}")
        return
    click.echo(schema_text(name), nl=False)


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
@click.option("--approach", default=None,
              type=click.Choice(["shortest", "+x", "-x", "+y", "-y", "+z", "-z"]),
              help="With --close and no --pose: close from this one pre-grasp (the side of the "
                   "object; shortest: its shortest bounding-box axis) instead of trying 24 and "
                   "keeping the best (docs/hands.md).")
@click.option("--out", required=True, help="Grasp file to write (exgrasp.grasp/1 with links).")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def hand_example_cmd(hand_spec: str, object_spec: str | None, pose: str | None, close: bool,
                     approach: str | None, out: str, force: bool) -> None:
    """An example grasp from HAND on an object: contacts with their links, posture kept."""
    from .hands.app import run_example

    _guard_file(out, force)
    summary = run_example(hand_spec, object_spec, pose, close, out, approach=approach)
    pre = summary.get("pregrasp")
    if pre is not None:
        for c in pre["candidates"]:
            _info(f"pre-grasp {c['candidate']}: " + (c["failure"] if "failure" in c else
                  f"force closure {'yes' if c['force_closure'] else 'no'}, Q {c['quality']:.4g}, "
                  f"{c['links']} links, {c['contacts']} contacts"))
        _info(f"pre-grasp: chose {pre['chosen']} of {pre['tried']} tried "
              f"({pre['force_closure_candidates']} force-closure)")
    _emit(summary)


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
@click.option("--workers", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Worker processes sharing the tries. The grasps found depend on the seed "
                   "and on whether N is 1 (one stream) or more (a stream per try, the same "
                   "for every N >= 2); docs/hands.md.")
@click.option("--out", required=True, help="Output directory (handgrasps.json goes there).")
@click.option("--force", is_flag=True, help="Overwrite an existing handgrasps.json.")
def hand_fit_cmd(regions_file: str, hand_spec: str, count: int, tries: int | None, seed: int,
                 object_spec: str | None, simulate: bool, workers: int, out: str,
                 force: bool) -> None:
    """Certified hand grasps from REGIONS (whose example came from `hand example`).

    Every returned grasp's actual contacts, read back from MuJoCo, lie in their
    regions: Q(C) >= beta Q(G). Unreachable regions are not an error: the
    summary says "0 of K found in M tries" and why.
    """
    from .hands.app import run_fit

    _guard_out(out, force, "handgrasps.json")
    update, close = _progress(count, "hand fit")
    try:
        summary = run_fit(regions_file, hand_spec, count, out, seed=seed, tries=tries,
                          simulate=simulate, object_spec=object_spec, workers=workers,
                          progress=update)
    finally:
        close()
    _emit(summary)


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
    from .apps.simulate import run_simulate, simulate_paths, simulate_summary

    src, out = simulate_paths(regions_file, out)
    _guard_out(out, force, "simulate.json")
    sets = 2 if compare else 1
    update, close = _progress(count * sets, "simulate")
    try:
        data = run_simulate(src, out, count=count, seed=seed, compare=compare, mass=mass,
                            method=method, progress=update)
    finally:
        close()
    click.echo(simulate_summary(data, out))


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
    # An unclosed file in a library (threadpoolctl reading /proc/self/maps when a
    # SIGTERM lands) is the library's business, not the user's: Python hides these too.
    warnings.filterwarnings("ignore", category=ResourceWarning)
    old_term = old_int = None
    _State.interrupted = False
    _State.terminated = False
    _State.quiet = _State.verbose = False  # -q / -v of an earlier in-process call must not leak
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
        from .errors import ArgumentError

        msg = " ".join((exc.cli_message() if isinstance(exc, ArgumentError) else str(exc)).split())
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

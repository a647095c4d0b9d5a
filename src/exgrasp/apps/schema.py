"""``exgrasp schema``: the JSON Schemas of the file formats, and checking a file.

:func:`validate_file` reads a file as the loaders do (every check of the schema and the
few it cannot express); without a schema name it reads the file by its ``format``
field, planar grasps and results and ``space.json`` included (they have no schema,
their loaders check them).
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError

CHECK_FORMATS = {
    "exgrasp.grasp/1": "grasp", "exgrasp.task/1": "task", "exgrasp.regions/1": "regions",
    "exgrasp.batch/1": "batch", "exgrasp.grasp2d/1": "planar grasp",
    "exgrasp.regions2d/1": "planar regions", "exgrasp.space/1": "space", "exgrasp.space/2": "space",
}
"""``format`` -> what ``exgrasp schema --check FILE`` (no NAME) reads the file as."""


def schema_list() -> list[tuple[str, str]]:
    """``(name, title)`` of every schema."""
    from ..formats.schemas import load_schema, schema_names

    return [(n, load_schema(n).get("title", "")) for n in schema_names()]


def schema_text(name: str) -> str:
    """The JSON Schema ``name`` as text (an :class:`~exgrasp.errors.InputError` for an
    unknown name)."""
    from ..formats.schemas import schema_text as text

    return text(name)


def schema_errors_if_installed(data: Any, name: str, check_file: str) -> None:
    """Also check ``data`` against the JSON Schema where ``jsonschema`` is installed."""
    from ..formats.schemas import schema_errors

    try:
        errors = schema_errors(data, name, check_file)
    except ImportError:  # the loader has checked everything the schema says
        return
    if errors:
        raise InputError(errors[0])


def check_by_format(check_file: str) -> str | None:
    """The schema the ``format`` field of ``check_file`` names, or None when the file (a
    planar or space file, which has no schema) was validated here by its loader."""
    from ..formats.jsonfile import read_json

    data = read_json(check_file)
    fmt = data.get("format") if isinstance(data, dict) else None
    kind = CHECK_FORMATS.get(fmt) if isinstance(fmt, str) else None
    if kind is None:
        raise InputError(f"{check_file}: format: expected one of {', '.join(CHECK_FORMATS)}, got "
                         f"{fmt!r}; or name the schema: exgrasp schema NAME --check {check_file}")
    if kind in ("grasp", "task", "regions", "batch"):
        return kind  # the same checks as `exgrasp schema KIND --check FILE`
    if kind == "planar grasp":
        from ..formats.planar import load_planar_grasp

        load_planar_grasp(check_file)
    elif kind == "planar regions":
        from ..regions.planar import load_planar_regions

        load_planar_regions(check_file)
    else:
        from ..regions.space_file import load_space

        load_space(check_file)
    return None


def check_against(name: str, check_file: str) -> None:
    """Read ``check_file`` as the schema ``name``'s loader does; an
    :class:`~exgrasp.errors.InputError` (file, field, value) when it is invalid."""
    from ..formats.jsonfile import read_json

    data = read_json(check_file)
    if name == "grasp":
        from ..formats.grasp import grasp_from_dict

        grasp_from_dict(data, check_file)
    elif name == "task":
        from ..formats.task import task_from_dict

        task_from_dict(data, check_file)
    elif name == "regions":
        from ..regions.file import regions_from_dict

        regions_from_dict(data, check_file)
    elif name == "batch":  # the manifest's loader: no jsonschema needed (issue 11)
        from .batch.manifest import load_manifest

        load_manifest(check_file)
        schema_errors_if_installed(data, name, check_file)
    else:
        from ..formats.schemas import schema_errors

        try:
            errors = schema_errors(data, name, check_file)
        except ImportError:
            from ..errors import install_hint

            raise InputError(
                f"schema {name}: checking it here needs the jsonschema package "
                f"({install_hint('test')})"
            ) from None
        if errors:
            raise InputError(errors[0])


def validate_file(check_file: str, name: str | None = None) -> None:
    """Validate ``check_file`` against the schema ``name`` (default: the one its ``format``
    names); returns quietly when it is valid, raises :class:`~exgrasp.errors.InputError`."""
    if name is None:
        name = check_by_format(check_file)
        if name is None:
            return
    schema_text(name)  # an unknown name is refused before the file is read
    check_against(name, check_file)

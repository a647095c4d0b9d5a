"""Files of one grasp JSON per line (JSON Lines), as ``exgrasp sample`` writes them.

Each line is an ``exgrasp.grasp/1`` or ``exgrasp.grasp2d/1`` document, checked
field by field like a grasp file; an error names the file, the line number
and the field. Lines are read one at a time, so a file of any length is fine.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..tol import LIMITS
from .grasp import grasp_from_dict
from .jsonfile import parse_json

LINE_SUFFIXES = (".jsonl", ".ndjson")
"""File name endings that always mean one grasp per line."""


def _open(path: str | os.PathLike) -> Any:
    p = Path(path)
    name = os.fspath(path)
    if not p.exists():
        raise InputError(f"{name}: no such file")
    if not p.is_file():
        raise InputError(f"{name}: not a regular file")
    try:
        return p.open("rb")
    except OSError as exc:
        raise InputError(f"{name}: cannot read: {exc.strerror or exc}") from None


def is_grasp_lines(spec: str) -> bool:
    """Whether ``spec`` names a file of one grasp per line rather than one grasp file.

    True for names ending in :data:`LINE_SUFFIXES`; False for ``*.json`` (one
    document, so two of them are an error there) and ``builtin:`` names; else
    True for files whose first line is a whole JSON object followed by more
    text (a pretty-printed grasp file's first line, ``{``, is not).
    """
    if spec.startswith("builtin:") or not os.path.isfile(spec):
        return False
    name = spec.lower()
    if name.endswith(LINE_SUFFIXES):
        return True
    if name.endswith(".json"):
        return False
    with _open(spec) as fh:
        first = fh.readline(LIMITS.input_bytes + 1)
        rest = fh.read(4096)
    if not rest.strip():
        return False
    try:
        doc = parse_json(first.decode("utf-8-sig"), spec)
    except (InputError, UnicodeDecodeError):
        return False
    return isinstance(doc, dict)


def count_lines(path: str | os.PathLike) -> int:
    """Number of non-empty lines (the number of grasps of a valid file)."""
    n = 0
    with _open(path) as fh:
        for raw in fh:
            n += bool(raw.strip())
    return n


def iter_grasp_lines(path: str | os.PathLike) -> Iterator[tuple[int, Any]]:
    """``(line number, grasp)`` for each line of ``path``, numbered from 1.

    Yields
    ------
    int, Grasp or PlanarGrasp

    Raises
    ------
    InputError
        ``FILE: line N: ...`` for a line that is blank, over
        ``LIMITS.input_bytes``, not UTF-8, not JSON, or not a
        valid grasp (the field is named); ``FILE: ...`` for an empty file.
    """
    from ..planar.model import PLANAR_GRASP_FORMAT
    from .planar import planar_grasp_from_dict

    name = os.fspath(path)
    seen = False
    with _open(path) as fh:
        number = 0
        while True:
            raw = fh.readline(LIMITS.input_bytes + 1)
            if not raw:
                break
            number += 1
            where = f"{name}: line {number}"
            if len(raw) > LIMITS.input_bytes:
                raise InputError(f"{where}: over {LIMITS.input_bytes} bytes, the limit for one grasp")
            try:
                text = raw.decode("utf-8-sig" if number == 1 else "utf-8")
            except UnicodeDecodeError as exc:
                raise InputError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
            if not text.strip():
                raise InputError(f"{where}: blank line; expected one grasp JSON per line")
            data = parse_json(text, where)
            if isinstance(data, dict) and data.get("format") == PLANAR_GRASP_FORMAT:
                yield number, planar_grasp_from_dict(data, where)
            else:
                yield number, grasp_from_dict(data, where)
            seen = True
    if not seen:
        raise InputError(f"{name}: no grasps (the file is empty; expected one grasp JSON per line)")

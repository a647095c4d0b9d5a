"""Reading JSON strictly (no NaN, no duplicate keys, bounded size) and writing it.

Duplicate keys in a JSON object are refused (which one was meant is ambiguous).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..tol import LIMITS


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text[:40]} is too large for a double")
    return value


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {json.dumps(key)[:60]} in one object")
        out[key] = value
    return out


def parse_json(text: str, source: str = "<json>") -> Any:
    """Parse JSON text strictly: no NaN/Infinity, no overflowing numbers, no duplicate keys."""
    if not text.strip():
        raise InputError(f"{source}: invalid JSON: the file is empty")
    try:
        return json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{source}: invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except RecursionError:
        raise InputError(f"{source}: invalid JSON: nested too deeply") from None
    except ValueError as exc:
        raise InputError(f"{source}: invalid JSON: {' '.join(str(exc).split())[:120]}") from None


def json_format(path: str | os.PathLike) -> str | None:
    """The ``format`` field of a JSON file, or None when it is absent or unreadable.

    For dispatch (which loader to use), never for validation: the chosen loader
    reports what is wrong with a file.
    """
    if not os.path.isfile(path):
        return None
    try:
        data = read_json(path)
    except InputError:
        return None
    fmt = data.get("format") if isinstance(data, dict) else None
    return fmt if isinstance(fmt, str) else None


def read_json(path: str | os.PathLike) -> Any:
    """Parse a JSON file, with one-line errors for missing, huge or broken files.

    At most ``LIMITS.input_bytes`` are read; a UTF-8 byte-order mark is
    accepted.
    """
    p = Path(path)
    name = os.fspath(path)
    if not p.exists():
        raise InputError(f"{name}: no such file")
    if p.is_dir():
        raise InputError(f"{name}: is a directory, expected a JSON file")
    if not p.is_file():
        raise InputError(f"{name}: not a regular file")
    try:
        with p.open("rb") as fh:
            data = fh.read(LIMITS.input_bytes + 1)
    except OSError as exc:
        raise InputError(f"{name}: cannot read: {exc.strerror or exc}") from None
    if len(data) > LIMITS.input_bytes:
        raise InputError(
            f"{name}: file is over {LIMITS.input_bytes} bytes, the limit for JSON input "
            f"({LIMITS.input_bytes // 2**20} MiB)"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return parse_json(text, name)


def dumps(data: Any) -> str:
    """JSON text with NaN/inf refused (they are not JSON)."""
    return json.dumps(data, indent=1, allow_nan=False) + "\n"



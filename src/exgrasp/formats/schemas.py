"""The JSON Schemas shipped in ``exgrasp/schemas/`` and an independent check against them.

The loaders of :mod:`exgrasp.formats` implement these schemas completely, without
needing the ``jsonschema`` package; where that package is installed,
:func:`schema_errors` gives a second, independent opinion (the test suite
requires both to agree on the fuzz corpus).
"""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path
from typing import Any

from ..errors import InputError

# --------------------------------------------------------------------------- schemas


SCHEMA_DIR = Path(__file__).resolve().parents[1] / "schemas"
"""Where the shipped JSON Schema files live (``NAME.json``)."""


def schema_names() -> tuple[str, ...]:
    """Names of the shipped schemas (``grasp``, ``task``, ``regions``, ...), sorted."""
    if not SCHEMA_DIR.is_dir():  # pragma: no cover - broken installation
        return ()
    return tuple(sorted(p.stem for p in SCHEMA_DIR.glob("*.json")))


def schema_text(name: str) -> str:
    """The text of schema ``name`` as shipped.

    Raises
    ------
    InputError
        Unknown name (the message lists the known ones).
    """
    names = schema_names()
    if name not in names:
        raise InputError(f"schema {name!r}: unknown; known: {', '.join(names)}")
    return (SCHEMA_DIR / f"{name}.json").read_text(encoding="utf-8")


@cache
def load_schema(name: str) -> dict:
    """Schema ``name`` as a dict (cached; do not modify)."""
    return json.loads(schema_text(name))


def _registry() -> Any:
    from referencing import Registry, Resource

    resources = []
    for n in schema_names():
        doc = load_schema(n)
        resources.append((doc.get("$id", f"{n}.json"), Resource.from_contents(doc)))
    return Registry().with_resources(resources)


def _json_path(parts: Any) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += f".{p}" if out else str(p)
    return out


_ADDITIONAL = re.compile(r"\('([^']*)' was unexpected\)")


def schema_errors(data: Any, name: str, source: str = "<json>", limit: int = 1) -> list[str]:
    """Messages for the ways ``data`` breaks schema ``name``, by the ``jsonschema`` package.

    An independent check of the loaders (which implement the schemas
    themselves). Messages have the loaders' form ``SOURCE: json.path: ...``.

    Raises
    ------
    ImportError
        When ``jsonschema`` is not installed (it is not a core dependency).
    """
    import jsonschema

    schema = load_schema(name)
    cls = jsonschema.validators.validator_for(schema)
    validator = cls(schema, registry=_registry())
    found = []
    errors = sorted(validator.iter_errors(data), key=lambda e: (len(e.absolute_path), e.path))
    for err in errors[:limit]:
        best = jsonschema.exceptions.best_match([err])
        path = _json_path(best.absolute_path)
        where = f"{source}: {path}" if path else source
        found.append(f"{where}: {' '.join(best.message.split())[:200]}")
    return found



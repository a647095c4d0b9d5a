"""Field validators shared by every JSON format (3-D and planar), and the input limits.

Every loader validates what it reads and raises :class:`InputError` with a
one-line message ``FILE: json.path: expected ..., got VALUE``, for example::

    example.json: contacts[3].normal: expected 3 finite numbers, got [0, 0, "a"]

:class:`Ctx` says where a value sits (file and JSON path); the ``as_*``
functions check one value and return it converted, or raise.

Safety: files are JSON only (no pickle, no YAML, nothing in them is executed or
imported); a file over ``LIMITS.input_bytes``, a number beyond
``LIMITS.magnitude``, more than ``LIMITS.contacts`` contacts or
``LIMITS.edges`` pyramid edges is refused with the limit stated.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ExgraspWarning, InputError
from ..tol import LIMITS, TOL

TASK_DIMS = (2, 3, 4, 5, 6)
"""Wrench dimensions a task may have (6 for spatial grasps, 3 for planar ones)."""


# --------------------------------------------------------------------------- low level


class _Missing:
    def __repr__(self) -> str:  # pragma: no cover - never shown
        return "<missing>"


MISSING: Any = _Missing()
"""Stands for a field that is absent (messages say so)."""


def short(value: Any, limit: int = 60) -> str:
    """``value`` as short one-line JSON text for a message (at most ``limit`` characters)."""
    if value is MISSING:
        return "nothing (the field is missing)"
    if isinstance(value, str):
        text = json.dumps(value)
    else:
        try:
            text = json.dumps(value, allow_nan=True)
        except (TypeError, ValueError):
            text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_\-]{1,60}$")


class Ctx:
    """Where a value came from: file name and JSON path, for messages."""

    def __init__(self, source: str, path: str = "") -> None:
        self.source = source
        self.path = path

    def at(self, key: str | int) -> Ctx:
        if isinstance(key, int):
            return Ctx(self.source, f"{self.path}[{key}]")
        if not _PLAIN_KEY.match(key):  # odd keys (spaces, newlines, dots) in JSON notation
            return Ctx(self.source, f"{self.path}[{short(key, 40)}]")
        return Ctx(self.source, f"{self.path}.{key}" if self.path else key)

    @property
    def where(self) -> str:
        return f"{self.source}: {self.path}" if self.path else self.source

    def fail(self, expected: str, value: Any) -> InputError:
        return InputError(f"{self.where}: expected {expected}, got {short(value)}")

    def error(self, message: str) -> InputError:
        return InputError(f"{self.where}: {message}")

    def warn(self, message: str) -> None:
        warnings.warn(f"{self.where}: {message}", ExgraspWarning, stacklevel=4)




def is_number(value: Any) -> bool:
    """A JSON number: an int or float, not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def as_number(ctx: Ctx, value: Any, *, minimum: float | None = None, exclusive: bool = False,
            integer: bool = False, maximum: float | None = None,
            exclusive_max: bool = False) -> float:
    """A finite number (an integer if ``integer``) within the given bounds.

    Also refuses magnitudes over ``LIMITS.magnitude``.
    """
    ok = is_number(value)
    if ok and isinstance(value, float):
        ok = math.isfinite(value) and (not integer or value.is_integer())
    if ok:
        ok = abs(value) <= LIMITS.magnitude
    if ok and minimum is not None:
        ok = value > minimum if exclusive else value >= minimum
    if ok and maximum is not None:
        ok = value < maximum if exclusive_max else value <= maximum
    if not ok:
        kind = "an integer" if integer else "a finite number"
        lo = hi = None
        if minimum is not None:
            lo = f"{'>' if exclusive else '>='} {minimum:g}"
        if maximum is not None:
            hi = f"{'<' if exclusive_max else '<='} {maximum:g}"
        bounds = " and ".join(b for b in (lo, hi) if b)
        if not bounds:
            bounds = f"of magnitude <= {LIMITS.magnitude:g}"
        raise ctx.fail(f"{kind} {bounds}", value)
    return int(value) if integer else float(value)


def bounded(v: Any) -> bool:
    """A JSON number (not a bool) of magnitude at most ``LIMITS.magnitude`` (ints of any size
    are compared exactly, never converted to float first)."""
    return is_number(v) and abs(v) <= LIMITS.magnitude


def as_vector(ctx: Ctx, value: Any, n: int = 3) -> NDArray[np.float64]:
    """A list of ``n`` finite numbers of magnitude at most ``LIMITS.magnitude``."""
    if not isinstance(value, list) or len(value) != n or not all(bounded(v) for v in value):
        raise ctx.fail(f"{n} finite numbers", value)
    return np.array(value, dtype=np.float64)


def as_list(ctx: Ctx, value: Any, what: str, limit: int) -> list:
    """``value`` if it is a non-empty list of at most ``limit`` items (``what``: their name,
    plural, for the message), else an error naming the field."""
    if not isinstance(value, list) or not value:
        raise ctx.fail(f"a non-empty list of {what}", value)
    if len(value) > limit:
        raise ctx.fail(f"at most {limit} {what}", f"{len(value)} {what}")
    return value


def as_object(ctx: Ctx, value: Any) -> dict:
    """``value`` if it is a JSON object, else an error naming the field."""
    if not isinstance(value, dict):
        raise ctx.fail("a JSON object", value)
    return value


def as_string(ctx: Ctx, value: Any, limit: int = 10_000) -> str:
    """``value`` if it is a string of at most ``limit`` characters."""
    if not isinstance(value, str) or len(value) > limit:
        raise ctx.fail(f"a string of at most {limit} characters", value)
    return value


def check_keys(ctx: Ctx, obj: dict, allowed: set[str]) -> None:
    """Refuse a key of ``obj`` outside ``allowed``, naming it and the allowed ones."""
    for key in obj:
        if key not in allowed:
            raise ctx.at(key).error(
                f"unknown field {short(key)}; expected one of {', '.join(sorted(allowed))}"
            )


def norms(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean norms of the rows of ``v`` without underflow or overflow, shape (...,)."""
    big = np.abs(v).max(axis=-1, keepdims=True)
    safe = np.where(big > 0, big, 1.0)
    return big[..., 0] * np.linalg.norm(v / safe, axis=-1)


def as_unit_normal(ctx: Ctx, value: Any, what: str = "normal", n: int = 3) -> NDArray[np.float64]:
    """A nonzero ``n``-vector, normalised (a warning when it was not unit length), shape (n,)."""
    v = as_vector(ctx, value, n)
    norm = float(norms(v))
    if not norm > 0.0:
        raise ctx.fail(f"a nonzero {what} vector", value)
    if abs(norm - 1.0) > TOL.unit_normal:
        ctx.warn(f"{what} has length {norm:.6g}; normalised to unit length")
    return v / norm



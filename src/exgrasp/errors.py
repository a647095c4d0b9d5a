"""Exception and warning types.

Every error exgrasp raises on purpose derives from :class:`ExgraspError`, and its
message names the file, the field and the offending value, so that the command
line can print it as one line (``exgrasp: error: <message>``) and exit with 2.
"""

from __future__ import annotations


class ExgraspError(Exception):
    """Base class of every error raised deliberately by exgrasp."""


class InputError(ExgraspError, ValueError):
    """A file, field or argument is malformed or out of range."""


class DegenerateExampleError(ExgraspError):
    """The example cannot define a family.

    Raised when its wrenches do not span the wrench space, or when the task has
    a component along a hull facet through the origin (eq. 28): the example
    cannot perform the task.
    """


class ExgraspWarning(UserWarning):
    """Something was repaired or assumed; the result is still valid."""

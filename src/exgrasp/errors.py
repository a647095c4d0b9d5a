"""Exception and warning types.

Every error exgrasp raises on purpose derives from :class:`ExgraspError`, and its
message names the file, the field and the offending value, so that the command
line can print it as one line (``exgrasp: error: <message>``) and exit with 2.
Anything else reaching the command line is a bug: it prints one line
``exgrasp: internal error: ...`` and exits with 70 (``EXGRASP_DEBUG=1`` shows
the traceback). See ``docs/errors.md``.
"""

from __future__ import annotations


def install_hint(extra: str) -> str:
    """How to add an optional extra to an exgrasp installed from its checkout.

    exgrasp is not on a package index, so installing the extra by the package's
    name fails, and installing the checkout without ``-e`` would replace the
    editable install by a copy. The hint keeps the install editable: ``-e`` on
    the checkout with the extra, run in the checkout (``.venv/bin/pip`` after
    ``make demo``).
    """
    return f"pip install -e '.[{extra}]' (in the exgrasp checkout; .venv/bin/pip after make demo)"


class ExgraspError(Exception):
    """Base class of every error raised deliberately by exgrasp."""


class InputError(ExgraspError, ValueError):
    """A file, field or argument is malformed, out of range or over a size limit.

    The message has the form ``FILE: json.path: expected ..., got VALUE`` for
    files, ``--option: ...`` for command-line options (the command line's own
    checks), ``parameter: ...`` for a function's arguments
    (:class:`ArgumentError`).
    """


class ArgumentError(InputError):
    """A function's argument is malformed or out of range.

    The message names the parameter, as a library error should
    (``count: expected an integer >= 1, got 0``); the command line shows the
    same error under its option (:meth:`cli_message`: ``--count: ...``).

    Parameters
    ----------
    parameter : str
        The Python parameter's name.
    message : str
        What was expected and what was given.
    option : str, optional
        The command-line option that sets it [default: ``--`` and the
        parameter with ``_`` as ``-``].
    """

    def __init__(self, parameter: str, message: str, option: str | None = None) -> None:
        self.parameter = parameter
        self.detail = message
        self.option = option if option is not None else "--" + parameter.replace("_", "-")
        super().__init__(f"{parameter}: {message}")

    def cli_message(self) -> str:
        """The message under the command-line option: ``--option: ...``."""
        return f"{self.option}: {self.detail}"


class DegenerateExampleError(ExgraspError):
    """The example cannot define a family.

    Raised when its wrenches do not span the wrench space (the message names
    the missing directions), are not finite or too many for a hull, when no
    hull can be built and certified (Qhull fails even with joggle, or its
    joggled facets do not pass through the exact wrenches), or when the task
    has a component along a hull facet through the origin (eq. 28): the
    example cannot perform the task.
    """


class SolverError(ExgraspError):
    """A numerical solver (HiGHS) stopped without an answer: no result, not a zero.

    The message names the function, the problem and the solver's status.
    """


class ExgraspWarning(UserWarning):
    """Something was repaired or assumed; the result is still valid."""

"""exgrasp.errors: the error classes, and how the command line maps them to one line and an exit code."""

from __future__ import annotations

import warnings

import pytest

import exgrasp.core.quality as quality_module
from exgrasp.cli import main
from exgrasp.errors import (
    DegenerateExampleError,
    ExgraspError,
    ExgraspWarning,
    InputError,
    SolverError,
    install_hint,
)

from .helpers import run_cli


def test_every_error_derives_from_exgrasp_error():
    for cls in (InputError, DegenerateExampleError, SolverError):
        assert issubclass(cls, ExgraspError) and issubclass(cls, Exception)
    assert issubclass(InputError, ValueError)  # callers catching ValueError still catch bad input
    assert not issubclass(DegenerateExampleError, ValueError)
    assert not issubclass(SolverError, ValueError)
    assert issubclass(ExgraspWarning, UserWarning) and not issubclass(ExgraspWarning, ExgraspError)
    assert str(InputError("f.json: a.b: expected 1, got 2")) == "f.json: a.b: expected 1, got 2"


@pytest.mark.parametrize("cls", [InputError, DegenerateExampleError, SolverError])
def test_deliberate_errors_exit_2_with_one_line(cls, capsys, monkeypatch):
    def fail(*a, **k):  # noqa: ANN002, ANN003, ARG001
        raise cls("f.json: contacts[0].normal:\n  expected 3 finite numbers,\tgot [1]")

    monkeypatch.setattr(quality_module, "quality_from_hull", fail)
    code, out, err = run_cli(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 2 and out == ""
    # the message on one line, whitespace runs (newlines, tabs) collapsed to single spaces
    assert err == "exgrasp: error: f.json: contacts[0].normal: expected 3 finite numbers, got [1]\n"


def test_internal_errors_are_one_line(capsys, monkeypatch):
    import exgrasp.core.quality as quality

    def broken(*a, **k):  # noqa: ANN002, ANN003, ARG001
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(quality, "quality_from_hull", broken)
    monkeypatch.delenv("EXGRASP_DEBUG", raising=False)
    code, _, err = run_cli(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 70
    assert err == ("exgrasp: internal error: ZeroDivisionError: a bug (this is a bug; "
                   "EXGRASP_DEBUG=1 shows the traceback)\n")
    monkeypatch.setenv("EXGRASP_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["quality", "builtin:octahedron-8-hard"])


def test_a_long_internal_error_is_cut_to_300_characters(capsys, monkeypatch):
    def broken(*a, **k):  # noqa: ANN002, ANN003, ARG001
        raise RuntimeError("x" * 1000 + "\nsecond line")

    monkeypatch.setattr(quality_module, "quality_from_hull", broken)
    monkeypatch.delenv("EXGRASP_DEBUG", raising=False)
    code, _, err = run_cli(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 70 and err.count("\n") == 1
    assert f"RuntimeError: {'x' * 300} (this is a bug" in err and "second" not in err


def test_warnings_are_one_line_on_the_command_line(capsys, monkeypatch):
    original = quality_module.quality_from_hull

    def warn_then_compute(*a, **k):  # noqa: ANN002, ANN003
        warnings.warn("f.json: contacts[0].normal: normal has length 2;\nnormalised",
                      ExgraspWarning, stacklevel=2)
        return original(*a, **k)

    monkeypatch.setattr(quality_module, "quality_from_hull", warn_then_compute)
    code, out, err = run_cli(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 0 and out
    lines = [line for line in err.splitlines() if "normal has length 2" in line]
    assert len(lines) == 1 and lines[0].startswith("exgrasp: warning: f.json: contacts[0].normal")


def test_install_hint_names_the_extra_and_keeps_the_install_editable():
    hint = install_hint("plot")
    assert hint.startswith("pip install -e '.[plot]'")
    assert "\n" not in hint
    assert install_hint("sim").startswith("pip install -e '.[sim]'")

"""Library errors name parameters, CLI errors name options (issue 10): one
:class:`~exgrasp.errors.ArgumentError` carries both."""

from __future__ import annotations

import pytest

from exgrasp.cli import main
from exgrasp.errors import ArgumentError, InputError
from exgrasp.formats.task import load_task
from exgrasp.pictures.render import parse_size, parse_views
from exgrasp.planar.outline import disk_outline, sample_outline


def test_library_error_names_the_parameter_and_the_cli_its_option(tmp_path, capsys) -> None:
    with pytest.raises(ArgumentError) as info:
        load_task("nope")
    assert str(info.value).startswith("task: unknown task 'nope'")
    assert info.value.cli_message().startswith("--task: unknown task 'nope'")
    assert isinstance(info.value, InputError)  # exit code 2 on the command line, as before
    with pytest.raises(SystemExit) as code:
        main(["quality", str(tmp_path / "missing.json"), "--task", "nope"])
    assert code.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("exgrasp: error: ")


def test_option_defaults_to_the_parameter_with_dashes() -> None:
    e = ArgumentError("wrench_samples", "expected an integer >= 1, got 0")
    assert str(e) == "wrench_samples: expected an integer >= 1, got 0"
    assert e.cli_message() == "--wrench-samples: expected an integer >= 1, got 0"
    assert ArgumentError("count", "x", option="--samples").cli_message() == "--samples: x"


@pytest.mark.parametrize("call, parameter", [
    (lambda: parse_views("nowhere"), "views"),
    (lambda: parse_size("3"), "size"),
    (lambda: sample_outline(disk_outline(0.05, sides=64), 0), "count"),
])
def test_library_functions_name_their_parameters(call, parameter) -> None:
    with pytest.raises(ArgumentError, match=f"^{parameter}: "):
        call()


def test_cli_shows_the_option(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as code:
        main(["space", "builtin:octahedron-8-hard", "--normal", "0,0,0", "--out", str(tmp_path)])
    assert code.value.code == 2
    assert capsys.readouterr().err.startswith("exgrasp: error: --normal: expected nonzero finite")

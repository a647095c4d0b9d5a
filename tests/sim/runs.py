"""Helpers of the simulation tests: the CLI's exit code and output, regions files made with the CLI."""

from __future__ import annotations

import pytest

from exgrasp.cli import main


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def regions_dir(tmp_path_factory, name, example, obj, task, extra=()):
    out = tmp_path_factory.mktemp(name)
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", example, "--object", obj, "--task", task, "--beta", "0.8",
              "--samples", "3000", "--out", str(out), *extra])
    assert exc.value.code == 0
    return out

"""exgrasp.formats.jsonfile: strict JSON, file errors and the input size limit."""

from __future__ import annotations

import json

import pytest

import exgrasp.io as io
from exgrasp.errors import InputError

from ..helpers import run_cli


def test_strict_json(tmp_path):
    p = tmp_path / "t.json"
    p.write_bytes(b"\xef\xbb\xbf" + json.dumps({"type": "ball"}).encode())  # a BOM is fine
    assert io.load_task(str(p)).kind == "ball"
    for text, message in [('{"type": "ball", "type": "gravity"}', 'duplicate key "type"'),
                          ('{"type": "ball", "radius": NaN}', "NaN is not valid JSON"),
                          ('{"type": "ball", "radius": 1e999}', "too large"),
                          ("", "the file is empty")]:
        p.write_text(text)
        with pytest.raises(InputError, match=message):
            io.load_task(str(p))


def test_file_errors(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        io.read_json(tmp_path / "nope.json")
    with pytest.raises(InputError, match="is a directory"):
        io.read_json(tmp_path)


def test_size_limit_on_json_input(tmp_path, capsys):
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:  # a sparse file just over the limit
        fh.truncate(io.MAX_INPUT_BYTES + 1)
    code, _, err = run_cli(["quality", str(big)], capsys)
    assert code == 2
    assert err == (f"exgrasp: error: {big}: file is over {io.MAX_INPUT_BYTES} bytes, the limit "
                   "for JSON input (64 MiB)\n")

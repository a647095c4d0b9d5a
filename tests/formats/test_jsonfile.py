"""exgrasp.formats.jsonfile: strict JSON, file errors and the input size limit."""

from __future__ import annotations

import json
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

import exgrasp.io as io
from exgrasp.errors import InputError
from exgrasp.formats.jsonfile import dumps, json_format, parse_json, read_json
from exgrasp.tol import LIMITS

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
        fh.truncate(LIMITS.input_bytes + 1)
    code, _, err = run_cli(["quality", str(big)], capsys)
    assert code == 2
    assert err == (f"exgrasp: error: {big}: file is over {LIMITS.input_bytes} bytes, the limit "
                   "for JSON input (64 MiB)\n")


def test_parse_json_messages_name_the_source_and_the_place():
    assert parse_json('{"a": [1, 2.5, "x"]}', "f.json") == {"a": [1, 2.5, "x"]}
    for text, message in [
        ('{"a": 1,}', "f.json: invalid JSON: Expecting property name enclosed in double quotes at "
                      "line 1 column 9"),
        ('{\n"a": Infinity}', "f.json: invalid JSON: Infinity is not valid JSON"),
        ('{"a": -Infinity}', "f.json: invalid JSON: -Infinity is not valid JSON"),
        ('[1e400]', "f.json: invalid JSON: number 1e400 is too large for a double"),
        ('{"k": 1, "k": 2}', 'f.json: invalid JSON: duplicate key "k" in one object'),
        ("  \n\t", "f.json: invalid JSON: the file is empty"),
        ("[" * 100_000 + "]" * 100_000, "f.json: invalid JSON: nested too deeply"),
    ]:
        with pytest.raises(InputError) as info:
            parse_json(text, "f.json")
        assert str(info.value) == message
    assert parse_json('{"a": {"k": 1}, "b": {"k": 2}}') == {"a": {"k": 1}, "b": {"k": 2}}


@given(st.recursive(st.none() | st.booleans() | st.integers(-10**30, 10**30)
                    | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=20),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=20))
def test_dumps_and_parse_json_round_trip_exactly(value):
    assert parse_json(dumps(value)) == value  # floats by repr: bit for bit


def test_dumps_refuses_nan():
    with pytest.raises(ValueError):
        dumps({"q": float("nan")})
    assert dumps({"a": 1}).endswith("}\n")


def test_json_format_dispatches_and_never_raises(tmp_path):
    p = tmp_path / "g.json"
    p.write_text(json.dumps({"format": "exgrasp.grasp/1", "contacts": []}))
    assert json_format(p) == "exgrasp.grasp/1"
    p.write_text(json.dumps({"format": 3}))
    assert json_format(p) is None
    p.write_text(json.dumps([{"format": "exgrasp.grasp/1"}]))
    assert json_format(p) is None
    p.write_text("{broken")
    assert json_format(p) is None
    assert json_format(tmp_path / "missing.json") is None
    assert json_format(tmp_path) is None


def test_read_json_refuses_bad_bytes(tmp_path):
    p = tmp_path / "t.json"
    p.write_bytes(b'{"a": "\xe9"}')
    with pytest.raises(InputError, match=r"t.json: not UTF-8 text \(invalid continuation byte at "
                                         r"byte 7\)$"):
        read_json(p)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="fifo: not a regular file"):
        read_json(fifo)

"""exgrasp.io: the documented file-format names, re-exported from exgrasp.formats."""

from __future__ import annotations

import ast
import importlib
import json
from pathlib import Path

import numpy as np
import pytest

import exgrasp.io as io

SOURCE = Path(io.__file__)


def _imported() -> dict[str, str]:
    """Name -> the exgrasp.formats module io.py imports it from."""
    out = {}
    for node in ast.parse(SOURCE.read_text()).body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            for alias in node.names:
                out[alias.asname or alias.name] = f"exgrasp.{node.module}"
    return out


def test_all_lists_exactly_what_is_imported_and_each_name_exists():
    imported = _imported()
    assert sorted(io.__all__) == sorted(imported)
    assert len(set(io.__all__)) == len(io.__all__)
    for name in io.__all__:
        assert hasattr(io, name), name


@pytest.mark.parametrize("name", sorted(io.__all__))
def test_each_name_is_the_formats_object_itself(name):
    module = importlib.import_module(_imported()[name])
    assert module.__name__.startswith("exgrasp.formats.")
    assert getattr(io, name) is getattr(module, name)
    assert not name.startswith("_")


def test_io_defines_nothing_of_its_own():
    tree = ast.parse(SOURCE.read_text())
    kinds = {type(node).__name__ for node in tree.body}
    assert kinds <= {"Expr", "ImportFrom", "Assign"}  # docstring, imports, __all__
    assigned = [t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets]
    assert assigned == ["__all__"]


def test_documented_calls_work(tmp_path):
    g = io.load_grasp("builtin:octahedron-8-hard")
    doc = io.grasp_to_dict(g)
    path = tmp_path / "g.json"
    io.write_atomic(path, io.dumps(doc))
    back = io.load_grasp(str(path))
    np.testing.assert_allclose(back.positions, g.positions, rtol=0, atol=0)
    assert io.json_format(path) == io.GRASP_FORMAT
    task_path = tmp_path / "t.json"
    task_path.write_text(json.dumps({"type": "gravity", "cone_deg": 10}))
    task = io.load_task(str(task_path))
    assert task.kind == "polytope" and task.points.shape[1] == 6  # gravity: a cone of forces
    assert {"grasp", "task", "regions"} <= set(io.schema_names())

"""exgrasp.apps.quality: the quality of one grasp file and of a file of grasp lines,
called directly (the CLI's output is pinned in tests/core/test_quality_any.py and
tests/formats/test_grasp_lines.py). Values are checked against the LP form
(:func:`exgrasp.core.quality.quality_lp`) or a hull built here from scratch."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.apps.quality import (
    about,
    check_task_dim,
    grasp_kind,
    grasp_quality,
    is_grasp_lines,
    iter_quality_lines,
    object_com,
    quality_inputs,
)
from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_to_dict, load_grasp
from exgrasp.formats.planar import planar_grasp_to_dict
from exgrasp.mesh.builtin import builtin_object
from tests.helpers import independent_quality, random_example

FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
X_PAIR = Grasp([[0.05, 0, 0], [-0.05, 0, 0]], [[1, 0, 0], [-1, 0, 0]], (FRICTIONLESS,))


def _write(path: Path, doc: dict) -> str:
    path.write_text(json.dumps(doc))
    return str(path)


def test_builtin_example_quality_matches_an_independent_hull_and_the_lp() -> None:
    g = load_grasp("builtin:octahedron-8-hard")
    ball = grasp_quality("builtin:octahedron-8-hard")
    assert_allclose(ball["quality"], independent_quality(g, ball_task()), rtol=1e-9)
    assert ball["force_closure"] is True
    grav = grasp_quality("builtin:octahedron-8-hard", "gravity")
    assert_allclose(grav["quality"], quality_lp(g.extremes()[0], gravity_task().points),
                    rtol=1e-7)


def test_a_grasp_that_does_not_span_has_quality_zero_for_the_ball(tmp_path: Path) -> None:
    spec = _write(tmp_path / "pair.json", grasp_to_dict(X_PAIR))
    r = grasp_quality(spec)
    assert r["quality"] == 0.0 and r["force_closure"] is False
    along = _write(tmp_path / "along.json", {"type": "polytope", "wrenches": [
        [1, 0, 0, 0, 0, 0], [-0.5, 0, 0, 0, 0, 0]]})
    assert_allclose(grasp_quality(spec, along)["quality"], 1.0, rtol=1e-9)


def test_object_takes_torques_about_the_meshs_centre_of_mass() -> None:
    g = load_grasp("builtin:mug-5-hard")
    mug = builtin_object("mug")
    r = grasp_quality("builtin:mug-5-hard", "gravity", "builtin:mug")
    moved = about(g, mug.center_of_mass)
    assert_allclose(moved.center_of_mass, mug.center_of_mass, rtol=0, atol=0)
    assert_allclose(r["quality"], quality_lp(moved.extremes()[0], gravity_task().points),
                    rtol=1e-7)
    assert_allclose(object_com(g, "builtin:mug", "builtin:mug-5-hard"), mug.center_of_mass,
                    rtol=0, atol=0)


def test_about_none_is_the_grasp_itself_and_no_object_no_com() -> None:
    assert about(X_PAIR, None) is X_PAIR
    assert object_com(X_PAIR, None) is None


def test_planar_grasp_gets_a_planar_task_and_a_3d_task_file_is_refused(tmp_path: Path) -> None:
    g = load_grasp("builtin:disk-3-frictionless")
    assert grasp_kind(g) == f"planar ({g.dim}-D wrench)" and grasp_kind(X_PAIR) == "3-D"
    moved, task = quality_inputs(g, "ball", None)
    assert moved is g and task.dim == g.dim
    with pytest.raises(InputError, match=r"^--task gravity: wrench dimension 6 does not match "
                                         r"the grasp's 3$"):
        check_task_dim(gravity_task(), 3, "gravity")
    six = _write(tmp_path / "six.json", {"type": "polytope", "wrenches": [[1, 0, 0, 0, 0, 0]]})
    with pytest.raises(InputError, match=rf"six.json: wrenches\[0\]: expected {g.dim} finite "
                                         r"numbers, got \[1, 0, 0, 0, 0, 0\]"):
        grasp_quality("builtin:disk-3-frictionless", six)


def test_a_missing_grasp_file_is_input_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="nosuch.json"):
        grasp_quality(str(tmp_path / "nosuch.json"))


def _lines_file(tmp_path: Path, grasps: list[Grasp]) -> str:
    path = tmp_path / "grasps.jsonl"
    path.write_text("".join(json.dumps(grasp_to_dict(g)) + "\n" for g in grasps))
    return str(path)


def test_lines_in_chunks_equal_one_by_one_and_the_lp(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    grasps = [random_example(rng, "octahedron", 5) for _ in range(7)]
    path = _lines_file(tmp_path, grasps)
    assert is_grasp_lines(path)
    done: list[int] = []
    chunks = list(iter_quality_lines(path, "gravity", progress=done.append, chunk=3))
    assert [len(c) for c in chunks] == [3, 3, 1]
    assert done == sorted(done) and done[-1] == 7
    got = [r["quality"] for c in chunks for r in c]
    want = [quality_lp(g.extremes()[0], gravity_task().points) for g in grasps]
    assert_allclose(got, want, rtol=1e-7, atol=1e-12)
    one = [grasp_quality(_write(tmp_path / f"g{i}.json", grasp_to_dict(g)), "gravity")["quality"]
           for i, g in enumerate(grasps)]
    assert_allclose(got, one, rtol=1e-9, atol=1e-12)


def test_lines_of_two_kinds_stop_at_the_first_other_line(tmp_path: Path) -> None:
    planar = load_grasp("builtin:disk-3-frictionless")
    path = tmp_path / "mixed.jsonl"
    path.write_text(json.dumps(grasp_to_dict(load_grasp("builtin:octahedron-8-hard"))) + "\n"
                    + json.dumps(planar_grasp_to_dict(planar)) + "\n")
    it = iter_quality_lines(str(path), chunk=1)
    first = next(it)  # the line before the bad one is done and handed out first
    assert len(first) == 1 and first[0]["force_closure"] is True
    with pytest.raises(InputError, match=rf"mixed.jsonl: line 2: a planar \({planar.dim}-D "
                                         r"wrench\) grasp after 3-D ones; the file must hold "
                                         r"one kind"):
        next(it)

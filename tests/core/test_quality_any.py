"""Issue 10: the quality of ANY grasp (Definition 5), including grasps that do not span R^6.

The hull code evaluates a lower-rank grasp in its own span; every value is
checked against the LP form (:func:`exgrasp.core.quality.quality_lp`, HiGHS on
Definition 5 directly), which needs no hull, or against a known value.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp import assess
from exgrasp.cli import main
from exgrasp.core.contact import ContactModel
from exgrasp.core.grasp import Grasp
from exgrasp.core.quality import is_force_closure, quality, quality_lp
from exgrasp.core.task import ball_task, gravity_task, polytope_task

FRICTIONLESS = ContactModel("frictionless", 0.0, 1)
HARD = ContactModel("hard", 0.5, 6)
X_PAIR = Grasp([[0.05, 0, 0], [-0.05, 0, 0]], [[1, 0, 0], [-1, 0, 0]], (FRICTIONLESS,))
"""Two opposed frictionless fingers on the x axis: wrenches (-1,0,...) and (+1,0,...)."""


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _sphere_through_com(n: int, seed: int) -> Grasp:
    d = np.random.default_rng(seed).normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return Grasp(0.05 * d, d, (FRICTIONLESS,))


# --------------------------------------------------------------------------- required results


def test_opposed_frictionless_fingers_on_the_x_axis():
    w = X_PAIR.extremes()[0]
    r = assess(w, ball_task())
    assert r.quality == 0.0 and r.force_closure is False and r.rank == 1
    assert is_force_closure(w) is False
    along = polytope_task([[1, 0, 0, 0, 0, 0], [-0.5, 0, 0, 0, 0, 0]])
    assert_allclose(quality(w, along), 1.0, rtol=1e-12)
    assert_allclose(quality_lp(w, along.points), 1.0, rtol=1e-9)
    across = polytope_task([[0, 1, 0, 0, 0, 0]])
    assert quality(w, across) == 0.0
    assert quality_lp(w, across.points) == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_sphere_contacts_with_normals_through_the_com_ball_quality_zero(seed):
    g = _sphere_through_com(12, seed)
    w = g.extremes()[0]
    assert_allclose(w[:, 3:], 0.0, atol=1e-15)  # no torque at all
    r = assess(w, ball_task())
    assert r.quality == 0.0 and r.force_closure is False and r.rank == 3
    # a pure-force task lies in the span: a positive quality, as the LP finds it
    t = gravity_task()
    assert_allclose(quality(w, t), quality_lp(w, t.points), rtol=1e-7)
    assert quality(w, t) > 0


_PAIR_CODE = (
    "import exgrasp, json\n"
    "fl = exgrasp.ContactModel('frictionless', 0.0, 1)\n"
    "g = exgrasp.Grasp([[0.05, 0, 0], [-0.05, 0, 0]], [[1, 0, 0], [-1, 0, 0]], (fl,))\n"
    "w = g.extremes()[0]\n"
    "t = exgrasp.polytope_task([[1, 0, 0, 0, 0, 0], [-0.5, 0, 0, 0, 0, 0]])\n"
)


def _fresh(code: str):  # noqa: ANN202
    res = subprocess.run([sys.executable, "-c", _PAIR_CODE + code], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_quality_of_any_grasp_through_the_public_api():
    got = _fresh("r = exgrasp.assess(w, exgrasp.ball_task())\n"
                 "print(json.dumps([exgrasp.assess(w, t).quality, r.quality, r.force_closure,\n"
                 "                  exgrasp.is_force_closure(w),\n"
                 "                  exgrasp.qualities([g, g], t).tolist()]))\n")
    assert got == [1.0, 0.0, False, False, [1.0, 1.0]]


def test_exgrasp_quality_function_is_callable_twice():
    got = _fresh("print(json.dumps([exgrasp.quality(w, t), exgrasp.quality(w, t)]))\n")
    assert got == [1.0, 1.0]


# --------------------------------------------------------------------------- properties


def _subspace_case(rng: np.random.Generator, rank: int):
    """Wrenches spanning a random ``rank``-dimensional subspace ``B`` of R^6, origin inside."""
    basis = np.linalg.qr(rng.normal(size=(6, rank)))[0].T  # (rank, 6), orthonormal rows
    coords = rng.normal(size=(3 * rank + 2, rank))
    return coords @ basis, basis


@pytest.mark.parametrize("seed", range(16))
def test_lower_rank_quality_equals_the_lp_inside_and_is_zero_outside_the_span(seed):
    rng = np.random.default_rng(seed)
    rank = 2 + seed % 4  # 2..5
    w, basis = _subspace_case(rng, rank)
    r = assess(w, ball_task())
    assert r.rank == rank and r.quality == 0.0 and r.force_closure is False
    inside = polytope_task(rng.normal(size=(5, rank)) @ basis)
    q = quality(w, inside)
    assert_allclose(q, quality_lp(w, inside.points), rtol=1e-6)
    outside = polytope_task(np.vstack([inside.points, rng.normal(size=(1, 6))]))
    assert quality(w, outside) == 0.0
    assert quality_lp(w, outside.points) == 0.0


@pytest.mark.parametrize("seed", range(6))
def test_lower_rank_quality_is_invariant_under_rotations_of_wrench_space(seed):
    rng = np.random.default_rng(100 + seed)
    w, basis = _subspace_case(rng, 3)
    task = polytope_task(rng.normal(size=(4, 3)) @ basis)
    rot = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    assert_allclose(quality(w @ rot.T, polytope_task(task.points @ rot.T)), quality(w, task),
                    rtol=1e-9)


def test_coplanar_contacts_pushing_in_their_plane_do_planar_tasks():
    """Contacts in z = 0 with in-plane normals off the centre (both ways): span (fx, fy, tz)."""
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    twist = 0.3 * (-1.0) ** np.arange(6)  # alternate sides: torques of both signs
    pos = 0.05 * np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)
    nor = np.stack([np.cos(angles + twist), np.sin(angles + twist), 0 * angles], axis=1)
    w = Grasp(pos, nor, (FRICTIONLESS,)).extremes()[0]
    in_plane = polytope_task([[1, 0, 0, 0, 0, 0], [0, -1, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0.01]])
    assert assess(w, in_plane).rank == 3
    q = quality(w, in_plane)
    assert q > 0
    assert_allclose(q, quality_lp(w, in_plane.points), rtol=1e-7)
    assert quality(w, gravity_task()) == 0.0  # fz is out of reach


def test_all_zero_wrenches_have_quality_zero_and_a_zero_task_is_infinite():
    w = np.zeros((4, 6))
    r = assess(w, ball_task())
    assert r.rank == 0 and r.quality == 0.0 and r.facets == 0
    assert assess(w, polytope_task(np.zeros((2, 6)))).quality == np.inf


# --------------------------------------------------------------------------- CLI, one grasp


def _write(path, doc) -> str:
    path.write_text(json.dumps(doc))
    return str(path)


def test_cli_quality_of_a_grasp_that_does_not_span(tmp_path, capsys):
    from exgrasp.io import grasp_to_dict

    gpath = _write(tmp_path / "pair.json", grasp_to_dict(X_PAIR))
    code, out, err = run(["quality", gpath], capsys)
    assert code == 0, err
    assert json.loads(out) == {"quality": 0.0, "force_closure": False, "facets": 2, "rank": 1}
    tpath = _write(tmp_path / "along.json",
                   {"type": "polytope", "wrenches": [[1, 0, 0, 0, 0, 0], [-0.5, 0, 0, 0, 0, 0]]})
    code, out, _ = run(["quality", gpath, "--task", tpath], capsys)
    assert code == 0 and json.loads(out)["quality"] == pytest.approx(1.0, rel=1e-12)
    tpath = _write(tmp_path / "across.json", {"type": "polytope", "wrenches": [[0, 1, 0, 0, 0, 0]]})
    code, out, _ = run(["quality", gpath, "--task", tpath], capsys)
    assert code == 0 and json.loads(out)["quality"] == 0.0


def test_cli_quality_of_a_spanning_grasp_keeps_its_fields(capsys):
    from exgrasp.core.hull import Hull
    from exgrasp.mesh.examples import builtin_example

    code, out, _ = run(["quality", "builtin:octahedron-8-hard"], capsys)
    hull = Hull.of(builtin_example("octahedron-8-hard").extremes()[0])
    data = json.loads(out)
    assert code == 0 and data["rank"] == 6 and data["facets"] == hull.n_facets
    assert data["force_closure"] is True and 0 < data["quality"] < 1


# --------------------------------------------------------------------------- Python, many grasps



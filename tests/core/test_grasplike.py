"""The GraspLike protocol (core/grasplike.py): both grasp types satisfy it, and the region
code asks it instead of sniffing types (issue 10, "one dimension-generic path")."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.grasplike import GraspLike, classes_by_model
from exgrasp.core.task import ball_task
from exgrasp.mesh.examples import builtin_example
from exgrasp.planar.model import PlanarContactModel, PlanarGrasp, planar_ball_task, planar_example
from exgrasp.regions.sample import contact_classes

SRC = Path(__file__).resolve().parents[2] / "src" / "exgrasp"
HARD = ContactModel("hard", 0.5, 6)
SOFT = ContactModel("soft", 0.5, 6, 0.01)


def _mixed_grasp() -> Grasp:
    """Four contacts on a cube's faces with models hard, soft, hard, soft."""
    pos = np.array([[0.05, 0.01, 0.0], [-0.05, 0.0, 0.02], [0.0, 0.05, -0.01], [0.0, -0.05, 0.0]])
    nor = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
    return Grasp(pos, nor, (HARD, SOFT, HARD, SOFT), np.array([0.001, 0.0, 0.0]), 0.07)


def _planar_mixed() -> PlanarGrasp:
    pos = np.array([[0.05, 0.01], [-0.05, 0.0], [0.0, -0.05]])
    nor = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0]])
    return PlanarGrasp(pos, nor, (PlanarContactModel("hard", 0.4), PlanarContactModel("frictionless"),
                                  PlanarContactModel("hard", 0.4)), (0.0, 0.01), 0.05, 3)


EXAMPLES = {
    "grasp": lambda: builtin_example("octahedron-8-hard"),
    "mixed-grasp": _mixed_grasp,
    "planar-3": lambda: planar_example("square-3-hard"),
    "planar-2": lambda: planar_example("disk-4-frictionless"),
    "planar-mixed": _planar_mixed,
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_both_grasp_types_are_grasplike(name):
    assert isinstance(EXAMPLES[name](), GraspLike)


def test_things_that_are_not_grasps_are_not_grasplike():
    assert not isinstance(object(), GraspLike)
    assert not isinstance(ball_task(), GraspLike)
    assert not isinstance(HARD, GraspLike)


def _protocol_members() -> dict[str, object]:
    skip = {"__init__", "__subclasshook__", "__class_getitem__", "__init_subclass__"}
    return {k: v for k, v in vars(GraspLike).items()
            if not k.startswith("_") and k not in skip}


@pytest.mark.parametrize("cls", [Grasp, PlanarGrasp])
def test_structural_check_signatures_match_the_protocol(cls):
    """A mypy-like structural check (the project runs no type checker): every member the
    protocol declares exists on the class with the same kind and parameter names."""
    members = _protocol_members()
    assert {"extremes", "candidate_wrenches", "candidate_classes", "wrench_dim", "n_contacts",
            "models", "with_contacts", "contact_extremes"} <= set(members)
    for name, member in members.items():
        if isinstance(member, property):
            assert isinstance(getattr(cls, name, None), property) or name in cls.__dataclass_fields__, name
        elif callable(member):
            theirs = getattr(cls, name)
            assert list(inspect.signature(theirs).parameters) == list(
                inspect.signature(member).parameters), name
    for name in GraspLike.__annotations__:
        assert name in cls.__dataclass_fields__, name


@pytest.mark.parametrize(("name", "dim"), [("grasp", 6), ("mixed-grasp", 6), ("planar-3", 3),
                                           ("planar-2", 2), ("planar-mixed", 3)])
def test_wrench_dim_is_the_width_of_the_extremes(name, dim):
    g = EXAMPLES[name]()
    w, owner, _ = g.extremes()
    assert g.wrench_dim == dim == w.shape[1]
    assert owner.max() == g.n_contacts - 1


def test_classes_by_model_groups_in_order_of_first_appearance():
    assert classes_by_model(["a", "b", "a", "c", "b"]) == [[0, 2], [1, 4], [3]]
    assert classes_by_model([]) == []


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_candidate_classes_share_wrenches_and_only_they(name):
    """What a class claims: the candidate wrenches of its contacts are the same function of
    the candidate; contacts of different classes give different wrenches."""
    g = EXAMPLES[name]()
    classes = g.candidate_classes()
    assert sorted(n for c in classes for n in c) == list(range(g.n_contacts))
    rng = np.random.default_rng(11)
    d = g.positions.shape[1]
    pos = rng.normal(scale=0.05, size=(40, d))
    nor = rng.normal(size=(40, d))
    nor /= np.linalg.norm(nor, axis=1, keepdims=True)
    y = [g.candidate_wrenches(n, pos, nor) for n in range(g.n_contacts)]
    for c in classes:
        for n in c[1:]:
            assert_allclose(y[n], y[c[0]], rtol=0, atol=0)
    heads = [c[0] for c in classes]
    for i, a in enumerate(heads):
        for b in heads[i + 1:]:
            assert y[a].shape != y[b].shape or not np.allclose(y[a], y[b])


def test_mixed_models_give_two_classes():
    assert _mixed_grasp().candidate_classes() == [[0, 2], [1, 3]]
    assert _planar_mixed().candidate_classes() == [[0, 2], [1]]


def test_a_subclass_with_its_own_wrenches_gets_one_class_per_contact():
    class Shifted(Grasp):
        def candidate_wrenches(self, n, positions, normals):  # noqa: ANN001, ANN201
            return super().candidate_wrenches(n, positions, normals) + n

    base = _mixed_grasp()
    g = Shifted(base.positions, base.normals, base.models, base.center_of_mass, base.torque_scale)
    assert isinstance(g, GraspLike)
    assert g.candidate_classes() == [[0], [1], [2], [3]]


@pytest.mark.parametrize("name", ["grasp", "mixed-grasp", "planar-3", "planar-mixed"])
def test_contact_classes_asks_the_example(name):
    g = EXAMPLES[name]()
    task = ball_task() if g.wrench_dim == 6 else planar_ball_task(1.0, g.wrench_dim)
    fam = Family.build(g, task, "any-task", 0.5)
    assert contact_classes(fam) == g.candidate_classes()


def test_with_contacts_keeps_the_type():
    for name in sorted(EXAMPLES):
        g = EXAMPLES[name]()
        moved = g.with_contacts(g.positions[::-1], g.normals[::-1])
        assert type(moved) is type(g)
        assert_allclose(moved.positions, g.positions[::-1], atol=0)


def _calls(path: Path, func: str) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    fn = next(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == func)
    return [n.func.id for n in ast.walk(fn)
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)]


def test_no_type_sniffing_left_in_the_region_code():
    """contact_classes and region_points ask the objects; neither isinstance on a grasp type,
    type(...) nor hasattr remains (issue 10)."""
    assert not {"isinstance", "type", "hasattr"} & set(_calls(SRC / "regions" / "sample.py",
                                                             "contact_classes"))
    assert "hasattr" not in _calls(SRC / "regions" / "draw.py", "region_points")

"""exgrasp.tol: the one home of tolerances; each positive and finite, and the relations the code relies on."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from exgrasp.core.hull import wrench_scale
from exgrasp.tol import LIMITS, PHYSICS, TOL, Limits, Physics, Tolerances

FIELDS = [f.name for f in dataclasses.fields(Tolerances)]
EPS = float(np.finfo(np.float64).eps)


@pytest.mark.parametrize("name", FIELDS)
def test_every_tolerance_is_a_positive_finite_float(name):
    value = getattr(TOL, name)
    assert isinstance(value, float) and math.isfinite(value) and value > 0, (name, value)


def test_tol_is_the_default_and_frozen():
    assert Tolerances() == TOL
    with pytest.raises(dataclasses.FrozenInstanceError):
        TOL.membership = 0.0  # type: ignore[misc]


def test_relative_tolerances_are_small_and_above_rounding():
    """Relative tolerances sit between the rounding of a 6-D dot product and the data's size."""
    for name in ("incidence", "membership", "facet_merge", "zero_offset", "rank", "lp",
                 "zero_facet_slack", "plane_distance", "touch", "plane_angle"):
        value = getattr(TOL, name)
        assert 100 * 6 * EPS < value <= 1e-5, (name, value)


def test_membership_threshold_is_below_what_it_guards():
    """The membership margin shrinks regions by far less than the facets are resolved."""
    assert TOL.membership < TOL.incidence
    assert TOL.membership < TOL.zero_offset


def test_merged_facets_are_within_the_incidence_check():
    """hull.py refuses a merged facet whose vertices drift more than incidence / 2: merging
    facets that differ by facet_merge must pass that check."""
    assert TOL.facet_merge <= 0.5 * TOL.incidence


def test_distances_on_the_object_are_ordered():
    """On the object < reported off it < refused (relative to the bounding-box diagonal)."""
    assert TOL.touch < TOL.surface_distance <= TOL.landing_on < TOL.landing_far < 1.0
    assert TOL.plane_distance < TOL.surface_distance


def test_angles_and_unit_normal_are_in_range():
    assert 0 < TOL.normal_angle_deg < 90  # 180 - angle must point into the object
    assert TOL.plane_angle < math.radians(TOL.normal_angle_deg)
    assert TOL.unit_normal < 0.01
    # the docstring's hand-typed normals pass without a warning
    for n in ([0.577, 0.577, 0.577], [0.5, 0.866, 0.0]):
        assert abs(np.linalg.norm(n) - 1.0) <= TOL.unit_normal


def test_closure_margin_is_a_fraction():
    assert 0 < TOL.closure_margin < 1


def test_wrench_scale_is_the_largest_row_norm_and_never_zero():
    """The scale the relative tolerances multiply: max row norm, 1 for nothing or only zeros."""
    w = np.array([[3.0, 4.0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1.0]])
    assert wrench_scale(w) == 5.0
    assert wrench_scale(np.zeros((4, 6))) == 1.0
    assert wrench_scale(np.zeros((0, 6))) == 1.0
    rng = np.random.default_rng(0)
    x = rng.normal(size=(20, 6))
    for factor in (1e-6, 1.0, 1e6):  # scales with the data, so tolerances follow the units
        assert wrench_scale(factor * x) == pytest.approx(factor * wrench_scale(x), rel=1e-15)


# --------------------------------------------------------------------------------------
# LIMITS and PHYSICS
# --------------------------------------------------------------------------------------

LIMIT_FIELDS = [f.name for f in dataclasses.fields(Limits)]
PHYSICS_FIELDS = [f.name for f in dataclasses.fields(Physics)]


@pytest.mark.parametrize("name", LIMIT_FIELDS)
def test_every_limit_is_positive_finite_and_typed(name):
    value = getattr(LIMITS, name)
    field_type = {f.name: f.type for f in dataclasses.fields(Limits)}[name]
    assert type(value).__name__ == field_type, (name, value, field_type)  # counts are ints
    assert math.isfinite(value) and value > 0, (name, value)


@pytest.mark.parametrize("name", PHYSICS_FIELDS)
def test_every_contact_length_is_a_positive_finite_float_below_a_centimetre(name):
    value = getattr(PHYSICS, name)
    assert isinstance(value, float) and math.isfinite(value) and 0 < value < 0.01, (name, value)


def test_limits_and_physics_are_the_defaults_and_frozen():
    assert Limits() == LIMITS and Physics() == PHYSICS
    with pytest.raises(dataclasses.FrozenInstanceError):
        LIMITS.contacts = 5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        PHYSICS.touch = 1.0  # type: ignore[misc]


def test_limits_relations():
    """A friction pyramid has at least 3 edges; the smallest accepted length 1/magnitude and
    products of two coordinates stay far inside double precision; regions files may report
    values beyond the input range (areas are squares of lengths)."""
    assert LIMITS.edges >= 3
    assert LIMITS.magnitude**2 < 1e300 / 1e6 and (1 / LIMITS.magnitude) ** 2 > 1e-300 * 1e6
    assert LIMITS.real >= LIMITS.magnitude**2
    assert LIMITS.outline_bytes <= LIMITS.mesh_bytes
    assert LIMITS.task_samples <= LIMITS.task_wrenches
    assert LIMITS.attempts >= 1


def test_contact_lengths_are_ordered():
    """The relations sim/ and hands/ rely on: a touch is detected within the margin; a closing
    step leaves less penetration than an accepted grasp may have; the IK's aimed depth plus its
    "deep" margin, and its reach tolerance, stay below the accepted penetration."""
    from exgrasp.hands.ik import TARGET_DEPTH  # an aim, not a tolerance: it stays in hands.ik

    assert PHYSICS.touch < PHYSICS.detect_margin
    assert PHYSICS.touch < PHYSICS.close_penetration < PHYSICS.penetration
    assert PHYSICS.self_penetration <= PHYSICS.close_penetration
    assert PHYSICS.finger_overlap < PHYSICS.penetration
    assert TARGET_DEPTH + PHYSICS.ik_deep < PHYSICS.penetration
    assert TARGET_DEPTH + PHYSICS.ik_depth < PHYSICS.penetration
    assert PHYSICS.self_clearance > PHYSICS.self_penetration  # the IK aims clear of a collision


# --------------------------------------------------------------------------------------
# Same check in 3-D and in the plane: "toward parallel to up"
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("sine, refused", [(0.0, True), (0.1 * TOL.parallel, True),
                                           (10 * TOL.parallel, False), (1e-3, False)])
def test_rotation_task_parallel_check_is_the_same_in_3d_and_planar(sine, refused):
    """Both refuse ``toward`` within ``TOL.parallel`` (sine of the angle) of ``up``; the
    planar check used 1e-12 before and accepted what 3-D refused."""
    from exgrasp.core.task import rotation_task
    from exgrasp.errors import InputError
    from exgrasp.planar.model import planar_rotation_task

    cos = math.sqrt(1 - sine**2)
    cases = [(lambda: rotation_task(up=(0, 0, 1), toward=(sine, 0, cos))),
             (lambda: planar_rotation_task(up=(0.0, 1.0), toward=(sine, cos)))]
    for make in cases:
        if refused:
            with pytest.raises(InputError, match="toward"):
                make()
        else:
            assert make().points.shape[0] > 0


# --------------------------------------------------------------------------------------
# No bare tolerance literal outside tol.py
# --------------------------------------------------------------------------------------

SRC = Path(__file__).resolve().parents[1] / "src" / "exgrasp"
SPEED = "to be moved when the speed branch lands"
ALLOWED = {
    # (file under src/exgrasp, text of the source line that holds the literal): reason
    ("core/hull.py", "if abs(c) > 1e-6]"): "display rounding: terms of a printed facet equation",
    ("core/hull.py", "not 1e-6 <= torque / force <= 1e6"): "a units hint's range (mm vs m), not a tolerance",
    ("regions/project.py", "if abs(_area(hull) - total) <= 1e-9 * total:"): SPEED,
}
KEYWORDS = {"atol", "rtol", "tol"}
GUARDS = {"max", "maximum"}  # max(x, 1e-300): a floor that keeps a divisor positive, not a tolerance


def _small_e_literals(node: ast.AST, text: str) -> list[ast.Constant]:
    """Float constants < 1e-2 written as ``Ne-M`` under ``node``, not inside a max() guard."""
    out: list[ast.Constant] = []

    def walk(n: ast.AST) -> None:
        if isinstance(n, ast.Call):
            f = n.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in GUARDS:
                return
        if isinstance(n, ast.Constant) and isinstance(n.value, float) and 0 < n.value < 1e-2:
            seg = ast.get_source_segment(text, n) or ""
            if "e-" in seg.lower():
                out.append(n)
        for child in ast.iter_child_nodes(n):
            walk(child)

    walk(node)
    return out


def _bare_tolerances() -> list[tuple[str, int, str]]:
    """(file, line, source line) of every literal tolerance outside tol.py."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        if rel == "tol.py":
            continue
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            roots: list[ast.AST] = []
            if isinstance(node, ast.Compare):
                roots = [node]
            elif isinstance(node, ast.keyword) and node.arg in KEYWORDS:
                roots = [node.value]
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                if any(isinstance(t, ast.Name) and t.id.lower().endswith("tol") for t in targets):
                    roots = [node.value] if node.value is not None else []
            for root in roots:
                for c in _small_e_literals(root, text):
                    found.append((rel, c.lineno, lines[c.lineno - 1].strip()))
    return sorted(set(found))


def _allowed(rel: str, line: str) -> bool:
    return any(rel == f and snippet in line for f, snippet in ALLOWED)


def test_no_bare_tolerance_literal_outside_tol():
    """A float literal < 1e-2 written as ``Ne-M`` in a comparison, an ``atol=``/``rtol=``/
    ``tol=`` keyword or an assignment to a ``*tol`` name belongs in exgrasp.tol."""
    bad = [f"{rel}:{n}: {line}" for rel, n, line in _bare_tolerances() if not _allowed(rel, line)]
    assert not bad, "tolerances outside exgrasp/tol.py:\n" + "\n".join(bad)


def test_every_allow_list_entry_is_still_needed():
    """Remove an entry once its literal is gone (e.g. after the speed branch is merged)."""
    hits = _bare_tolerances()
    stale = [(f, s) for f, s in ALLOWED if not any(rel == f and s in line for rel, _, line in hits)]
    assert not stale, stale


def test_the_literal_check_catches_what_it_should(tmp_path):
    """The detector itself: flags comparisons, tolerance keywords and *tol names; ignores max()
    guards, plain decimals and large numbers."""
    text = ("a = x < 1e-9\nb = isclose(x, y, rtol=1e-7)\nmy_tol = 3e-4\n"
            "c = y / max(z, 1e-300) > 2\nd = x < 0.001\ne = x < 1e3\nf = x * 1e-9\n")
    tree = ast.parse(text)
    flagged = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            flagged |= {c.lineno for c in _small_e_literals(node, text)}
        elif isinstance(node, ast.keyword) and node.arg in KEYWORDS:
            flagged |= {c.lineno for c in _small_e_literals(node.value, text)}
        elif isinstance(node, ast.Assign) and node.targets[0].id.endswith("tol"):
            flagged |= {c.lineno for c in _small_e_literals(node.value, text)}
    assert flagged == {1, 2, 3}

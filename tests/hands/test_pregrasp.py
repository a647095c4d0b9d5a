"""The pre-grasp search of ``hand example --close`` without a pose: poses, choice, warning."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from exgrasp.core.quality import quality_lp
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.mesh.builtin import builtin_object

from .conftest import ALLEGRO

# a few candidates only (closing in MuJoCo is the slow part): on the cylinder the Allegro
# hand's default (+x, roll 0) is not force-closure; rolls 90 and 270 deg on that side are
FEW_ROLLS = (0.0, 0.5 * math.pi, 1.5 * math.pi)
CROSS = np.vstack([np.eye(6), -np.eye(6)])  # the 12 vertices of the unit cross-polytope


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


@pytest.fixture(scope="module")
def allegro():
    from exgrasp.hands.model import load_hand

    return _quiet(load_hand, str(ALLEGRO))


@pytest.fixture(scope="module")
def allegro_cylinder(allegro):
    from exgrasp.hands.pregrasp import search_pregrasp

    return _quiet(search_pregrasp, allegro, builtin_object("cylinder"), axes=("+x",), rolls=FEW_ROLLS)


def _independent_closure(ex):
    """Force closure and the ball Q of an example from its wrench extremes, without exgrasp's
    hull or quality code: the LP of Definition 5 on the cross-polytope (> 0 exactly when the
    origin is interior) and the smallest facet offset of scipy's Qhull (the ball Q)."""
    w = ex.grasp.extremes()[0]
    lp = quality_lp(w, CROSS)
    eq = ConvexHull(w).equations  # rows [n, -d]: n . x <= d, n unit
    return lp, float(np.min(-eq[:, -1]))


def test_shortest_side_at_roll_zero_is_the_default_pregrasp(exhand):
    from exgrasp.hands.example import default_pregrasp, pregrasp_pose, shortest_axis
    from exgrasp.hands.scene import build_scene

    for name in ("cylinder", "box", "mug"):
        obj = builtin_object(name)
        scene = build_scene(exhand, obj)
        assert pregrasp_pose(scene, obj, shortest_axis(obj)) == default_pregrasp(scene, obj)
    assert shortest_axis(builtin_object("box")) == "+z"  # half extents 50, 40, 30 mm


@pytest.mark.parametrize("axis,roll", [("+x", 0.0), ("-y", 0.5 * math.pi), ("-z", math.pi)])
def test_pregrasp_pose_faces_the_centre_from_the_named_side(exhand, axis, roll):
    """The palm normal (world) is -approach, the fingers the shorter other axis turned by roll
    about the approach axis, the wrist on the named side beyond the bounding box."""
    from exgrasp.hands.example import PREGRASP_STANDOFF, hand_frame, pregrasp_pose
    from exgrasp.hands.pose import quat_to_matrix
    from exgrasp.hands.scene import build_scene

    box = builtin_object("box")  # half extents 50, 40, 30 mm about the origin
    scene = build_scene(exhand, box)
    normal, finger, _ = hand_frame(scene)
    pose = pregrasp_pose(scene, box, axis, roll)
    rot = quat_to_matrix(pose.quaternion)
    k = "xyz".index(axis[1])
    approach = np.eye(3)[k] * (1.0 if axis[0] == "+" else -1.0)
    other = [i for i in (2, 1, 0) if i != k][0]  # the shorter of the two other half extents
    middle = np.eye(3)[other]
    expected = math.cos(roll) * middle + math.sin(roll) * np.cross(approach, middle)
    np.testing.assert_allclose(rot @ normal, -approach, atol=1e-9)
    np.testing.assert_allclose(rot @ finger, expected, atol=1e-9)
    half = (0.05, 0.04, 0.03)[k]
    assert np.asarray(pose.position) @ approach > half + PREGRASP_STANDOFF
    np.testing.assert_allclose(np.asarray(pose.position) - approach * (np.asarray(pose.position) @ approach),
                               0.0, atol=1e-12)


def test_off_face_angles_on_the_box():
    """The box's top face (z = 0.03) has the normal +z: a contact there with normal +z is 0 deg
    off, one tilted by 45 deg about x is 45 deg off, one on the rim with a normal between the
    top and the +y face is 45 deg off whichever of the two faces is the closest."""
    from exgrasp.hands.pregrasp import off_face_angles

    box = builtin_object("box")
    s = math.sqrt(0.5)
    points = np.array([[0.01, 0.0, 0.03], [0.01, 0.0, 0.03], [0.0, 0.04, 0.03]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, s, s], [0.0, s, s]])
    np.testing.assert_allclose(off_face_angles(box, points, normals), [0.0, 45.0, 45.0], atol=1e-6)


def test_bad_axis_is_refused(exhand):
    from exgrasp.hands.example import pregrasp_pose
    from exgrasp.hands.pregrasp import pregrasp_example
    from exgrasp.hands.scene import build_scene

    box = builtin_object("box")
    with pytest.raises(InputError, match=r"pre-grasp axis: expected one of .*got 'x'"):
        pregrasp_pose(build_scene(exhand, box), box, "x")
    with pytest.raises(InputError, match=r"--approach: expected shortest or one of .*got 'up'"):
        pregrasp_example(exhand, box, "up")


def test_allegro_on_the_cylinder_gets_a_force_closure_example(allegro_cylinder):
    """The default (+x, roll 0) of the Allegro hand on the cylinder is not force-closure; the
    search keeps a candidate that is, checked by an LP and Qhull, not by the code under test."""
    s = allegro_cylinder
    assert len(s.outcomes) == 3
    default = s.outcomes[0]
    assert (default.candidate.axis, default.candidate.roll) == ("+x", 0.0)
    assert not default.force_closure
    assert s.chosen.force_closure and s.chosen.physical
    lp, q_hull = _independent_closure(s.example)
    assert lp > 1e-3  # the origin is interior: a cross-polytope of radius lp fits in the hull
    np.testing.assert_allclose(s.chosen.quality, q_hull, rtol=1e-6)
    # the rule: among the force-closure candidates with the fewest off-face contacts, the highest Q
    fc = [o for o in s.outcomes if o.force_closure and o.physical]
    fewest = min(o.off_face for o in fc)
    assert s.chosen.off_face == fewest
    assert s.chosen.quality == max(o.quality for o in fc if o.off_face == fewest)
    assert len(set(s.example.contacts.links)) == s.chosen.links >= 4
    summary = s.summary()["pregrasp"]
    assert summary["tried"] == 3 and summary["chosen"] == s.chosen.candidate.label
    assert [c["candidate"] for c in summary["candidates"]] == [o.candidate.label for o in s.outcomes]
    json.dumps(s.summary(), allow_nan=False)


def test_the_search_is_deterministic(allegro, allegro_cylinder):
    from exgrasp.hands.pregrasp import search_pregrasp

    again = _quiet(search_pregrasp, allegro, builtin_object("cylinder"), axes=("+x",), rolls=FEW_ROLLS)
    assert again.outcomes == allegro_cylinder.outcomes
    np.testing.assert_array_equal(again.example.contacts.points, allegro_cylinder.example.contacts.points)
    assert again.example.joints == allegro_cylinder.example.joints


def test_no_force_closure_candidate_warns(allegro):
    """The single default pre-grasp of the Allegro hand on the box (approach --approach
    shortest) closes to two contacts: not force-closure (the LP agrees), and it says so."""
    from exgrasp.hands.pregrasp import pregrasp_example

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDF's missing inertials
        warnings.filterwarnings("error", category=ExgraspWarning, message="no default pre-grasp")
        with pytest.raises(ExgraspWarning, match=r"no default pre-grasp of .*allegro_right.urdf on "
                                                 r"builtin:box gives a force-closure example "
                                                 r"\(1 tried.*pass --pose"):
            pregrasp_example(allegro, builtin_object("box"), "shortest")
    s = _quiet(pregrasp_example, allegro, builtin_object("box"), "shortest")
    assert not s.chosen.force_closure
    assert quality_lp(s.example.grasp.extremes()[0], CROSS) == 0.0


def test_cli_approach_one_side_and_its_refusals(tmp_path, capsys):
    from exgrasp.cli import main

    out = tmp_path / "ex.json"
    with pytest.raises(SystemExit) as exc:
        main(["-q", "hand", "example", "builtin:exhand", "--object", "builtin:box", "--close",
              "--approach", "+z", "--out", str(out)])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["pregrasp"]["tried"] == 1 and summary["pregrasp"]["axis"] == "+z"
    assert out.exists()
    with pytest.raises(SystemExit) as exc:
        main(["hand", "example", "builtin:exhand", "--object", "builtin:box", "--approach", "+z",
              "--out", str(tmp_path / "b.json")])
    assert exc.value.code == 2
    assert "--approach +z: only with --close and without --pose" in capsys.readouterr().err


def test_cli_verbose_says_which_candidate_won(tmp_path, capsys):
    from exgrasp.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["-v", "hand", "example", "builtin:exhand", "--object", "builtin:box", "--close",
              "--approach", "+z", "--out", str(tmp_path / "ex.json")])
    assert exc.value.code == 0
    err = capsys.readouterr().err
    assert "exgrasp: pre-grasp +z roll 0 deg: force closure " in err
    assert "exgrasp: pre-grasp: chose +z roll 0 deg of 1 tried" in err

"""Issue 11, item 5 for planar examples: each contact is checked against the outline."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from exgrasp.cli import main
from exgrasp.errors import ExgraspWarning, InputError
from exgrasp.formats.planar import planar_grasp_to_dict
from exgrasp.formats.polygon import load_outline
from exgrasp.planar.fit import check_planar_example_on_outline, nearest_on_outline, planar_example_made_on
from exgrasp.planar.model import PLANAR_EXAMPLES, PlanarGrasp, planar_example
from exgrasp.planar.outline import Outline
from exgrasp.tol import TOL


def _with(g: PlanarGrasp, positions=None, normals=None, com=None) -> PlanarGrasp:
    return PlanarGrasp(g.positions if positions is None else positions,
                       g.normals if normals is None else normals, g.models,
                       g.center_of_mass if com is None else com, g.torque_scale, g.dim)


def _write(tmp_path, g: PlanarGrasp, name: str = "g.json", **extra) -> str:
    path = tmp_path / name
    path.write_text(json.dumps({**planar_grasp_to_dict(g), **extra}))
    return str(path)


@pytest.mark.parametrize("name", sorted(PLANAR_EXAMPLES))
def test_item5_planar_builtins_on_their_own_outlines_pass_silently(name):
    obj = f"builtin:{PLANAR_EXAMPLES[name][0]}"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        example = f"builtin:{name}"
        assert check_planar_example_on_outline(planar_example(name), load_outline(obj), obj, example,
                                               planar_example_made_on(example)) == []


def test_item5_planar_inward_normal_is_refused_naming_the_contact(tmp_path, capsys):
    g = planar_example("square-4-frictionless")
    normals = np.array(g.normals)
    normals[2] *= -1.0
    path = _write(tmp_path, _with(g, normals=normals))
    with pytest.raises(InputError, match=r"contact 2's normal points into builtin:square \(angle 180 deg"):
        check_planar_example_on_outline(_with(g, normals=normals), load_outline("builtin:square"),
                                        "builtin:square", path, None)
    for argv in (["regions", path, "--object", "builtin:square", "--samples", "400", "--out",
                  str(tmp_path / "r")],
                 ["quality", path, "--object", "builtin:square"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith(f"exgrasp: error: {path}: contacts: contact 2's")
        assert "contact 0" not in err and "contact 1" not in err and "contact 3" not in err
    assert not (tmp_path / "r" / "regions.json").exists()


def test_item5_planar_contact_off_the_outline_is_warned_with_its_distance(tmp_path, capsys):
    g = planar_example("square-3-hard")  # contacts on the right, left and bottom sides
    pos = np.array(g.positions)
    pos[1, 0] -= 0.005  # 5 mm outside the left side (the square is 0.141 m across)
    moved = _with(g, positions=pos)
    expected = (r"contact 1 is 0\.005 from the outline of builtin:square "
                r"\(3\.54 % of its size; nearest boundary point \[-0\.05, 0\.01\]\)")
    with pytest.warns(ExgraspWarning, match=expected):
        problems = check_planar_example_on_outline(moved, load_outline("builtin:square"),
                                                   "builtin:square", "g.json", None)
    assert len(problems) == 1
    path = _write(tmp_path, moved)
    with pytest.raises(SystemExit) as exc:
        main(["regions", path, "--object", "builtin:square", "--task", "gravity", "--samples", "400",
              "--no-pictures", "--out", str(tmp_path / "r")])
    assert exc.value.code == 0
    err = capsys.readouterr().err
    assert f"exgrasp: warning: {path}: contact 1 is 0.005 from the outline" in err
    assert (tmp_path / "r" / "regions.json").is_file()
    # a normal 40 deg off the edge's (between TOL.normal_angle_deg and 150 deg) warns too
    a = np.radians(TOL.normal_angle_deg + 10.0)
    normals = np.array(g.normals)
    normals[0] = [np.cos(a), np.sin(a)]
    with pytest.warns(ExgraspWarning, match=r"contact 0's normal is 40 deg from the edge normal"):
        check_planar_example_on_outline(_with(g, normals=normals), load_outline("builtin:square"),
                                        "builtin:square", "g.json", None)
    # -q: the warning is not printed
    with pytest.raises(SystemExit) as exc:
        main(["-q", "quality", path, "--object", "builtin:square", "--task", "gravity"])
    assert exc.value.code == 0 and capsys.readouterr().err == ""


def test_item5_planar_positions_in_the_outlines_own_frame_are_refused(tmp_path):
    square = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    poly = tmp_path / "far.json"
    poly.write_text(json.dumps({"format": "exgrasp.polygon/1", "vertices": (square + [1.0, 2.0]).tolist()}))
    g = planar_example("square-3-hard")
    own = _with(g, positions=np.array(g.positions) + [1.0, 2.0])  # center_of_mass stays [0, 0]
    path = _write(tmp_path, own)
    with pytest.raises(InputError, match=r"fit the outline's own frame, not the example's: set the "
                                         r"example's center_of_mass to \[1, 2\]"):
        check_planar_example_on_outline(own, load_outline(str(poly)), str(poly), path, None)
    # with center_of_mass [1, 2] the same positions are right
    fixed = _with(own, com=[1.0, 2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_planar_example_on_outline(fixed, load_outline(str(poly)), str(poly), path, None) == []


def test_item5_planar_cross_object_examples_are_not_checked(tmp_path):
    g = planar_example("square-4-frictionless")
    normals = -np.array(g.normals)  # all inward on a square: certain, were it the same object
    path = _write(tmp_path, _with(g, normals=normals), object="builtin:triangle")
    assert planar_example_made_on(path) == "builtin:triangle"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        problems = check_planar_example_on_outline(_with(g, normals=normals),
                                                   load_outline("builtin:square"), "builtin:square", path,
                                                   planar_example_made_on(path))
    assert len(problems) == 4  # found, and deliberately not reported
    # a built-in disk example on the square: made on builtin:disk, not checked
    assert planar_example_made_on("builtin:disk-3-frictionless") == "builtin:disk"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_planar_example_on_outline(planar_example("disk-3-frictionless"), load_outline("builtin:square"),
                                        "builtin:square", "builtin:disk-3-frictionless", "builtin:disk")
    # the same example file with its own object named: checked and refused
    with pytest.raises(InputError, match="contact 0's normal points into"):
        check_planar_example_on_outline(_with(g, normals=normals), load_outline("builtin:square"),
                                        "builtin:square", path, "builtin:square")


def test_item5_planar_nearest_point_matches_a_dense_boundary_sampling():
    """nearest_on_outline against brute force: 20000 boundary samples of a random star polygon."""
    rng = np.random.default_rng(11)
    k = 9
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.03, 0.08, k)
    outline = Outline(np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1), "star")
    samples, sample_normals = outline.point_at(np.linspace(0, outline.perimeter, 20000, endpoint=False))
    spacing = outline.perimeter / 20000
    points = rng.uniform(-0.1, 0.1, (200, 2))
    fit = nearest_on_outline(outline, points)
    brute = np.linalg.norm(points[:, None, :] - samples[None, :, :], axis=2)
    best = brute.min(axis=1)
    assert np.all(fit.distance <= best + 1e-12)
    assert np.all(fit.distance >= best - spacing)
    assert np.allclose(np.linalg.norm(fit.closest - points, axis=1), fit.distance, atol=1e-12)
    # the closest points lie on the boundary (their own nearest distance is 0)
    assert np.all(nearest_on_outline(outline, fit.closest).distance < 1e-12)
    # away from vertices the edge normal is that of the brute-force nearest sample
    j = brute.argmin(axis=1)
    s_near = outline.arclength_of(fit.closest)
    cum = np.concatenate([[0.0], np.cumsum(outline.edge_lengths)])
    gap = np.min(np.abs(s_near[:, None] - cum[None, :]), axis=1)
    clear = gap > 2 * spacing
    assert clear.sum() > 50
    assert np.allclose(fit.edge_normals[clear], sample_normals[j[clear]])

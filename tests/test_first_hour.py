"""A new user's first hour (issue 11, items 5-8): own mesh in millimetres, an example in the
mesh's own frame, ``snap``, regions, why a region is empty, ``torque_scale: auto``.

Independent checks: distances to the surface by ``trimesh.proximity`` on the mesh file
itself, qualities by the LP form ``quality_lp``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from exgrasp.cli import main

CENTRE_MM = np.array([200.0, 100.0, 20.0])
"""Centre of the user's part in its own file coordinates (millimetres)."""
FACES = [  # (outward normal, a point on that face relative to the centre), 80 x 60 x 40 mm box
    ([1, 0, 0], [40, 5, 3]), ([-1, 0, 0], [-40, -5, 3]), ([0, 1, 0], [3, 30, -2]),
    ([0, -1, 0], [-3, -30, 2]), ([0, 0, -1], [1, 2, -20]),
]


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


@pytest.fixture
def part(tmp_path) -> Path:
    """An 80 x 60 x 40 mm box away from the origin of its file's coordinates."""
    m = trimesh.creation.box(extents=(80, 60, 40))
    m.apply_translation(CENTRE_MM)
    path = tmp_path / "part.stl"
    m.export(path)
    return path


def _grasp(positions, normals, com=None, torque_scale=None, **extra) -> dict:
    doc = {"format": "exgrasp.grasp/1", "contact_model": {"type": "hard", "friction": 0.5},
           "contacts": [{"position": list(map(float, p)), "normal": list(map(float, n))}
                        for p, n in zip(positions, normals, strict=True)]}
    if com is not None:
        doc["center_of_mass"] = list(map(float, com))
    if torque_scale is not None:
        doc["torque_scale"] = torque_scale
    doc.update(extra)
    return doc


def _own_frame_contacts() -> tuple[np.ndarray, np.ndarray]:
    pos = np.array([CENTRE_MM + p for _, p in FACES])
    nor = np.array([n for n, _ in FACES], dtype=float)
    return pos, nor


def _write(path: Path, doc: dict) -> Path:
    path.write_text(json.dumps(doc))
    return path


def _lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


# ------------------------------------------------------------------ item 5


def test_item5_positions_in_the_mesh_own_frame_get_one_clear_message(tmp_path, part, capsys):
    pos, nor = _own_frame_contacts()
    g = _write(tmp_path / "g.json", _grasp(pos, nor, com=[0, 0, 0], torque_scale="auto"))
    code, out, err = run(["regions", g, "--object", part, "--out", tmp_path / "o"], capsys)
    assert code == 2 and out == ""
    lines = _lines(err)
    assert len(lines) == 1 and lines[0].startswith("exgrasp: error: "), err
    assert "the positions fit the mesh's own frame" in lines[0]
    assert "center_of_mass to [200, 100, 20]" in lines[0]
    for n in range(len(FACES)):
        assert f"contact {n} is " in lines[0]
    assert not (tmp_path / "o" / "regions.json").exists()
    # following the message gives regions, in the mesh's own frame (translation 0)
    g2 = _write(tmp_path / "g2.json", _grasp(pos, nor, com=CENTRE_MM, torque_scale="auto"))
    code, out, err = run(["regions", g2, "--object", part, "--samples", 4000,
                          "--out", tmp_path / "o2"], capsys)
    assert code == 0, err
    assert json.loads(out)["empty_regions"] == []
    doc = json.loads((tmp_path / "o2" / "regions.json").read_text())
    assert_allclose(doc["object"]["translation_from_mesh"], [0, 0, 0], atol=1e-12)


def test_item5_translation_from_mesh_maps_results_back(tmp_path, part, capsys):
    pos, nor = _own_frame_contacts()
    # the same grasp in the example's frame (centre of mass at the origin)
    g = _write(tmp_path / "g.json", _grasp(pos - CENTRE_MM, nor, com=[0, 0, 0], torque_scale="auto"))
    code, out, err = run(["regions", g, "--object", part, "--samples", 4000,
                          "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    doc = json.loads((tmp_path / "o" / "regions.json").read_text())
    t = np.array(doc["object"]["translation_from_mesh"])
    assert_allclose(t, -CENTRE_MM, rtol=1e-12)
    from exgrasp.io import schema_errors

    assert schema_errors(doc, "regions") == []
    mesh = trimesh.load(part)  # the user's file, in its own coordinates
    for c in doc["contacts"]:
        rows = np.array(c["samples"])
        assert len(rows)
        _, dist, _ = trimesh.proximity.closest_point(mesh, rows[:, :3] - t)
        assert dist.max() < 1e-9 * 100


def test_item5_inward_normals_are_refused_per_contact(tmp_path, part, capsys):
    pos, nor = _own_frame_contacts()
    g = _write(tmp_path / "g.json", _grasp(pos, -nor, com=CENTRE_MM, torque_scale="auto"))
    code, _, err = run(["regions", g, "--object", part, "--out", tmp_path / "o"], capsys)
    assert code == 2
    (line,) = _lines(err)
    assert line.count("normal points into") == len(FACES)
    code, _, err = run(["quality", g, "--object", part], capsys)  # quality --object checks too
    assert code == 2 and "contact 0's normal points into" in err


def test_item5_a_contact_off_a_curved_surface_warns(tmp_path, capsys):
    from exgrasp.mesh.builtin import builtin_object
    from exgrasp.mesh.objects import sample_surface

    obj = builtin_object("sphere")  # r 0.05 m
    pos, nor, _ = sample_surface(obj, 6, seed=4)
    pos = pos.copy()
    pos[2] += 0.0016 * nor[2]  # 1.6 mm off
    g = _write(tmp_path / "g.json", _grasp(pos, nor, com=[0, 0, 0]))
    code, out, err = run(["regions", g, "--object", "builtin:sphere", "--samples", 2000,
                          "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    fit = [line for line in err.splitlines() if "from the surface" in line]
    assert len(fit) == 1 and "contact 2 is 0.0016 from the surface of builtin:sphere" in fit[0]
    assert "contact 0 " not in fit[0]


def test_item5_cross_object_use_is_not_refused(tmp_path, capsys):
    code, out, err = run(["regions", "builtin:octahedron-8-hard", "--object", "builtin:bowl",
                          "--task", "gravity", "--samples", 2000, "--out", tmp_path / "a"], capsys)
    assert code == 0, err
    assert "from the surface" not in err
    from exgrasp.formats.grasp import grasp_to_dict
    from exgrasp.mesh.examples import builtin_example

    doc = grasp_to_dict(builtin_example("octahedron-8-hard"))
    doc["object"] = "builtin:octahedron"  # says where it was made: use elsewhere is legitimate
    g = _write(tmp_path / "g.json", doc)
    code, out, err = run(["regions", g, "--object", "builtin:bowl", "--task", "gravity",
                          "--samples", 2000, "--out", tmp_path / "b"], capsys)
    assert code == 0, err
    assert "from the surface" not in err
    del doc["object"]  # says nothing: then the contacts are checked (they float: warnings)
    g = _write(tmp_path / "g3.json", doc)
    code, out, err = run(["regions", g, "--object", "builtin:bowl", "--task", "gravity",
                          "--samples", 2000, "--out", tmp_path / "c"], capsys)
    assert code == 0, err
    assert "from the surface of builtin:bowl" in err


# ------------------------------------------------------------------ item 6


def test_item6_snap_moves_points_fills_normals_keeps_models(tmp_path, part, capsys):
    pos, nor = _own_frame_contacts()
    offsets = np.array([1.5, -0.7, 2.0, 0.4, -1.1])  # along the normal, mm (negative: inside)
    rough = {"format": "exgrasp.grasp/1", "torque_scale": "auto", "name": "my first grasp",
             "contact_model": {"type": "hard", "friction": 0.7, "edges": 8},
             "contacts": [{"position": list(p + d * n), "name": f"finger {i}"}
                          for i, (p, n, d) in enumerate(zip(pos, nor, offsets, strict=True))]}
    rough["contacts"][4]["contact_model"] = {"type": "soft", "friction": 0.4, "torsion": 2.0}
    r = _write(tmp_path / "rough.json", rough)
    out_file = tmp_path / "g.json"
    code, out, err = run(["snap", r, "--object", part, "--out", out_file], capsys)
    assert code == 0, err
    report = json.loads(out)
    assert_allclose(report["moved"], np.abs(offsets), rtol=1e-9)
    assert_allclose(report["max_moved"], 2.0, rtol=1e-9)
    doc = json.loads(out_file.read_text())
    from exgrasp.formats.grasp import load_grasp

    g = load_grasp(str(out_file))
    assert_allclose(g.positions, pos, atol=1e-9)
    assert_allclose(g.normals, nor, atol=1e-12)
    assert_allclose(g.center_of_mass, CENTRE_MM, atol=1e-9)  # no center_of_mass: mesh's own frame
    assert [m.type for m in g.models] == ["hard"] * 4 + ["soft"]
    assert g.models[0].friction == 0.7 and g.models[0].edges == 8 and g.models[4].torsion == 2.0
    assert doc["object"] == str(part) and doc["name"] == "my first grasp"
    assert [c["name"] for c in doc["contacts"]] == [f"finger {i}" for i in range(5)]
    # the snapped grasp is accepted by regions on that object without a word about the fit
    code, out, err = run(["regions", out_file, "--object", part, "--samples", 4000,
                          "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    assert "surface" not in err and json.loads(out)["empty_regions"] == []
    code, _, err = run(["snap", r, "--object", part, "--out", out_file], capsys)
    assert code == 2 and "--force" in err


def test_item6_snap_to_stdout_reports_on_stderr(tmp_path, capsys):
    rough = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
             "contacts": [{"position": [0.0, 0.0, 0.2]}]}
    r = _write(tmp_path / "rough.json", rough)
    code, out, err = run(["snap", r, "--object", "builtin:sphere"], capsys)
    assert code == 0
    g = json.loads(out)
    assert_allclose(np.linalg.norm(g["contacts"][0]["position"]), 0.05, rtol=2e-2)  # faceted
    moved = float(re.search(r"contact 0 moved ([0-9.e-]+)", err).group(1))
    assert_allclose(moved, 0.2 - np.linalg.norm(g["contacts"][0]["position"]), rtol=1e-3)
    bad = _write(tmp_path / "bad.json", {"format": "exgrasp.grasp/1",
                                         "contacts": [{"position": [0, 0, "a"]}]})
    code, _, err = run(["snap", bad, "--object", "builtin:sphere"], capsys)
    assert code == 2 and "bad.json: contacts[0].position" in err


# ------------------------------------------------------------------ item 7


def test_item7_empty_region_reason_in_summary_and_regions_json(tmp_path, capsys):
    code, out, err = run(["regions", "builtin:mug-5-hard", "--object", "builtin:bowl", "--task",
                          "gravity", "--samples", 2000, "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    empty = summary["empty_regions"]
    assert empty  # the mug's example does not fit the bowl everywhere
    doc = json.loads((tmp_path / "o" / "regions.json").read_text())
    for n, c in enumerate(doc["contacts"]):
        assert ("empty_reason" in c) == (n in empty)
    assert set(summary["empty_reasons"]) == {str(n) for n in empty}
    for n in empty:
        assert summary["empty_reasons"][str(n)] == doc["contacts"][n]["empty_reason"]
        assert f"contact {n}: " in err
    from exgrasp.io import parse_regions, schema_errors

    assert schema_errors(doc, "regions") == []
    parse_regions(doc, "r.json")
    # the number in the reason, recomputed independently (one candidate at a time)
    from exgrasp.apps.pipeline import run_regions

    res = run_regions("builtin:mug-5-hard", "builtin:bowl", "gravity", "quality", 0.8, "sample",
                      500, 0, str(tmp_path / "p"), render=False)
    regions = res["_regions"]
    n = regions.empty[0]
    why = res["empty_reasons"][str(n)]
    m = re.search(r"misses facet (\d+) by ([0-9.e+-]+)", why)
    assert m, why
    fam = regions.family
    union, _ = fam.constraints(n)
    best, best_facet = np.inf, None
    for p, q in zip(regions.positions, regions.normals, strict=True):
        y = fam.candidate_wrenches(n, p[None], q[None])[0]  # (L, 6)
        short = {int(h): fam.acceptance[h] - max(float(w @ fam.hull.normals[h]) for w in y)
                 for h in union}
        h_worst = max(short, key=short.get)
        if short[h_worst] < best:
            best, best_facet = short[h_worst], h_worst
    assert int(m.group(1)) == best_facet
    assert_allclose(float(m.group(2)), best, rtol=5e-3)
    from exgrasp.regions.why import empty_reason

    few = empty_reason(fam, n, regions.positions, regions.normals, nearest=10)
    assert "(of the 10 candidates whose normals are nearest the example's)" in few


def test_item7_reason_names_a_facet_no_candidate_reaches():
    from exgrasp.core.family import Family
    from exgrasp.core.task import ball_task
    from exgrasp.mesh.examples import builtin_example
    from exgrasp.regions.why import empty_reason

    fam = Family.build(builtin_example("octahedron-8-frictionless"), ball_task(), "quality", 0.8)
    g = fam.example
    # one candidate at contact 0's place, normal reversed: pulls instead of pushes
    pos, nor = g.positions[:1], -g.normals[:1]
    why = empty_reason(fam, 0, pos, nor)
    union, _ = fam.constraints(0)
    y = fam.candidate_wrenches(0, pos, nor)[0]
    reach = np.array([max(float(w @ fam.hull.normals[h]) for w in y) - fam.acceptance[h]
                      for h in union])
    missed = int((reach < 0).sum())
    assert missed > 0
    assert why.startswith(f"no candidate's wrench reaches {missed} of the {len(union)} hull facets")
    assert "180 deg from the example's" in why


# ------------------------------------------------------------------ item 8


def _octahedron_doc(scale: float, torque_scale) -> dict:  # noqa: ANN001
    from exgrasp.formats.grasp import grasp_to_dict
    from exgrasp.mesh.examples import builtin_example

    doc = grasp_to_dict(builtin_example("octahedron-8-hard"))
    for c in doc["contacts"]:
        c["position"] = [scale * x for x in c["position"]]
    doc["torque_scale"] = torque_scale
    return doc


def test_item8_torque_scale_auto_does_not_depend_on_the_unit():
    from exgrasp.core.quality import quality, quality_lp
    from exgrasp.core.task import ball_task, gravity_task
    from exgrasp.formats.grasp import grasp_from_dict

    metres = grasp_from_dict(_octahedron_doc(1.0, "auto"), "m.json")
    mm = grasp_from_dict(_octahedron_doc(1000.0, "auto"), "mm.json")
    # contact at barycentric (0.5, 0.3, 0.2) of corners 0.1 m out: |(0.05, 0.03, 0.02)|
    assert_allclose(metres.torque_scale, np.sqrt(0.0038), rtol=1e-12)
    assert_allclose(mm.torque_scale, 1000 * np.sqrt(0.0038), rtol=1e-12)
    for task in (ball_task(), gravity_task()):
        q_m = quality(metres.extremes()[0], task)
        q_mm = quality(mm.extremes()[0], task)
        assert_allclose(q_mm, q_m, rtol=1e-9)
        if task.points is not None:  # the LP form needs the task's vertices
            assert_allclose(quality_lp(mm.extremes()[0], task.points), q_m, rtol=1e-6)
    # a given torque_scale is used as it is: values as before, unit-dependent
    one_m = grasp_from_dict(_octahedron_doc(1.0, 1.0), "m.json")
    one_mm = grasp_from_dict(_octahedron_doc(1000.0, 1.0), "mm.json")
    assert one_m.torque_scale == 1.0 and one_mm.torque_scale == 1.0
    assert_allclose(quality(one_m.extremes()[0], ball_task()), 0.02278718996, rtol=1e-8)
    assert quality(one_mm.extremes()[0], ball_task()) > 10 * quality(one_m.extremes()[0], ball_task())


@pytest.mark.parametrize("value,needle", [
    ("big", 'torque_scale: expected a length > 0 or "auto", got "big"'),
    (0, "torque_scale: expected a finite number >= 1e-12, got 0"),
])
def test_item8_torque_scale_bad_values_name_the_field(value, needle):
    from exgrasp.errors import InputError
    from exgrasp.formats.grasp import grasp_from_dict

    with pytest.raises(InputError) as info:
        grasp_from_dict(_octahedron_doc(1.0, value), "g.json")
    assert str(info.value) == f"g.json: {needle}"
    doc = _octahedron_doc(1.0, "auto")
    for c in doc["contacts"]:
        c["position"] = [0.0, 0.0, 0.0]
    with pytest.raises(InputError, match='g.json: torque_scale: "auto" needs a contact away'):
        grasp_from_dict(doc, "g.json")


def test_item8_millimetre_mesh_with_torque_scale_1_warns(tmp_path, part, capsys):
    pos, nor = _own_frame_contacts()
    for ts, warned in ((None, True), (1.0, True), ("auto", False), (50.0, False)):
        g = _write(tmp_path / "g.json", _grasp(pos, nor, com=CENTRE_MM, torque_scale=ts))
        code, out, err = run(["regions", g, "--object", part, "--samples", 1000, "--force",
                              "--out", tmp_path / "o"], capsys)
        assert code == 0, err
        assert ("looks like millimetres" in err) == warned, (ts, err)
    code, out, err = run(["regions", "builtin:mug-5-hard", "--object", "builtin:mug", "--samples",
                          1000, "--out", tmp_path / "m"], capsys)
    assert code == 0 and "millimetres" not in err


def test_item8_regions_in_mm_and_m_agree_with_auto(tmp_path, capsys):
    from exgrasp.mesh.builtin import builtin_object

    box = builtin_object("box")
    for name, s in (("m", 1.0), ("mm", 1000.0)):
        trimesh.Trimesh(box.vertices * s, box.faces, process=False).export(tmp_path / f"{name}.stl")
    fractions = {}
    for name, s in (("m", 1.0), ("mm", 1000.0)):
        pos = np.array([[0.05, 0.01, 0.0], [-0.05, -0.01, 0.005], [0.0, 0.04, 0.0],
                        [0.0, -0.04, 0.0], [0.0, 0.0, -0.03]]) * s
        nor = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, -1]]
        g = _write(tmp_path / f"{name}.json", _grasp(pos, nor, com=[0, 0, 0], torque_scale="auto"))
        code, out, err = run(["regions", g, "--object", tmp_path / f"{name}.stl", "--samples",
                              4000, "--out", tmp_path / f"o{name}"], capsys)
        assert code == 0, err
        fractions[name] = json.loads(out)["fractions"]
    # the same surface samples scaled by 1000: at most a boundary sample may differ by rounding
    assert_allclose(fractions["mm"], fractions["m"], rtol=0, atol=2 / 4000)
    assert min(fractions["m"]) > 0


# ------------------------------------------------------------------ the whole path


def test_first_hour_path(tmp_path, part, capsys):
    """Own mesh in mm, a rough example picked in the mesh's own coordinates, snap, regions,
    results mapped back to the file's coordinates, and an empty region's reason."""
    pos, nor = _own_frame_contacts()
    rng = np.random.default_rng(11)
    rough = {"format": "exgrasp.grasp/1", "torque_scale": "auto",
             "contact_model": {"type": "hard", "friction": 0.5},
             "contacts": [{"position": list(p + rng.normal(scale=0.8, size=3))} for p in pos]}
    r = _write(tmp_path / "rough.json", rough)
    g = tmp_path / "my_grasp.json"
    code, out, err = run(["snap", r, "--object", part, "--out", g], capsys)
    assert code == 0, err
    assert max(json.loads(out)["moved"]) < 5
    code, out, err = run(["regions", g, "--object", part, "--task", "gravity", "--samples", 4000,
                          "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    assert json.loads(out)["empty_regions"] == [] and "warning" not in err
    doc = json.loads((tmp_path / "o" / "regions.json").read_text())
    mesh = trimesh.load(part)
    t = np.array(doc["object"]["translation_from_mesh"])
    for c in doc["contacts"]:
        _, dist, _ = trimesh.proximity.closest_point(mesh, np.array(c["samples"])[:, :3] - t)
        assert dist.max() < 1e-7
    # the same example on a cylinder of the same size: some region cannot exist, and it says why
    cyl = trimesh.creation.cylinder(radius=35, height=40, sections=64)
    cyl.apply_translation(CENTRE_MM)
    cyl.export(tmp_path / "can.stl")
    code, out, err = run(["regions", g, "--object", tmp_path / "can.stl", "--task", "gravity",
                          "--samples", 4000, "--out", tmp_path / "c"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["empty_regions"]
    for n in summary["empty_regions"]:
        assert "facet" in summary["empty_reasons"][str(n)]

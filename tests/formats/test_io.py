"""Input validation, schemas, limits, atomic output, provenance, and degenerate geometry.

The fuzz corpus (``test_fuzz.py``) covers malformed files broadly; here are the
exact messages, round trips, the schema command, ``--force``, hull robustness
(Qhull failures, joggle, degenerate and badly scaled examples) and meshes
through the real command line.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exgrasp.core.hull as hull_module
import exgrasp.io as io
import exgrasp.mesh.load as mesh_load
from exgrasp.cli import main
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.hull import Hull
from exgrasp.core.quality import quality_lp
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.errors import DegenerateExampleError, ExgraspWarning, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example
from exgrasp.mesh.load import load_object


def run(args, capsys):  # noqa: ANN001
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def grasp_doc() -> dict:
    return io.grasp_to_dict(builtin_example("octahedron-8-hard"))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One small regions run from files (so that input hashes exist)."""
    d = tmp_path_factory.mktemp("run")
    (d / "example.json").write_text(json.dumps(grasp_doc()))
    (d / "task.json").write_text(json.dumps({"type": "gravity", "cone_deg": 15}))
    builtin_object("octahedron").to_trimesh().export(d / "octa.stl")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "regions", str(d / "example.json"), "--object", str(d / "octa.stl"),
              "--task", str(d / "task.json"), "--samples", "500", "--seed", "7", "--goal",
              "closure", "--epsilon", "1e-3", "--out", str(d / "out")])
    assert exc.value.code == 0
    return d


# --------------------------------------------------------------------------- messages


def test_message_names_file_path_and_value(tmp_path, capsys, monkeypatch):
    doc = grasp_doc()
    doc["contacts"][3]["normal"] = [0, 0, "a"]
    monkeypatch.chdir(tmp_path)
    Path("example.json").write_text(json.dumps(doc))
    code, _, err = run(["quality", "example.json"], capsys)
    assert code == 2
    assert err == ('exgrasp: error: example.json: contacts[3].normal: expected 3 finite numbers, '
                   'got [0, 0, "a"]\n')


def test_nested_paths_in_regions_files(small_run):
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    doc["example"]["contacts"][2]["position"] = [1, 2]
    with pytest.raises(InputError) as info:
        io.parse_regions(doc, "r.json")
    assert str(info.value) == "r.json: example.contacts[2].position: expected 3 finite numbers, got [1, 2]"


def test_missing_fields_and_odd_keys_are_named():
    doc = grasp_doc()
    del doc["contacts"][0]["position"]
    with pytest.raises(InputError, match=r"^g: contacts\[0\]\.position: expected 3 finite numbers, "
                                         r"got nothing \(the field is missing\)$"):
        io.grasp_from_dict(doc, "g")
    doc = grasp_doc()
    doc["contacts"][1]["a b\nc"] = 1
    with pytest.raises(InputError) as info:
        io.grasp_from_dict(doc, "g")
    assert str(info.value).startswith('g: contacts[1]["a b\\nc"]: unknown field')
    assert "\n" not in str(info.value)


def test_non_unit_normals_are_normalised_with_a_warning():
    doc = grasp_doc()
    doc["contacts"][0]["normal"] = [2.0, 0.0, 0.0]
    with pytest.warns(ExgraspWarning, match=r"g: contacts\[0\]\.normal: normal has length 2"):
        g = io.grasp_from_dict(doc, "g")
    assert_allclose(g.normals[0], [1.0, 0.0, 0.0], rtol=0, atol=0)
    doc["contacts"][0]["normal"] = [1e-170, 1e-170, 0.0]  # no underflow to a zero norm
    with pytest.warns(ExgraspWarning):
        g = io.grasp_from_dict(doc, "g")
    assert_allclose(g.normals[0], [2**-0.5, 2**-0.5, 0.0], rtol=1e-15)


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
    code, _, err = run(["quality", str(big)], capsys)
    assert code == 2
    assert err == (f"exgrasp: error: {big}: file is over {io.MAX_INPUT_BYTES} bytes, the limit "
                   "for JSON input (64 MiB)\n")


# --------------------------------------------------------------------------- round trips, schemas


@pytest.mark.parametrize("name", sorted(BUILTIN_EXAMPLES))
def test_grasps_round_trip_and_match_the_schema(name):
    g = builtin_example(name)
    doc = io.grasp_to_dict(g)
    back = io.grasp_from_dict(json.loads(io.dumps(doc)), name)
    assert_allclose(back.positions, g.positions, rtol=0, atol=0)
    assert_allclose(back.normals, g.normals, rtol=1e-15)
    assert back.models == g.models
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(doc, "grasp") == []


@pytest.mark.parametrize("spec", [
    {"type": "ball"}, {"type": "ball", "radius": 2},
    {"type": "ball", "radius": 2, "dim": 3},
    {"type": "gravity", "up": [0, 1, 1]},
    {"type": "rotation", "toward": [0, 1, 0], "steps": 2},
    {"type": "polytope", "wrenches": [[0, 0, 1, 0, 0, 0], [0, 0, 2, 0, 0.1, 0]]},
    {"type": "polytope", "wrenches": [[0, 1, 0], [1, 0, 0.2]], "format": "exgrasp.task/1"},
])
def test_tasks_round_trip_and_match_the_schema(spec):
    task = io.task_from_dict(spec, "t")
    again = io.task_from_dict(json.loads(io.dumps(task.to_dict())), "t2")
    assert again.kind == task.kind and again.dim == task.dim
    if task.kind == "polytope":
        assert_allclose(again.points, task.points, rtol=1e-15)
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(spec, "task") == []
    assert io.schema_errors(task.to_dict(), "task") == []


def test_written_regions_match_the_schema_and_load(small_run):
    path = small_run / "out" / "regions.json"
    doc = json.loads(path.read_text())
    parsed = io.parse_regions(doc, str(path))
    assert len(parsed["regions"]) == 8
    pytest.importorskip("jsonschema", reason="jsonschema (test extra) checks our own output")
    assert io.schema_errors(doc, "regions") == []


def test_schema_command(capsys, small_run):
    code, out, _ = run(["schema"], capsys)
    names = [line.split("\t")[0] for line in out.splitlines()]
    assert code == 0 and {"grasp", "task", "regions"} <= set(names)
    for name in ("grasp", "task", "regions"):
        code, out, _ = run(["schema", name], capsys)
        assert code == 0
        assert json.loads(out) == io.load_schema(name)
        assert json.loads(out)["$id"].endswith(f"/{name}.json")
    code, _, err = run(["schema", "pickle"], capsys)
    assert code == 2 and err.startswith("exgrasp: error: schema 'pickle': unknown; known: ")
    path = small_run / "out" / "regions.json"
    code, out, _ = run(["schema", "regions", "--check", str(path)], capsys)
    assert code == 0 and out == f"{path}: valid\n"
    code, _, err = run(["schema", "grasp", "--check", str(path)], capsys)
    assert code == 2 and 'format: expected "exgrasp.grasp/1"' in err


def test_schema_files_are_valid_json_schema():
    jsonschema = pytest.importorskip("jsonschema", reason="jsonschema checks the schemas")
    for name in io.schema_names():
        schema = io.load_schema(name)
        jsonschema.validators.validator_for(schema).check_schema(schema)


# --------------------------------------------------------------------------- provenance


def test_provenance_is_complete(small_run):
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    prov = doc["provenance"]
    for key in ("example", "task", "object"):
        path = small_run / {"example": "example.json", "task": "task.json", "object": "octa.stl"}[key]
        assert prov[key] == str(path)
        assert prov[f"{key}_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert len(prov[f"{key}_content_sha256"]) == 64
    assert prov["parameters"] == {"goal": "closure", "beta": 0.8, "epsilon": 1e-3,
                                  "method": "sample", "samples": 500, "seed": 7, "at": "area"}
    assert prov["tolerances"]["membership"] == pytest.approx(1e-12, rel=0)
    assert set(prov["versions"]) >= {"exgrasp", "python", "numpy", "scipy", "trimesh"}
    assert prov["exgrasp_version"] == prov["versions"]["exgrasp"]


def test_samples_are_written_unrounded(small_run):
    """The file holds exactly the certified contacts (rounding would move them)."""
    from exgrasp.regions.file import load_regions

    rf = load_regions(str(small_run / "out"))
    doc = json.loads((small_run / "out" / "regions.json").read_text())
    for region, c in zip(rf.regions, doc["contacts"], strict=True):
        rows = np.array(c["samples"])
        assert np.array_equal(region.positions, rows[:, :3])


# --------------------------------------------------------------------------- outputs


def test_write_atomic_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "a.json"
    io.write_atomic(target, "one")
    io.write_atomic(target, b"two")
    assert target.read_text() == "two"
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.json"]


def test_write_atomic_cleans_up_when_interrupted(tmp_path, monkeypatch):
    target = tmp_path / "a.json"
    target.write_text("old")

    def boom(fd):  # noqa: ANN001, ARG001
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(KeyboardInterrupt):
        io.write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_force_is_needed_to_overwrite(tmp_path, capsys, small_run):
    regions = small_run / "out"
    target = tmp_path / "grasps.jsonl"
    target.write_text("keep")
    code, _, err = run(["sample", str(regions), "--out", str(target)], capsys)
    assert code == 2 and err == f"exgrasp: error: --out {target}: already exists; pass --force to " \
                                "overwrite it\n"
    assert target.read_text() == "keep"
    code, _, _ = run(["sample", str(regions), "--out", str(target), "--count", "2", "--force"], capsys)
    assert code == 0 and len(target.read_text().splitlines()) == 2
    code, _, err = run(["sample", str(regions), "--out", str(tmp_path)], capsys)
    assert code == 2 and "is a directory" in err
    demo = tmp_path / "demo"
    demo.mkdir()
    (demo / "summary.json").write_text("{}")
    code, _, err = run(["demo", "--out", str(demo), "--count", "1"], capsys)
    assert code == 2 and "summary.json already exists; pass --force" in err
    (tmp_path / "file").write_text("")
    code, _, err = run(["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                        "--out", str(tmp_path / "file")], capsys)
    assert code == 2 and "exists and is not a directory" in err


@pytest.mark.parametrize(("args", "message"), [
    (["--seed", "-1"], "--seed"),
    (["--samples", "0"], "--samples"),
    (["--samples", "100000000"], "--samples"),
    (["--epsilon", "-0.1", "--goal", "closure"], "expected a finite number > 0, got -0.1"),
    (["--epsilon", "nan", "--goal", "closure"], "--epsilon"),
    (["--beta", "nan"], "--beta"),
    (["--beta", "inf"], "beta"),
])
def test_bad_arguments_exit_2(args, message, tmp_path, capsys):
    code, _, err = run(["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                        "--out", str(tmp_path / "o"), *args], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("task", [{"type": "polytope", "wrenches": [[0, 0, 1], [0, 1, 0]]},
                                  {"type": "ball", "dim": 3}])
def test_a_task_of_the_wrong_dimension_is_bad_input(task, tmp_path, capsys):
    path = tmp_path / "t.json"
    path.write_text(json.dumps(task))
    for args in (["quality", "builtin:octahedron-8-hard", "--task", str(path)],
                 ["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron",
                  "--task", str(path), "--out", str(tmp_path / "o")]):
        code, _, err = run(args, capsys)
        assert code == 2 and "wrench dimension 3 does not match the grasp's 6" in err


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf"])
def test_space_refuses_a_closure_margin_that_is_not_positive(value, tmp_path, capsys):
    code, _, err = run(["space", "builtin:octahedron-8-hard", "--goal", "closure", "--epsilon", value,
                        "--normal", "0,0,1", "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "'--epsilon': expected a finite number > 0" in err
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- degenerate examples

HARD = ContactModel("hard", 0.5, 6)
FRICTIONLESS = ContactModel("frictionless", 0.0, 1)


def test_single_frictionless_contact_names_the_missing_directions(tmp_path, capsys):
    """``regions`` needs a family, so it refuses (``quality`` evaluates it: issue 10)."""
    doc = {"format": "exgrasp.grasp/1", "contact_model": {"type": "frictionless"},
           "contacts": [{"position": [0.05, 0, 0], "normal": [1, 0, 0]}]}
    (tmp_path / "one.json").write_text(json.dumps(doc))
    code, _, err = run(["regions", str(tmp_path / "one.json"), "--object", "builtin:box",
                        "--out", str(tmp_path / "o")], capsys)
    assert code == 2
    assert err == ("exgrasp: error: the example's wrenches do not span R^6: missing direction(s) "
                   "[+1*fy]; [+1*fz]; [+1*tx]; [+1*ty]; [+1*tz] (add contacts or friction that can "
                   "push or twist that way)\n")


def test_coplanar_frictionless_contacts_cannot_twist_out_of_plane():
    """Contacts in the plane z = 0 pushing within it (not through the centre): no fz, tx, ty."""
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    radial = np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)
    nor = np.stack([np.cos(angles + 0.3), np.sin(angles + 0.3), 0 * angles], axis=1)
    g = Grasp(0.05 * radial, nor, (FRICTIONLESS,))
    with pytest.raises(DegenerateExampleError) as info:
        Hull.of(g.extremes()[0])
    message = str(info.value)
    assert "missing direction(s)" in message
    for name in ("fz", "tx", "ty"):
        assert f"1*{name}" in message
    assert "fx" not in message and "tz" not in message and "torque_scale" not in message


def test_coplanar_hard_contacts_are_fine():
    """Four hard contacts in one plane: friction gives every direction; the family is right."""
    pos = np.array([[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0], [0, -0.05, 0]])
    g = Grasp(pos, pos / 0.05, (ContactModel("hard", 0.8, 6),))
    fam = Family.build(g, gravity_task(), "quality", 0.5)
    assert_allclose(fam.example_quality, quality_lp(fam.hull.points, fam.task.points), rtol=1e-7)


def test_duplicate_contacts_change_nothing():
    g = builtin_example("octahedron-8-hard")
    twice = Grasp(np.vstack([g.positions, g.positions]), np.vstack([g.normals, g.normals]), (HARD,))
    a = Family.build(g, gravity_task(), "quality", 0.8)
    b = Family.build(twice, gravity_task(), "quality", 0.8)
    assert_allclose(b.example_quality, a.example_quality, rtol=1e-9)
    assert b.hull.n_facets == a.hull.n_facets
    pos = g.positions + 1e-3 * np.random.default_rng(0).normal(size=g.positions.shape)
    for n in range(8):  # the two copies of a contact have the same region
        assert np.array_equal(b.contains(n, pos, g.normals), b.contains(n + 8, pos, g.normals))


def test_identical_normals_are_refused_with_a_reason():
    """Every finger pushing down (normals +z): no force-closure, and gravity (pushing up) is
    impossible: refused by eq. 28, naming the facets."""
    g = builtin_example("octahedron-8-hard")
    same = Grasp(g.positions, np.tile([0.0, 0.0, 1.0], (8, 1)), (HARD,))
    with pytest.raises(DegenerateExampleError, match=r"cannot perform the task \(eq\. 28\)"):
        Family.build(same, gravity_task(), "quality", 0.8)


def test_symmetric_grasp_merges_non_simplicial_facets():
    """The mirror-symmetric octahedron grasp: Qhull triangulates its facets; each merged facet
    is one plane, so no two facets share a normal."""
    fam = Family.build(builtin_example("octahedron-8-frictionless"), ball_task(), "quality", 0.5)
    n = fam.hull.normals
    gram = n @ n.T - np.eye(len(n))
    assert gram.max() < 1 - 1e-6
    assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    support = (fam.hull.points @ n.T).max(axis=0)
    assert_allclose(support, fam.hull.offsets, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("factor", [1e-6, 1e-3, 1e3, 1e6])
def test_units_with_torque_scale_give_the_same_family(factor):
    g = builtin_example("mug-5-hard")
    scaled = Grasp(g.positions * factor, g.normals, g.models, g.center_of_mass * factor,
                   g.torque_scale * factor)
    a = Family.build(g, gravity_task(), "quality", 0.8)
    b = Family.build(scaled, gravity_task(), "quality", 0.8)
    assert_allclose(b.example_quality, a.example_quality, rtol=1e-9)


def test_mm_without_torque_scale_is_still_right():
    """Lengths in mm, torque_scale 1: torques dominate, the family differs, the guarantee holds."""
    g = builtin_example("octahedron-8-hard")
    mm = Grasp(g.positions * 1000, g.normals, g.models, g.center_of_mass * 1000, 1.0)
    fam = Family.build(mm, gravity_task(), "quality", 0.8)
    assert_allclose(fam.example_quality, quality_lp(fam.hull.points, fam.task.points), rtol=1e-7)


def test_badly_scaled_torques_get_a_hint():
    g = builtin_example("octahedron-8-hard")
    tiny = Grasp(g.positions * 1e-11, g.normals, g.models, g.center_of_mass, 1.0)
    with pytest.raises(DegenerateExampleError, match="torques are .* times the forces: set "
                                                     "torque_scale"):
        Hull.of(tiny.extremes()[0])


def test_non_finite_and_too_many_wrenches_are_refused():
    w = builtin_example("octahedron-8-hard").extremes()[0].copy()
    w[3, 4] = np.inf
    with pytest.raises(DegenerateExampleError, match="not finite"):
        Hull.of(w)
    with pytest.raises(DegenerateExampleError, match="limited to 1000"):
        Hull.of(np.random.default_rng(0).normal(size=(1001, 6)))


# --------------------------------------------------------------------------- Qhull failures


class _FailingHull:
    """Stands in for scipy's ConvexHull: fails when asked without joggle (or always)."""

    def __init__(self, always: bool = False, perturb: float = 0.0) -> None:
        self.always = always
        self.perturb = perturb
        self.calls: list[str] = []

    def __call__(self, points, qhull_options=""):  # noqa: ANN001
        from scipy.spatial import ConvexHull, QhullError

        self.calls.append(qhull_options)
        if self.always or "QJ" not in qhull_options:
            raise QhullError("QH6154 Qhull precision error: initial simplex is flat")
        rng = np.random.default_rng(0)
        return ConvexHull(points + self.perturb * rng.normal(size=points.shape),
                          qhull_options=qhull_options)


def test_qhull_failure_is_retried_with_joggle_and_certified(monkeypatch):
    w = builtin_example("octahedron-8-frictionless").extremes()[0]
    exact = Hull.of(w)
    fake = _FailingHull()
    monkeypatch.setattr(hull_module, "ConvexHull", fake)
    with pytest.warns(ExgraspWarning, match=r"used Qhull with joggle \(QJ\).*certified"):
        joggled = Hull.of(w)
    assert fake.calls == ["Q0", "Qx", "QJ"]  # the fast attempt, the exact one, joggle
    # the same facets, up to the joggle's size (it only triangulates symmetric facets differently)
    a = np.column_stack([exact.normals, exact.offsets])
    b = np.column_stack([joggled.normals, joggled.offsets])
    assert len(a) == len(b)
    distance = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    assert distance.min(axis=1).max() < 1e-8 and distance.min(axis=0).max() < 1e-8


def test_uncertifiable_joggle_is_refused(monkeypatch):
    """A hull of points moved by 1e-6 does not pass through the exact wrenches: refused."""
    w = builtin_example("octahedron-8-hard").extremes()[0]
    monkeypatch.setattr(hull_module, "ConvexHull", _FailingHull(perturb=1e-6))
    with pytest.raises(DegenerateExampleError) as info:
        Hull.of(w)
    message = str(info.value)
    assert "exact Qhull: Qhull failed: QH6154" in message
    assert "with joggle (QJ): a facet vertex lies" in message
    assert "the guarantee would not hold" in message


def test_qhull_failing_twice_is_refused(monkeypatch, capsys):
    monkeypatch.setattr(hull_module, "ConvexHull", _FailingHull(always=True))
    code, _, err = run(["quality", "builtin:octahedron-8-hard"], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "no certified 6-D hull" in err and "QH6154" in err


# --------------------------------------------------------------------------- meshes


def _binary_stl_header(path: Path, triangles: int) -> None:
    with open(path, "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", triangles))
        fh.truncate(84 + 50 * triangles)  # sparse: nothing of it is read


def test_huge_meshes_are_refused_from_the_header(tmp_path):
    stl = tmp_path / "big.stl"
    _binary_stl_header(stl, 3_000_000)
    with pytest.raises(InputError) as info:
        load_object(str(stl))
    assert str(info.value).startswith(f"{stl}: mesh has 3000000 triangles, over the limit of "
                                      f"{mesh_load.MAX_FACES}")
    ply = tmp_path / "big.ply"
    ply.write_text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 2500000\n"
                   "property list uchar int vertex_indices\nend_header\n")
    with pytest.raises(InputError, match="2500000 triangles, over the limit"):
        load_object(str(ply))
    off = tmp_path / "big.off"
    off.write_text("OFF\n3 2100000 0\n0 0 0\n")
    with pytest.raises(InputError, match="2100000 triangles, over the limit"):
        load_object(str(off))


def test_face_limit_after_parsing(tmp_path, monkeypatch):
    path = tmp_path / "sphere.obj"
    builtin_object("sphere").to_trimesh().export(path)
    monkeypatch.setattr(mesh_load, "MAX_FACES", 1000)
    with pytest.raises(InputError, match="1280 triangles, over the limit of 1000"):
        load_object(str(path))


def _mesh_case(tmp_path: Path, case: str) -> Path:
    box = builtin_object("box").to_trimesh()
    if case == "inverted":
        box.faces = box.faces[:, ::-1]
        path = tmp_path / "inverted.ply"
        box.export(path)
    elif case == "open":
        box.faces = box.faces[2:]
        path = tmp_path / "open.stl"
        box.export(path)
    elif case == "two-bodies":
        import trimesh

        other = builtin_object("box").translated([0.3, 0, 0]).to_trimesh()
        path = tmp_path / "two.obj"
        trimesh.util.concatenate([box, other]).export(path)
    elif case == "textured":
        path = tmp_path / "textured.obj"
        lines = ["mtllib missing.mtl", "usemtl wood"]
        lines += [f"v {x} {y} {z}" for x, y, z in box.vertices]
        lines += ["vt 0 0", "vt 1 0", "vt 0 1"]
        lines += [f"f {a + 1}/1 {b + 1}/2 {c + 1}/3" for a, b, c in box.faces]
        path.write_text("\n".join(lines) + "\n")
    else:
        raise AssertionError(case)
    return path


@pytest.mark.parametrize(("case", "warning"), [
    ("inverted", "re-wound them outward"),
    ("open", "not watertight; using the area-weighted surface centroid"),
    ("two-bodies", "2 separate bodies; keeping all of them"),
    ("textured", None),
])
def test_repairable_meshes_through_the_cli(case, warning, tmp_path, capsys):
    path = _mesh_case(tmp_path, case)
    code, out, err = run(["regions", "builtin:octahedron-8-hard", "--object", str(path),
                          "--samples", "300", "--out", str(tmp_path / "out")], capsys)
    assert code == 0, err
    assert json.loads(out)["out"] == str(tmp_path / "out" / "regions.json")
    warned = [line for line in err.splitlines() if line.startswith("exgrasp: warning: ")]
    if warning is None:  # nothing repaired (the family's regions may be empty on a box)
        assert all("is empty on" in line for line in warned), err
    else:
        assert any(warning in line and str(path) in line for line in warned), err
    assert "Traceback" not in err


@pytest.mark.parametrize(("content", "name", "message"), [
    (None, "missing.stl", "no such mesh file"),
    ("v 0 0 0\n", "mesh.xyz123", "unknown file type"),
    ("", "empty.obj", "the file is empty"),
    ("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "nan.obj", "not finite"),
    ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "line.obj", "all 1 triangles have zero area"),
    ("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "cut.stl", "mesh is empty"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n", "short.off", "cannot read mesh"),
])
def test_bad_meshes_exit_2_through_the_cli(content, name, message, tmp_path, capsys):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    code, out, err = run(["regions", "builtin:octahedron-8-hard", "--object", str(path),
                          "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"exgrasp: error: {path}: ") and err.count("\n") == 1
    assert message in err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_million_face_mesh_loads_within_the_bound(tmp_path):
    """1,310,720 triangles (icosphere, 8 subdivisions) load; make test-long only (10-20 s)."""
    import resource

    import trimesh

    path = tmp_path / "big.ply"
    trimesh.creation.icosphere(subdivisions=8, radius=0.05).export(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_object(str(path))
    assert len(mesh.faces) == 1_310_720 and mesh.watertight
    assert_allclose(mesh.center_of_mass, 0.0, atol=1e-9)
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert peak_kib * 1024 < 1100 * mesh_load.MAX_FACES + 2**30  # the documented 1.1 kB a triangle

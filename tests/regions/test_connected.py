"""Connected regions (``--connected``, issue 14): growth equals the component of the global answer.

The independent side of every comparison: the global answer (every candidate
decided, ``connected=False``), its components by ``scipy.sparse.csgraph.
connected_components`` on the member subgraph, the seed by brute-force
distances, the landing point by ``trimesh.proximity.closest_point``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from exgrasp.cli import main
from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.grasp import Grasp
from exgrasp.core.task import ball_task
from exgrasp.errors import DegenerateExampleError, InputError
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.closest import closest_points
from exgrasp.mesh.examples import builtin_example
from exgrasp.mesh.objects import ObjectMesh, sample_surface
from exgrasp.regions import compute_regions
from exgrasp.regions.base import place_object
from exgrasp.regions.connected import (
    EMPTY,
    SEED_OUTSIDE,
    by_distance,
    distances,
    land,
    nearest,
    nearest_each,
    polygon_distance,
)
from exgrasp.regions.sample import sample_regions
from exgrasp.tol import TOL

HARD = ContactModel("hard", 1.0, 6)


def blob(seed: int, radius: float = 0.05) -> ObjectMesh:
    """A random star-shaped (generally non-convex) watertight mesh: a bumpy icosphere."""
    rng = np.random.default_rng(seed)
    m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    d = np.asarray(m.vertices)
    bumps = np.zeros(len(d))
    for _ in range(4):
        axis = rng.normal(size=3)
        bumps += rng.uniform(0.05, 0.25) * np.cos(rng.uniform(2, 5) * d @ (axis / np.linalg.norm(axis))
                                                  + rng.uniform(0, 2 * np.pi))
    v = d * (radius * (1.0 + bumps))[:, None]
    tm = trimesh.Trimesh(v, np.asarray(m.faces), process=False)
    return ObjectMesh(v, np.asarray(m.faces, dtype=np.int64), f"blob({seed})",
                      np.asarray(tm.center_mass), True)


def example_on(obj: ObjectMesh, seed: int, n: int = 6) -> Grasp:
    pos, nor, _ = sample_surface(obj, n, seed=seed)
    return Grasp(pos, nor, (HARD,), obj.center_of_mass, 1.0)


def family(grasp: Grasp, beta: float) -> Family:
    try:
        return Family.build(grasp, ball_task(), "quality", beta)
    except DegenerateExampleError:
        assume(False)
        raise


def graph(obj: ObjectMesh, at: str, positions: np.ndarray, normals: np.ndarray,
          radius: float | None) -> sp.csr_matrix:
    """The neighbour graph, built here from its definition."""
    if at == "vertices":
        e = np.concatenate([obj.faces[:, [0, 1]], obj.faces[:, [1, 2]], obj.faces[:, [2, 0]]])
    else:
        e = np.array(sorted(cKDTree(positions).query_pairs(radius)), dtype=np.int64).reshape(-1, 2)
        e = e[np.einsum("ij,ij->i", normals[e[:, 0]], normals[e[:, 1]]) > 0]
    s = len(positions)
    return sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(s, s)).tocsr()


def expected_connected(glob: np.ndarray, adjacency: sp.csr_matrix, positions: np.ndarray,
                       landing_points: np.ndarray, on_object: np.ndarray):
    """The documented rule applied to the global answer, independently."""
    out = np.zeros_like(glob)
    reasons = []
    for n in range(glob.shape[0]):
        d = np.linalg.norm(positions - landing_points[n], axis=1)
        if on_object[n]:
            seed = int(np.argmin(d))
        else:
            if not glob[n].any():
                reasons.append(EMPTY)
                continue
            seed = int(np.flatnonzero(glob[n])[np.argmin(d[glob[n]])])
        if not glob[n, seed]:
            reasons.append(SEED_OUTSIDE)
            continue
        m = np.flatnonzero(glob[n])
        _, label = connected_components(adjacency[m][:, m], directed=False)
        out[n, m[label == label[np.searchsorted(m, seed)]]] = True
        reasons.append(None)
    return out, reasons


def check_rule(fam: Family, obj: ObjectMesh, at: str, samples: int):
    placed = place_object(obj, fam)
    glob = sample_regions(fam, placed, samples, 3, at=at)
    grown = sample_regions(fam, placed, samples, 3, at=at, connected=True)
    con = grown["params"]["connected"]
    radius = grown["params"].get("radius")
    if at == "area":
        assert_allclose(radius, 2.0 * np.sqrt(placed.area / samples), rtol=1e-12)
    adjacency = graph(placed, at, glob["positions"], glob["normals"], radius)
    tm = trimesh.Trimesh(placed.vertices, placed.faces, process=False)
    lp, ld, _ = trimesh.proximity.closest_point(tm, fam.example.positions)
    diag = float(np.linalg.norm(placed.bounds[1] - placed.bounds[0]))
    assert_allclose(con["landing_distance"], ld, atol=1e-9 * diag)
    on = np.asarray(ld) <= TOL.landing_on * diag
    assert con["on_object"] == on.tolist()
    want, reasons = expected_connected(glob["members"], adjacency, glob["positions"], lp, on)
    msg = f"reasons {reasons}, sizes {want.sum(axis=1)}, global {glob['members'].sum(axis=1)}"
    np.testing.assert_array_equal(grown["members"], want, err_msg=msg)
    assert con["empty_reasons"] == reasons
    # growth decided no more than every candidate, and only what it needed
    assert grown["stats"].candidates <= glob["stats"].candidates
    # the global path with the component taken afterwards gives the same
    flat = sample_regions(fam, placed, samples, 3, at=at, connected=True, grow=False)
    np.testing.assert_array_equal(flat["members"], want)
    return grown, glob


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), beta=st.sampled_from([0.3, 0.6, 0.9]),
       at=st.sampled_from(["vertices", "area"]))
def test_growth_equals_component_of_global_answer(seed, beta, at):
    obj = blob(seed)
    fam = family(example_on(obj, seed + 1), beta)
    check_rule(fam, obj, at, 3000)


def test_growth_over_large_regions_on_a_sphere():
    """icrcpp's setting (8 contacts spread over a sphere, regions of hundreds of vertices):
    the growth runs many batches and still equals the global answer's components."""
    i = np.arange(8) + 0.5
    phi, th = np.arccos(1 - 2 * i / 8), np.pi * (1 + 5**0.5) * i
    d = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)
    fam = Family.build(Grasp(0.05 * d, d, (ContactModel("hard", 0.5, 6),)), ball_task(),
                       "quality", 0.5)
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    obj = ObjectMesh(np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64), "icosphere(3)",
                     np.zeros(3), True)
    for at, samples in (("vertices", 1), ("area", 4000)):
        grown, glob = check_rule(fam, obj, at, samples)
        assert grown["members"].sum(axis=1).min() > 20
        assert grown["stats"].candidates < glob["stats"].candidates


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), beta=st.sampled_from([0.3, 0.6]))
def test_cross_object_takes_the_component_nearest_to_the_landing_point(seed, beta):
    fam = family(example_on(blob(seed), seed + 1), beta)
    other = blob(seed + 7, radius=0.045)  # a different object: contacts land off its surface
    grown, glob = check_rule(fam, other, "vertices", 1)
    assert not all(grown["params"]["connected"]["on_object"])


def test_seed_outside_w_n_is_an_empty_region_with_its_reason():
    # 40 area samples on the octahedron: the sample nearest an example contact is
    # mostly outside the (small, beta = 0.9) region around it
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, ball_task(), "quality", 0.9)
    obj = place_object(builtin_object("octahedron"), fam)
    r = sample_regions(fam, obj, 40, 0, connected=True)
    con = r["params"]["connected"]
    glob = sample_regions(fam, obj, 40, 0)["members"]
    assert SEED_OUTSIDE in con["empty_reasons"]
    for n, why in enumerate(con["empty_reasons"]):
        seed = con["seeds"][n]
        assert (why == SEED_OUTSIDE) == (not glob[n, seed])
        assert r["members"][n].any() == (why is None)


def test_a_contact_far_from_the_surface_is_an_input_error_naming_it():
    g = builtin_example("octahedron-8-hard")
    far = g.positions.copy()
    far[3] *= 3.0  # contact 3 moves 0.2 m out; the octahedron's diagonal is 0.28 m
    fam = Family.build(Grasp(far, g.normals, g.models, g.center_of_mass, g.torque_scale),
                       ball_task(), "quality", 0.5)
    with pytest.raises(InputError, match=r"example contact 3 lands 0\.1\d* m from"):
        compute_regions(fam, builtin_object("octahedron"), at="vertices", connected=True)


def test_closest_points_match_trimesh():
    obj = blob(5)
    rng = np.random.default_rng(0)
    q = rng.normal(size=(50, 3)) * 0.08
    p, d, f = closest_points(obj.vertices, obj.faces, q)
    tp, td, _ = trimesh.proximity.closest_point(
        trimesh.Trimesh(obj.vertices, obj.faces, process=False), q)
    assert_allclose(d, td, atol=1e-12)
    assert_allclose(p, tp, atol=1e-9)
    assert_allclose(np.linalg.norm(p - q, axis=1), d, atol=1e-15)


def test_landing_of_contacts_on_the_object():
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, ball_task(), "quality", 0.5)
    obj = place_object(builtin_object("octahedron"), fam)
    lnd = land(g.positions, obj)
    assert lnd.on_object.all()
    assert_allclose(lnd.points, g.positions, atol=1e-12)


def test_polygon_distance_of_known_points():
    square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    pts = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 2.0], [2.0, 0.5, 0.0], [2.0, 2.0, 0.0]])
    assert_allclose(polygon_distance(pts, square), [0.0, 2.0, 1.0, np.sqrt(2)], atol=1e-15)


def test_project_keeps_the_touching_patches_that_hold_the_example_contact():
    g = builtin_example("octahedron-8-hard")
    fam = Family.build(g, ball_task(), "quality", 0.5)
    obj = builtin_object("octahedron")
    full = compute_regions(fam, obj, method="project", samples=200)
    part = compute_regions(fam, obj, method="project", samples=200, connected=True)
    diag = float(np.linalg.norm(obj.bounds[1] - obj.bounds[0]))
    tol = TOL.touch * diag
    for n in range(fam.n_contacts):
        keep = [np.asarray(p["polygon"]) for p in part.extra["patches"][n]]
        every = [np.asarray(p["polygon"]) for p in full.extra["patches"][n]]
        assert len(keep) <= len(every)
        # each kept patch is a patch of the full answer
        for k in keep:
            assert any(k.shape == e.shape and np.allclose(k, e, atol=0) for e in every)
        # the landing point (the example's contact) is in a kept patch
        assert min(float(polygon_distance(g.positions[n], k)[0]) for k in keep) <= tol
        # closed under touching: no dropped patch touches a kept one
        dropped = [e for e in every if not any(e.shape == k.shape and np.allclose(e, k, atol=0)
                                                for k in keep)]
        for e in dropped:
            for k in keep:
                assert min(polygon_distance(e, k).min(), polygon_distance(k, e).min()) > tol
        # every drawn point is on a kept patch
        pos, _ = part.points(n)
        assert all(min(float(polygon_distance(x, k)[0]) for k in keep) <= tol for x in pos[:50])


def _main(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_cli_connected_mug_area(tmp_path, capsys):
    out = tmp_path / "r"
    code, _, err = _main(["-q", "regions", "builtin:mug-5-hard", "--object", "builtin:mug",
                          "--task", "gravity", "--samples", "3000", "--connected", "--out",
                          str(out)], capsys)
    assert code == 0, err
    doc = json.loads((out / "regions.json").read_text())
    con = doc["params"]["connected"]
    assert con["rule"].startswith("radius graph")
    assert con["on_object"] == [True] * 5
    assert con["empty_reasons"] == [None] * 5
    assert_allclose(doc["params"]["radius"], 2 * np.sqrt(doc["object"]["area"] / 3000),
                    rtol=1e-12)


def test_cli_connected_vertices_of_the_octahedron_are_outside(tmp_path, capsys):
    # the octahedron's only vertices are its 6 corners, all outside every W_n:
    # each region is empty for that reason, not an error
    out = tmp_path / "r"
    code, _, err = _main(["-q", "regions", "builtin:octahedron-8-hard", "--object",
                          "builtin:octahedron", "--at", "vertices", "--connected", "--out",
                          str(out)], capsys)
    assert code == 0, err
    doc = json.loads((out / "regions.json").read_text())
    assert doc["params"]["connected"]["empty_reasons"] == [SEED_OUTSIDE] * 8
    assert doc["empty_regions"] == list(range(8))


def test_cli_connected_far_contact_exits_2(tmp_path, capsys):
    from exgrasp.formats.grasp import grasp_to_dict

    doc = grasp_to_dict(builtin_example("octahedron-8-hard"))
    doc["contacts"][3]["position"] = [3.0 * x for x in doc["contacts"][3]["position"]]
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc))
    code, _, err = _main(["-q", "regions", str(path), "--object", "builtin:octahedron",
                          "--connected", "--samples", "500", "--out", str(tmp_path / "r")],
                         capsys)
    assert code == 2
    assert "example contact 3 lands 0.115758 m from the object's surface" in err


def test_grown_regions_and_their_rims_agree_with_the_lp():
    """The growth's members are in W_n by one LP per candidate (``Family.margin``), and the
    rim it stopped at (non-members next to the region) is outside."""
    obj = blob(11)
    fam = Family.build(example_on(obj, 13, n=5), ball_task(), "quality", 0.5)  # force closure
    placed = place_object(obj, fam)
    r = sample_regions(fam, placed, 1, 0, at="vertices", connected=True)
    adjacency = graph(placed, "vertices", placed.vertices, placed.vertex_normals, None)
    band = 1e-9 * fam.hull.scale
    checked = {True: 0, False: 0}
    for n in range(fam.n_contacts):
        comp = r["members"][n]
        if not comp.any():
            continue
        rim = np.flatnonzero((adjacency @ comp.astype(np.int64) > 0) & ~comp)
        inside = np.flatnonzero(comp)
        for rows, want in ((inside, True), (rim, False)):
            y = fam.candidate_wrenches(n, placed.vertices[rows], placed.vertex_normals[rows])
            margin = fam.margin(n, y)
            clear = np.abs(margin) > band
            assert np.array_equal(margin[clear] >= 0, np.full(clear.sum(), want))
            checked[want] += int(clear.sum())
    assert checked[True] and checked[False]  # members and rims were both compared


@pytest.mark.parametrize("seed", range(3))
def test_distances_and_nearest_are_numpys_norm_bit_for_bit(seed):
    """Against ``np.linalg.norm(positions - point, axis=1)``, argmin and a stable argsort,
    with repeated positions so that ties must go to the lowest index."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(500, 3)) * 0.05
    pos[250:] = pos[rng.integers(0, 250, size=250)]  # every distance twice, at least
    points = np.vstack([rng.normal(size=(6, 3)) * 0.05, pos[[3, 260]]])
    want = np.array([np.linalg.norm(pos - p, axis=1) for p in points])
    got = distances(pos, points)
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    assert np.array_equal(nearest_each(pos, points), np.argmin(want, axis=1))
    for k, p in enumerate(points):
        assert nearest(pos, p) == int(np.argmin(want[k]))
        assert np.array_equal(by_distance(pos, p), np.argsort(want[k], kind="stable"))
    # 2-D positions (the planar twin's) take the same path
    flat = pos[:, :2]
    assert np.array_equal(distances(flat, points[:, :2])[0], np.linalg.norm(flat - points[0, :2],
                                                                            axis=1))

"""The compiled cell certificates (numba) against the numpy path and the LP on points of the cells."""

import numpy as np
import pytest

from exgrasp.core.contact import ContactModel
from exgrasp.core.family import Family
from exgrasp.core.membership.cells_kernel import certify_cells, rejected_whole
from exgrasp.core.membership.decide import decide_cells
from exgrasp.core.membership.kernel import HAVE_NUMBA, use_kernel
from exgrasp.core.task import ball_task, gravity_task
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.examples import builtin_example
from exgrasp.regions import place_object

from ...helpers import random_example

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the 'fast' extra); "
                                "the numpy decide_cells is the one in use and is tested elsewhere")

MARGIN = 1e-12  # the certificates' extra margin (decide_cells' `margin`)
LP_TOL = 1e-9  # HiGHS margins of points of an accepted cell must be >= -LP_TOL
LP_CELLS = 12  # cells per contact and status checked by LP (one LP per point and group: slow)


def _cells(fam, obj_name, n, count, scale, seed):
    """Random small triangles on the face nearest to contact n's normal, with their wrenches."""
    o = place_object(builtin_object(obj_name), fam)
    ex = fam.example
    face = int(np.argmax(o.face_normals @ ex.normals[n]))
    tri = o.vertices[o.faces[face]]
    rng = np.random.default_rng(seed)
    centre = rng.dirichlet(np.ones(3), size=count) @ tri
    corners = centre[:, None, :] + rng.normal(scale=scale, size=(count, 3, 3))
    normal = o.face_normals[face]
    corners -= ((corners - tri[0]) @ normal)[..., None] * normal  # back onto the plane
    y = fam.candidate_wrenches(n, corners.reshape(-1, 3), np.repeat(normal[None], 3 * count, axis=0))
    return corners, normal, y.reshape(count, 3, *y.shape[1:])


CASES = [
    ("fig9", 0.004), ("fig9", 0.012), ("footnote3", 0.008), ("random-box", 0.01),
]


def _family(case):
    if case == "fig9":
        return Family.build(builtin_example("octahedron-8-hard"), ball_task(), "quality", 0.4), \
            "octahedron"
    if case == "footnote3":
        return Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality",
                            0.8), "octahedron"
    rng = np.random.default_rng(11)
    g = random_example(rng, "box", 5, ContactModel("hard", 0.7, 6), force_closure=True)
    return Family.build(g, gravity_task(), "quality", 0.5), "box"


@pytest.mark.parametrize("case,scale", CASES)
def test_compiled_cells_agree_with_numpy_and_the_lp(case, scale):
    fam, obj_name = _family(case)
    rng = np.random.default_rng(5)
    for n in (0, fam.n_contacts - 1):
        corners, normal, y = _cells(fam, obj_name, n, 60, scale, seed=n)
        u, groups = fam.constraints(n)
        args = (y, fam.hull.normals[u], fam.acceptance[u], groups, 0.0, MARGIN)
        with use_kernel(True):
            fast = decide_cells(*args)
        with use_kernel(False):
            slow = decide_cells(*args)
        # the numpy path's decisions are kept; the compiled one may decide more (another alpha)
        decided = slow != 0
        assert np.array_equal(fast[decided], slow[decided])
        # every compiled accept and reject, checked on points of the cell by one LP each
        w = rng.dirichlet(np.ones(3), size=(len(y), 3))
        pts = np.einsum("ckj,cjd->ckd", w, corners)
        for status, want in ((1, True), (-1, False)):
            pick = np.flatnonzero(fast == status)[:LP_CELLS]
            if not len(pick):
                continue
            p = np.concatenate([corners[pick], pts[pick]], axis=1).reshape(-1, 3)
            yy = fam.candidate_wrenches(n, p, np.repeat(normal[None], len(p), axis=0))
            m = fam.margin(n, yy)
            if want:
                assert m.min() >= -LP_TOL
            else:
                assert m.max() < LP_TOL


def _lp_checks(fam, n, corners, normal, cells, rng):
    """LP margins at the corners and 3 random points of each cell."""
    w = rng.dirichlet(np.ones(3), size=(len(cells), 3))
    p = np.concatenate([corners[cells], np.einsum("ckj,cjd->ckd", w, corners[cells])], axis=1)
    p = p.reshape(-1, 3)
    return fam.margin(n, fam.candidate_wrenches(n, p, np.repeat(normal[None], len(p), axis=0)))


def test_interpolated_certificate_accepts_cells_no_vertex_does():
    """Fig. 9's cells along the hull's leaking edges: accepted only by the interpolated alphas."""
    fam, obj_name = _family("fig9")
    rng = np.random.default_rng(8)
    seen = 0
    for n in range(fam.n_contacts):
        corners, normal, y = _cells(fam, obj_name, n, 150, 0.012, seed=n)
        u, groups = fam.constraints(n)
        with use_kernel(True):
            fast = decide_cells(y, fam.hull.normals[u], fam.acceptance[u], groups, 0.0, MARGIN)
        pr = np.einsum("ckld,hd->chlk", y, fam.hull.normals[u]) - fam.acceptance[u][None, :, None, None]
        vertex_ok = np.ones(len(y), dtype=bool)
        for gr in groups:
            vertex_ok &= (pr[:, gr].min(axis=(1, 3)) >= MARGIN).any(axis=1)
        interp = np.flatnonzero((fast == 1) & ~vertex_ok)[:LP_CELLS]
        if len(interp):
            assert _lp_checks(fam, n, corners, normal, interp, rng).min() >= -LP_TOL
        seen += len(interp)
    assert seen > 0


def test_certify_cells_status_and_need():
    fam, obj_name = _family("fig9")
    n = 0
    _, _, y = _cells(fam, obj_name, n, 200, 0.012, seed=3)
    u, groups = fam.constraints(n)
    order = np.concatenate(groups)
    starts = np.cumsum([0] + [len(g) for g in groups[:-1]])
    ends = starts + np.array([len(g) for g in groups])
    hint = np.zeros(len(groups), dtype=np.int64)
    status, need = certify_cells(y, fam.hull.normals[u][order], fam.acceptance[u][order], starts,
                                 ends, -MARGIN, MARGIN, hint)
    assert set(np.unique(status).tolist()) <= {-1, 0, 1}
    assert (status == 1).any() and (status == -1).any()
    assert not need[status == 1].any()
    assert need[status == 0].any(axis=1).all()
    assert np.all((hint >= 0) & (hint < y.shape[2]))


def test_rejected_whole_matches_a_numpy_reference():
    fam, obj_name = _family("footnote3")
    seen = set()
    for n in range(fam.n_contacts):
        _, _, y = _cells(fam, obj_name, n, 80, 0.02, seed=10 + n)
        k = y.shape[1]
        u, _ = fam.constraints(n)
        flat = y.reshape(-1, *y.shape[2:])
        starts = np.arange(0, len(flat), k)
        got = rejected_whole(flat, starts, fam.hull.normals[u], fam.acceptance[u], -MARGIN)
        best = (np.einsum("pld,hd->phl", flat, fam.hull.normals[u]).max(axis=2)
                - fam.acceptance[u]).reshape(len(y), k, -1).max(axis=1)
        ref = (best < -MARGIN).any(axis=1)
        assert np.array_equal(got, ref)
        seen.update(ref.tolist())
    assert seen == {True, False}  # both answers occur
    assert rejected_whole(np.zeros((0, 6, 6)), np.zeros(0, dtype=np.int64), np.eye(6),
                          np.zeros(6), -MARGIN).shape == (0,)

"""space.png (:mod:`exgrasp.pictures.space_plot`): the certified pieces as outward-wound triangles."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from exgrasp.errors import InputError
from exgrasp.formats.grasp import grasp_to_dict
from exgrasp.mesh.examples import builtin_example
from exgrasp.pictures.palette import palette
from exgrasp.pictures.space_plot import fmt_volume, render_space, space_mesh

UNIT = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
MIRRORED = [[0, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1]]  # negatively oriented


def test_pieces_become_closed_outward_tetrahedra_in_their_contact_s_colour() -> None:
    data = {"contacts": [{"pieces": [UNIT, MIRRORED], "certified_volume": 1 / 3}, {"pieces": []},
                         {"pieces": [UNIT]}]}
    v, f, col, vol = space_mesh(data)
    assert v.shape == (12, 3) and f.shape == (12, 3) and col.shape == (12, 3)
    assert_allclose(vol, [1 / 3, 0.0, 0.0], rtol=0)
    for k in range(3):  # each tetrahedron: a closed surface of volume 1/6, wound outward
        tet = trimesh.Trimesh(v, f[4 * k : 4 * k + 4], process=False)
        tet.remove_unreferenced_vertices()
        assert tet.is_watertight
        assert_allclose(tet.volume, 1 / 6, rtol=1e-12)  # positive: normals point out
    colors = palette(3)
    assert_allclose(col[:8], np.repeat(colors[:1], 8, axis=0), rtol=0)
    assert_allclose(col[8:], np.repeat(colors[2:3], 4, axis=0), rtol=0)


def test_no_pieces_and_bad_pieces() -> None:
    v, f, col, vol = space_mesh({"contacts": [{}, {"pieces": None}]})
    assert v.shape == (0, 3) and f.shape == (0, 3) and len(vol) == 2
    with pytest.raises(InputError, match=r"^s.json: contacts: expected a list, got dict$"):
        space_mesh({"contacts": {}}, "s.json")
    with pytest.raises(InputError, match=r"^s.json: contacts\[0\].pieces: expected a list of tetrahedra .*"
                                         r"got shape \[1, 3, 3\]$"):
        space_mesh({"contacts": [{"pieces": [UNIT[:3]]}]}, "s.json")
    with pytest.raises(InputError, match=r"contacts\[1\].pieces: expected a list of tetrahedra"):
        space_mesh({"contacts": [{}, {"pieces": [[[0, 0, 0], "x"]]}]}, "s.json")


def test_fmt_volume_in_cubic_centimetres() -> None:
    assert fmt_volume(1e-6) == "1 cm³"
    assert fmt_volume(2.345e-5) == "23.4 cm³"


def test_render_space_draws_the_pieces(tmp_path) -> None:
    example = builtin_example("mug-5-hard")
    c = example.positions[0]
    piece = (c + 0.01 * np.array(UNIT)).tolist()
    doc = {"format": "exgrasp.space/2", "example": grasp_to_dict(example),
           "contacts": [{"pieces": [piece], "certified_volume": 1e-6 / 6}] + [{"pieces": []}] * 4}
    (tmp_path / "space.json").write_text(json.dumps(doc))
    img = render_space(tmp_path, views="front", size=(96, 96), supersample=1)
    assert img.dtype == np.uint8 and img.ndim == 3
    orange = np.round(palette(5)[0] * 255)
    near = np.abs(img.astype(float) - orange).max(axis=-1) < 40
    assert near.sum() > 20  # contact 0's colour appears (the piece or its legend swatch)

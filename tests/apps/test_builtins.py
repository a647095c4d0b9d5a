"""exgrasp.apps.builtins: the lists ``exgrasp objects`` and ``exgrasp examples`` print;
every listed name must load."""

from __future__ import annotations

from exgrasp.apps.builtins import builtin_examples, builtin_objects
from exgrasp.formats.grasp import load_grasp
from exgrasp.formats.polygon import is_outline_spec, load_outline
from exgrasp.mesh.load import load_object
from exgrasp.planar.model import PlanarGrasp


def test_every_listed_object_loads_meshes_first_then_outlines() -> None:
    listed = builtin_objects()
    planar = [text.startswith("(planar outline) ") for _, text in listed]
    assert any(planar) and not all(planar)
    assert planar == sorted(planar)  # the meshes, then the outlines
    assert len({spec for spec, _ in listed}) == len(listed)
    for (spec, _), is_planar in zip(listed, planar, strict=True):
        assert spec.startswith("builtin:")
        if is_planar:
            assert is_outline_spec(spec) and load_outline(spec).center_of_mass.shape == (2,)
        else:
            assert len(load_object(spec).faces) > 0


def test_every_listed_example_loads_and_is_made_on_a_listed_object() -> None:
    objects = {spec for spec, _ in builtin_objects()}
    for spec, where, text in builtin_examples():
        g = load_grasp(spec)
        planar = where.startswith("(planar, on ")
        assert isinstance(g, PlanarGrasp) == planar
        obj = where.removeprefix("(planar, on " if planar else "(on ").removesuffix(")")
        assert obj in objects and text

"""``exgrasp objects`` and ``exgrasp examples``: the built-in objects and example grasps."""

from __future__ import annotations


def builtin_objects() -> list[tuple[str, str]]:
    """``(spec, description)`` of every built-in object: the meshes, then the planar outlines
    (their description starts with ``(planar outline)``)."""
    from ..mesh.builtin import BUILTIN_OBJECTS
    from ..planar.outline import BUILTIN_OUTLINES

    return ([(f"builtin:{name}", text) for name, text in BUILTIN_OBJECTS.items()]
            + [(f"builtin:{name}", f"(planar outline) {text}")
               for name, text in BUILTIN_OUTLINES.items()])


def builtin_examples() -> list[tuple[str, str, str]]:
    """``(spec, where, description)`` of every built-in example grasp, 3-D then planar;
    ``where`` is ``(on builtin:OBJECT)`` or ``(planar, on builtin:OUTLINE)``."""
    from ..mesh.examples import BUILTIN_EXAMPLES
    from ..planar.model import PLANAR_EXAMPLES

    return ([(f"builtin:{name}", f"(on builtin:{obj})", text)
             for name, (obj, text, _) in BUILTIN_EXAMPLES.items()]
            + [(f"builtin:{name}", f"(planar, on builtin:{obj})", text)
               for name, (obj, text, _) in PLANAR_EXAMPLES.items()])

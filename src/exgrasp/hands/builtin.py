"""The built-in hand ``builtin:exhand``: a parametric MJCF written by exgrasp.

A palm (a box), three fingers and an opposable thumb, all links capsules, 16
hinge joints, so that every hand command runs with no download.

Frame of the root body ``palm`` (metres): the palm is the box
``|x| <= 0.04, |y| <= 0.045, |z| <= 0.01``; the fingers leave its ``+y`` edge
and close toward ``+z`` (the palm faces ``+z``); the thumb leaves the ``-y``
edge (the wrist side) and closes toward ``+z`` too, so that it opposes the
fingers: closed together they wrap an object lying across the palm.

Joints (radians): per finger ``f`` in ``index, middle, ring``: ``f_abd``
(about ``z``, -0.3..0.3), ``f_mcp``, ``f_pip``, ``f_dip`` (about ``x``,
0..1.6, positive closes); thumb: ``thumb_abd`` (about ``z``, -0.5..0.5),
``thumb_mcp``, ``thumb_pip``, ``thumb_dip`` (about ``-x``, 0..1.6, positive
closes).
"""

from __future__ import annotations

from dataclasses import dataclass

BUILTIN_HANDS = ("exhand",)
"""Names of the built-in hands (``builtin:NAME``)."""


@dataclass(frozen=True)
class HandParameters:
    """Dimensions of the built-in hand, metres.

    ``finger_links`` and ``thumb_links`` are the capsule lengths from the base
    outward; ``finger_x`` the finger positions across the palm.
    """

    palm_half: tuple[float, float, float] = (0.04, 0.045, 0.01)
    finger_x: tuple[float, float, float] = (-0.026, 0.0, 0.026)
    finger_links: tuple[float, float, float] = (0.045, 0.032, 0.026)
    finger_radius: float = 0.009
    thumb_links: tuple[float, float, float] = (0.042, 0.034, 0.028)
    thumb_radius: float = 0.0095
    thumb_x: float = -0.013
    density: float = 1000.0
    """kg/m^3 for the inertia from geometry."""


def _digit(name: str, x: float, y: float, radius: float, links: tuple[float, ...], side: int,
           abduction: float) -> str:
    """One finger or the thumb: an abduction joint at the knuckle, then three capsule
    links (mcp, pip, dip) along ``side`` * y (+1 fingers, -1 the thumb)."""
    parts = [f'<body name="{name}_base" pos="{x:.6g} {y:.6g} 0">',
             f'<joint name="{name}_abd" axis="0 0 1" range="{-abduction:.6g} {abduction:.6g}"/>',
             f'<geom name="{name}_knuckle" type="sphere" size="{radius * 0.95:.6g}" pos="0 0 0"/>']
    close = ""
    for i, (link, length) in enumerate(zip(("proximal", "middle", "distal"), links, strict=True)):
        joint = ("mcp", "pip", "dip")[i]
        pos = "0 0 0" if i == 0 else f"0 {side * links[i - 1]:.6g} 0"
        parts.append(f'<body name="{name}_{link}" pos="{pos}">')
        parts.append(f'<joint name="{name}_{joint}" axis="{side} 0 0" range="0 1.6"/>')
        parts.append(f'<geom name="{name}_{link}_geom" type="capsule" size="{radius:.6g}" '
                     f'fromto="0 0 0 0 {side * length:.6g} 0"/>')
        close += "</body>"
    parts.append(close + "</body>")
    return "\n".join(parts)


def _finger(name: str, x: float, p: HandParameters) -> str:
    return _digit(name, x, p.palm_half[1], p.finger_radius, p.finger_links, 1, 0.3)


def _thumb(p: HandParameters) -> str:
    return _digit("thumb", p.thumb_x, -p.palm_half[1], p.thumb_radius, p.thumb_links, -1, 0.5)


def builtin_hand_xml(name: str = "exhand", params: HandParameters | None = None) -> str:
    """The MJCF text of a built-in hand.

    Raises
    ------
    KeyError
        ``name`` is not in :data:`BUILTIN_HANDS` (callers turn it into an InputError).
    """
    if name not in BUILTIN_HANDS:
        raise KeyError(name)
    p = params or HandParameters()
    hx, hy, hz = p.palm_half
    names = ("index", "middle", "ring")
    fingers = "\n".join(_finger(f, x, p) for f, x in zip(names, p.finger_x, strict=True))
    return f"""<mujoco model="{name}">
  <compiler angle="radian" inertiafromgeom="true"/>
  <default>
    <geom density="{p.density:.6g}" rgba="0.85 0.7 0.55 1"/>
    <joint damping="0.05" armature="0.001"/>
  </default>
  <worldbody>
    <body name="palm">
      <geom name="palm_geom" type="box" size="{hx:.6g} {hy:.6g} {hz:.6g}"/>
{fingers}
{_thumb(p)}
    </body>
  </worldbody>
</mujoco>
"""

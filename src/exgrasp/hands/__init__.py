"""Robot hands (issue 13): hand models, example grasps from a hand, certified hand grasps.

Needs the ``sim`` extra (``mujoco>=3.2``); MuJoCo is imported on first use.
The flow: ``hand example`` (hand on an object -> ``exgrasp.grasp/1`` with a
``link`` per contact and the posture), ``exgrasp regions`` on that example,
``hand fit`` (regions -> hand configurations whose actual MuJoCo contacts are
certified members, so ``Q(C) >= beta Q(G)``), checked in simulation.
"""

from __future__ import annotations

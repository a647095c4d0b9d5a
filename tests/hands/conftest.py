"""Shared fixtures of the hand tests: the built-in hand's examples and regions, computed once."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

pytest.importorskip("mujoco", reason="hand tests need the sim extra (pip install -e '.[sim]')")

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
ALLEGRO = SHARED / "hands" / "allegro" / "allegro_right.urdf"


@pytest.fixture(scope="session")
def exhand():
    from exgrasp.hands.model import load_hand

    return load_hand("builtin:exhand")


@pytest.fixture(scope="session")
def cylinder_example():
    from exgrasp.hands.app import builtin_hand_example

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return builtin_hand_example("exhand-cylinder-power")[0]


@pytest.fixture(scope="session")
def cylinder_regions(tmp_path_factory, cylinder_example):
    """regions.json of the power example on the cylinder, gravity task (a polytope: the LP
    form of Definition 5 applies), beta 0.3."""
    from exgrasp.apps.pipeline import run_regions
    from exgrasp.io import dumps, grasp_to_dict

    out = tmp_path_factory.mktemp("cyl")
    ex = out / "example.json"
    ex.write_text(dumps(grasp_to_dict(cylinder_example.grasp)))
    run_regions(str(ex), "builtin:cylinder", "gravity", "quality", 0.3, "sample", 4000, 0,
                str(out), render=False)
    return out / "regions.json"


@pytest.fixture(scope="session")
def fitted(tmp_path_factory, cylinder_regions):
    """hand fit of 4 grasps on the cylinder regions (simulated): its summary and handgrasps.json."""
    from exgrasp.hands.app import run_fit

    out = tmp_path_factory.mktemp("fit")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = run_fit(str(cylinder_regions), "builtin:exhand", 4, str(out), seed=3,
                          tries=80, simulate=True)
    return summary, json.loads((out / "handgrasps.json").read_text())

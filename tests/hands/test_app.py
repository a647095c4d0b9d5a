"""What the hand commands run (:mod:`exgrasp.hands.app`): built-in examples, info, example files.

``run_fit`` is tested in tests/hands/test_fit.py (certificates) and ``run_view`` in
tests/hands/test_scene3d.py; the command line in tests/hands/test_cli_hand.py.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

pytest.importorskip("mujoco", reason="the hands package needs the sim extra (mujoco)")

from exgrasp.errors import InputError  # noqa: E402
from exgrasp.formats.grasp import load_grasp  # noqa: E402
from exgrasp.hands.app import BUILTIN_HAND_EXAMPLES, builtin_hand_example, run_example, run_info  # noqa: E402
from exgrasp.hands.model import hand_info  # noqa: E402


def test_unknown_builtin_example_lists_the_known_ones() -> None:
    with pytest.raises(InputError) as info:
        builtin_hand_example("exhand-teapot-power")
    assert str(info.value) == ("builtin:exhand-teapot-power: unknown built-in hand example; expected one "
                               "of builtin:exhand-cylinder-power, builtin:exhand-mug-power, "
                               "builtin:exhand-box-fingertip")
    assert len(BUILTIN_HAND_EXAMPLES) == 3


def test_run_info_is_the_hand_s_info(exhand) -> None:
    info = run_info("builtin:exhand")
    assert info == hand_info(exhand)
    assert [j["name"] for j in info["joints"]] == list(exhand.joint_names)
    assert info["root"] == "palm" and info["mass"] > 0


def test_run_example_with_a_builtin_pose_writes_that_example(tmp_path, cylinder_example) -> None:
    out = tmp_path / "ex.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = run_example("builtin:exhand", None, "builtin:exhand-cylinder-power", False, str(out))
    assert summary["out"] == str(out)
    doc = json.loads(out.read_text())
    assert doc["object"] == "builtin:cylinder"
    assert doc["description"] == "hand example of builtin:exhand on builtin:cylinder"
    g = load_grasp(str(out))
    want = cylinder_example.grasp
    assert g.links == want.links
    assert_allclose(g.positions, want.positions, atol=1e-12)
    assert_allclose(g.normals, want.normals, atol=1e-12)
    assert_allclose(np.linalg.norm(g.normals, axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize(("args", "message"), [
    (("builtin:exhand", "builtin:mug", "builtin:exhand-cylinder-power"), "made on builtin:cylinder, not on "
                                                                         "builtin:mug"),
    (("other.xml", None, "builtin:exhand-cylinder-power"), "built-in poses are for builtin:exhand"),
    (("builtin:exhand", None, None), "required (a mesh path or builtin:NAME)"),
])
def test_run_example_refuses_inconsistent_arguments(tmp_path, args, message) -> None:
    with pytest.raises(InputError, match=re.escape(message)) as info:
        run_example(*args, False, str(tmp_path / "ex.json"))
    assert "\n" not in str(info.value)
    assert not (tmp_path / "ex.json").exists()

"""exgrasp hand info / example / fit on the command line, and its bad-input contract."""

from __future__ import annotations

import json

import pytest

from exgrasp.cli import main
from exgrasp.io import load_grasp

from .conftest import ALLEGRO


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_hand_info_lists_joints_limits_and_links(capsys):
    code, out, _ = run(["hand", "info", str(ALLEGRO)], capsys)
    assert code == 0
    info = json.loads(out)
    assert len(info["joints"]) == 16
    assert info["joints"][0]["range"] == pytest.approx([-0.47, 0.47])
    assert "link_15.0_tip" in [link["name"] for link in info["links"]]
    assert info["root"] == "base_link"


def test_hand_example_with_a_builtin_pose(tmp_path, capsys):
    ex = tmp_path / "ex.json"
    code, out, _ = run(["-q", "hand", "example", "builtin:exhand", "--object", "builtin:box",
                        "--pose", "builtin:exhand-box-fingertip", "--out", str(ex)], capsys)
    assert code == 0, out
    summary = json.loads(out)
    assert "palm" not in summary["links"]
    grasp = load_grasp(str(ex))
    assert grasp.links is not None and len(grasp.links) == grasp.n_contacts
    assert sorted(set(grasp.links)) == summary["links"]
    assert grasp.hand["model"] == "builtin:exhand"


def test_hand_fit_writes_handgrasps(tmp_path, capsys, cylinder_regions):
    code, out, err = run(["-q", "hand", "fit", str(cylinder_regions), "--hand", "builtin:exhand",
                          "--count", "2", "--tries", "40", "--no-simulate", "--out",
                          str(tmp_path / "fit")], capsys)
    assert code == 0, err
    result = json.loads(out)
    doc = json.loads((tmp_path / "fit" / "handgrasps.json").read_text())
    assert result["found"] == len(doc["grasps"]) == doc["summary"]["found"] == 2  # seeded
    from PIL import Image

    with Image.open(tmp_path / "fit" / "hand.png") as img:  # the picture of the first grasp
        assert img.size[0] > 500 and img.size[1] > 200
    n = len(doc["grasps"][0]["contacts"])
    assert n >= 5
    for g in doc["grasps"]:
        assert g["simulation"] is None
        assert set(g["wrist"]) == {"position", "quaternion"}
        assert len(g["joints"]) == 16
    code, _, err = run(["-q", "hand", "fit", str(cylinder_regions), "--hand", "builtin:exhand",
                        "--out", str(tmp_path / "fit")], capsys)
    _one_line_error(code, err, "handgrasps.json already exists; pass --force")


def _one_line_error(code, err, pattern):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("exgrasp: error: ")
    assert pattern in lines[0]


def test_missing_and_broken_hands_exit_2_with_one_line(tmp_path, capsys):
    _one_line_error(*run(["hand", "info", str(tmp_path / "nope.urdf")], capsys)[::2], "no such file")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='a'><geom size='0.01'/></body></worldbody></mujoco>")
    _one_line_error(*run(["hand", "info", str(bad)], capsys)[::2], "has no joints")
    bad.write_text("<mujoco><worldbody>")
    _one_line_error(*run(["hand", "info", str(bad)], capsys)[::2], "cannot read the hand")


def test_fit_refuses_an_example_without_links(tmp_path, capsys):
    code, _, err = run(["-q", "regions", "builtin:mug-5-hard", "--object", "builtin:mug",
                        "--samples", "500", "--out", str(tmp_path)], capsys)
    assert code == 0, err
    code, _, err = run(["hand", "fit", str(tmp_path / "regions.json"), "--hand", "builtin:exhand",
                        "--out", str(tmp_path / "fit")], capsys)
    _one_line_error(code, err, "exgrasp hand example")


def test_example_needs_a_pose_or_close(capsys, tmp_path):
    code, _, err = run(["hand", "example", "builtin:exhand", "--object", "builtin:box", "--out",
                        str(tmp_path / "e.json")], capsys)
    _one_line_error(code, err, "give --pose, or --close")


def test_pose_file_with_an_unknown_joint_is_refused(capsys, tmp_path):
    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps({"format": "exgrasp.handpose/1",
                                "wrist": {"position": [0, 0, 0.2], "quaternion": [1, 0, 0, 0]},
                                "joints": {"pinky_mcp": 0.3}}))
    code, _, err = run(["hand", "example", "builtin:exhand", "--object", "builtin:box", "--pose",
                        str(pose), "--out", str(tmp_path / "e.json")], capsys)
    _one_line_error(code, err, "joints.pinky_mcp: the hand builtin:exhand has no such joint")

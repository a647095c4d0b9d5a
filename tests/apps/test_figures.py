"""``exgrasp figures``: the gallery of the paper's figures (fast mode, a few figures)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from exgrasp.apps.figures import FIGURE_IDS, grid, parse_only
from exgrasp.cli import main
from exgrasp.errors import InputError

PNG = b"\x89PNG\r\n\x1a\n"


def _colour_fraction(path, rgb: tuple[int, int, int], tol: int = 40) -> float:
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB"), dtype=np.int64)
    return float(np.mean(np.all(np.abs(img - np.array(rgb)) <= tol, axis=-1)))


def test_parse_only():
    assert parse_only(None) == ()
    assert parse_only("5, 7,fig13") == ("5", "7", "13")
    assert parse_only("2/3") == ("2", "3")
    assert set(FIGURE_IDS) == {"2", "3", "5", "6", "7", "8", "9", "10", "11", "12", "13", "14"}
    with pytest.raises(InputError, match="unknown figure '4'"):
        parse_only("5,4")


def test_grid_pads_with_white():
    a = np.zeros((4, 3, 3), np.uint8)
    b = np.zeros((2, 5, 3), np.uint8)
    g = grid([a, b, a], 2, gap=1)
    assert g.shape == (4 + 1 + 4, 3 + 1 + 5, 3)
    assert np.all(g[2:4, 4:] == 255)  # below the short image


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    return out


def test_fast_gallery(gallery, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["-v", "figures", "--fast", "--only", "5,3,13,8", "--count", "40", "--out", str(gallery)])
    assert exc.value.code == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert [f["id"] for f in summary["figures"]] == ["5", "3", "13", "8"]
    # --verbose: one line per figure on stderr
    assert all(f"exgrasp: figure {i}:" in cap.err for i in ("5", "3", "13"))
    index = (gallery / "index.html").read_text()
    for name in ("fig05.png", "fig03.png", "fig13.png"):
        data = (gallery / name).read_bytes()
        assert data[:8] == PNG
        assert f"src='{name}'" in index
    assert "Figure 13" in index and "paper 0.55" in index
    doc = json.loads((gallery / "figures.json").read_text())
    by_id = {f["id"]: f for f in doc["figures"]}
    # fig. 5: the three arcs equal the analytic width within one 0.1-degree edge of the disk
    f5 = by_id["5"]["numbers"]
    assert len(f5["arc_degrees"]) == 3
    assert np.all(np.abs(np.array(f5["arc_degrees"]) - f5["analytic_degrees"]) <= 0.1 + 1e-9)
    assert math.isclose(f5["analytic_degrees"], 2 * (math.degrees(math.acos(f5["epsilon"])) - 60),
                        rel_tol=1e-12)
    # fig. 13: every grasp from the regions meets the guarantee; survival fractions fall with the level
    f13 = by_id["13"]["numbers"]
    assert f13["regions_failures"] == 0
    assert f13["regions_min"] >= f13["guarantee"] * (1 - 1e-9)
    for key in ("fraction_regions", "fraction_random"):
        fr = np.array(f13[key])
        assert np.all(np.diff(fr) <= 0) and 0 <= fr.min() and fr.max() <= 1
    assert f13["fraction_regions"][0] == 1.0
    # fig. 3: the three examples' qualities in the caption order low > mid > high, as in the paper
    q = [by_id["3"]["numbers"][k]["example_quality"] for k in ("low", "mid", "high")]
    assert q[0] > q[1] > q[2] > 0
    # region colours are on screen (Okabe-Ito orange of contact 0 in fig. 5; the rendered basket)
    assert _colour_fraction(gallery / "fig05.png", (0xE6, 0x9F, 0x00)) > 1e-3
    assert _colour_fraction(gallery / "fig03.png", (0x00, 0x9E, 0x73)) > 1e-4
    # fig. 8: sampling, and projection when the installation offers it (else the caption says so)
    from exgrasp.regions import base

    note = by_id["8"]["caption"][0]
    if "project" in base.METHODS:
        assert "the projection method (section 8.2" in note and "project" in by_id["8"]["numbers"]
        assert min(by_id["8"]["numbers"]["patch_samples_accepted"]) >= 0.95  # frictionless: the same regions
    else:
        assert "not available" in note and set(by_id["8"]["numbers"]) == {"sample"}


def test_quiet_gallery_and_bad_ids(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["-q", "figures", "--fast", "--only", "7", "--out", str(tmp_path)])
    assert exc.value.code == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    assert json.loads(cap.out)["figures"][0]["images"] == ["fig07.png"]
    with pytest.raises(SystemExit) as exc:
        main(["figures", "--only", "4", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert capsys.readouterr().err.startswith("exgrasp: error: --only: unknown figure")


def test_entry_point_piped_has_no_progress_bar(tmp_path):
    """The real console entry point: one JSON line on stdout, nothing on stderr when piped."""
    proc = subprocess.run(
        [sys.executable, "-c", "from exgrasp.cli import main; main()", "figures", "--fast", "--only", "6",
         "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.count("\n") == 1
    assert json.loads(proc.stdout)["figures"][0]["id"] == "6"
    assert (tmp_path / "fig06.png").read_bytes()[:8] == PNG

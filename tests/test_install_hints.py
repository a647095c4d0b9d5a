"""Issue 11 item 10: every install hint works from a checkout and keeps the install editable."""

from __future__ import annotations

import json
import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

import exgrasp
from exgrasp.errors import InputError, install_hint

ROOT = Path(__file__).resolve().parents[1]
HINT = re.compile(r"pip install\b[^\n`\"]*")
WORKS = re.compile(r"pip install -e '\.\[(?:[a-z,]+|\{extra\})\]'|pip install -e \.|pip install -q -e \.|"
                   r"pip install -q -e '\.\[[a-z,]+\]'|pip install -q --upgrade pip|"
                   r"pip install mink\b")  # a PyPI package (the IK comparison), not an extra


def _texts() -> list[Path]:
    files = sorted((ROOT / "src" / "exgrasp").rglob("*.py"))
    files += [ROOT / "README.md", ROOT / "Makefile", *sorted((ROOT / "docs").glob("*.md"))]
    return files


def test_item10_every_install_hint_works_from_a_checkout() -> None:
    seen = 0
    bad = []
    for path in _texts():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in HINT.finditer(line):
                seen += 1
                if not WORKS.match(m.group(0)):
                    bad.append(f"{path.relative_to(ROOT)}:{number}: {m.group(0)}")
    assert bad == []
    assert seen >= 8  # the hints in the CLI, the batch engine, plots, sim, README, docs, Makefile
    assert install_hint("plot").startswith("pip install -e '.[plot]' ")
    # every extra a hint names exists in pyproject.toml
    extras = set(re.findall(r"^(\w+) = \[", (ROOT / "pyproject.toml").read_text().split(
        "[project.optional-dependencies]")[1].split("[project.scripts]")[0], re.M))
    named = set()
    for path in _texts():
        named |= set(re.findall(r"pip install -e '\.\[([a-z]+)\]'", path.read_text()))
    named |= {"plot", "dask", "test", "sim"}
    assert named <= extras


def test_item10_missing_matplotlib_prints_the_working_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    from exgrasp.pictures.planar_plot import require_matplotlib

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(InputError, match=re.escape("plots need matplotlib: pip install -e '.[plot]' "
                                                   "(in the exgrasp checkout")):
        require_matplotlib()


def test_item10_the_install_stays_editable() -> None:
    """`make demo`/`make test` install with -e: this checkout's src is what runs."""
    dist = metadata.distribution("exgrasp")
    direct = dist.read_text("direct_url.json")
    assert direct is not None, "exgrasp was not installed by pip from a path"
    info = json.loads(direct)
    assert info.get("dir_info", {}).get("editable") is True
    assert Path(exgrasp.__file__).resolve().is_relative_to(ROOT / "src")
    makefile = (ROOT / "Makefile").read_text()
    installs = re.findall(r"pip install[^\n]*", makefile)
    assert installs and all(" -e " in i or "--upgrade pip" in i for i in installs)

"""Issue 11 item 17: the licence in SPDX form, so setuptools prints no deprecation blocks."""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib is in the standard library from 3.11")
def test_item17_pyproject_licence_is_an_spdx_expression() -> None:
    import tomllib

    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert data["project"]["license"] == "MIT"  # a string, not the deprecated {text = ...} table
    assert not any(c.startswith("License ::") for c in data["project"].get("classifiers", []))
    # PEP 639 licence expressions need setuptools >= 77
    (req,) = [r for r in data["build-system"]["requires"] if r.startswith("setuptools")]
    m = re.fullmatch(r"setuptools>=(\d+)(?:\.\d+)*", req)
    assert m and int(m.group(1)) >= 77


def test_item17_installed_metadata_carries_the_licence_expression() -> None:
    meta = metadata.metadata("exgrasp")
    if meta.get("License-Expression") is None:
        pytest.skip("this environment's exgrasp was installed before the SPDX licence (reinstall: "
                    "make test reinstalls when pyproject.toml changes)")
    assert meta["License-Expression"] == "MIT"

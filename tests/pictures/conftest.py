"""Shared fixtures of the picture tests: two small regions documents, computed once per test process."""

from __future__ import annotations

import json

import pytest

from exgrasp.apps.pipeline import run_regions


@pytest.fixture(scope="session")
def mug_doc(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("mug")
    run_regions("builtin:mug-5-hard", "builtin:mug", "gravity", "quality", 0.8, "sample", 1500, 0,
                str(out), render=False)
    with open(out / "regions.json") as fh:
        return json.load(fh)


@pytest.fixture(scope="session")
def octa_doc(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("octa")
    run_regions("builtin:octahedron-8-hard", "builtin:octahedron", "ball", "quality", 0.4, "sample",
                1500, 0, str(out), render=False)
    with open(out / "regions.json") as fh:
        return json.load(fh)

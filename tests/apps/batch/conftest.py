"""Fixtures of the batch tests: the test manifest, its single-run reference, one local batch run.

Session-scoped: the reference (18 single runs) and the local run are computed once per test
process, whichever batch test file needs them.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import exgrasp.apps.batch as B
from exgrasp.apps.pipeline import run_regions

from .support import MANIFEST, N_JOBS, doc


@pytest.fixture(scope="session")
def manifest() -> B.Manifest:
    return B.load_manifest(MANIFEST)


@pytest.fixture(scope="session")
def reference(manifest: B.Manifest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """Single ``run_regions`` calls with each good job's parameters and seed: id -> regions doc."""
    root = tmp_path_factory.mktemp("single")
    out = {}
    for job in manifest.jobs:
        if job.id.startswith(("corrupt__", "cylinder__degenerate__")):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run_regions(job.example_path, job.object_path, job.task_path, job.goal, job.beta,
                        job.method, job.samples, job.seed, str(root / job.id), at=job.at,
                        epsilon=job.epsilon, render=False)
        out[job.id] = doc(root / job.id / "regions.json")
    assert len(out) == N_JOBS - 2
    return out


@pytest.fixture(scope="session")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, B.BatchReport, list]:
    out = tmp_path_factory.mktemp("local") / "out"
    seen = []
    report = B.run_batch(MANIFEST, out, workers=2, engine="local",
                         progress=lambda d, t, f: seen.append((d, t, f)))
    return out, report, seen

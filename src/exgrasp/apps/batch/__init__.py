"""The batch runner: a manifest of jobs, run by workers on a local pool or dask, summarised.

:mod:`~exgrasp.apps.batch.manifest` (the ``exgrasp.batch/1`` manifest and job identities),
:mod:`~exgrasp.apps.batch.worker` (one job in a worker), :mod:`~exgrasp.apps.batch.engines`
(local pool, dask), :mod:`~exgrasp.apps.batch.summary` (results on disk, ``summary.csv``)
and :mod:`~exgrasp.apps.batch.driver` (:func:`run_batch`). The public names are
re-exported here: ``from exgrasp.apps.batch import load_manifest, run_batch, read_summary``.
"""

from __future__ import annotations

from .driver import run_batch
from .engines import BatchReport
from .manifest import (
    BATCH_FORMAT,
    DEFAULTS,
    ENGINES,
    SUMMARY_COLUMNS,
    Job,
    Manifest,
    job_identity,
    load_manifest,
)
from .summary import check_result, read_summary
from .worker import run_job

__all__ = [
    "BATCH_FORMAT", "DEFAULTS", "ENGINES", "SUMMARY_COLUMNS", "BatchReport", "Job",
    "Manifest", "check_result", "job_identity", "load_manifest", "read_summary", "run_batch", "run_job",
]

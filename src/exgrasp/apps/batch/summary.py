"""Batch results on disk: checking a finished job's files, and ``summary.csv`` / ``summary.parquet``."""

from __future__ import annotations

import csv
import io as _stdio
import math
import os
import time
from typing import Any

from ... import __version__
from ...errors import ExgraspError, InputError
from ...formats.atomic import write_atomic
from ...formats.jsonfile import read_json
from . import handjob
from .manifest import SUMMARY_COLUMNS, Job
from .worker import job_qualities

# --------------------------------------------------------------------------- results on disk


def check_result(job: Job, job_dir: str, hashes: dict[str, str | None] | None = None
                 ) -> dict[str, Any] | None:
    """The summary row of a job whose result on disk is complete and valid, else None.

    Valid: ``regions.json`` parses with :func:`exgrasp.results.load_regions` and
    its goal, beta, method, seed, candidate placement, sample count (area
    samples), input sources, input file hashes and exgrasp version match ``job``
    and this installation.

    Parameters
    ----------
    job : Job
    job_dir : str
        The job's directory (``OUT/jobs/<job-id>``).
    hashes : dict, optional
        A cache path -> SHA-256 shared between calls (inputs are hashed once).
    """
    from ...regions.file import file_sha256, load_regions

    cache = hashes if hashes is not None else {}

    def sha(p: str) -> str | None:
        if p not in cache:
            cache[p] = file_sha256(p)
        return cache[p]

    path = os.path.join(job_dir, "regions.json")
    if not os.path.isfile(path):
        return None
    try:
        rf = load_regions(path)
    except (ExgraspError, OSError, ValueError, TypeError, KeyError):
        return None
    d = rf.data
    prov = d.get("provenance") if isinstance(d.get("provenance"), dict) else {}
    obj = d.get("object") if isinstance(d.get("object"), dict) else {}
    params = d.get("params") if isinstance(d.get("params"), dict) else {}
    try:
        ok = (
            rf.goal == job.goal and rf.beta == job.beta and d.get("method") == job.method
            and d.get("seed") == job.seed and params.get("at", "area") == job.at
            and (job.at != "area" or d.get("samples") == job.samples)
            and prov.get("example") == job.example_path and prov.get("task") == job.task_path
            and obj.get("source") == job.object_path
            and prov.get("exgrasp_version") == __version__
            and prov.get("example_sha256") == sha(job.example_path)
            and prov.get("task_sha256") == sha(job.task_path)
            and prov.get("object_sha256") == sha(job.object_path)
        )
    except OSError:
        return None
    if not ok:
        return None
    seconds = float((d.get("timings") or {}).get("total", 0.0))
    warn = ""
    rec_path = os.path.join(job_dir, "job.json")
    if os.path.isfile(rec_path):
        try:
            rec = read_json(rec_path)
        except InputError:
            rec = None
        if isinstance(rec, dict) and rec.get("job") == job.id and rec.get("status") == "ok":
            seconds = float(rec.get("seconds", seconds))
            warn = str(rec.get("warnings", ""))
    eq, gq = job_qualities(d.get("example_quality"), d.get("guaranteed_quality"))
    contacts = d.get("contacts") if isinstance(d.get("contacts"), list) else []
    areas = [float(c["area"]) for c in contacts if isinstance(c, dict) and "area" in c]
    record = {"status": "ok", "error": "", "warnings": warn, "seconds": seconds,
              "example_quality": eq, "guaranteed_quality": gq,
              "force_closure": bool(d.get("force_closure")), "areas": areas,
              "empty_regions": [n for n, r in enumerate(rf.regions) if len(r.positions) == 0]}
    if isinstance(d.get("empty_regions"), list):  # as the run that wrote the file found them
        record["empty_regions"] = list(d["empty_regions"])
    if job.hand is not None:
        hand_cols = handjob.check_hand_result(job.hand, job_dir)
        if hand_cols is None:
            return None
        record.update(hand_cols)
    return summary_row(job, record)


def summary_row(job: Job, record: dict[str, Any]) -> dict[str, Any]:
    return {
        "job": job.id, "object": job.object, "example": job.example, "task": job.task,
        "goal": job.goal, "beta": job.beta, "method": job.method, "samples": job.samples,
        "at": job.at, "seed": job.seed, "status": record["status"],
        "example_quality": record.get("example_quality"),
        "guaranteed_quality": record.get("guaranteed_quality"),
        "force_closure": record.get("force_closure"), **region_columns(record),
        "seconds": float(record.get("seconds", 0.0)),
        "error": record.get("error", ""), "warnings": record.get("warnings", ""),
        **{c: record.get(c) for c in handjob.HAND_COLUMNS}, "hand": record.get("hand") or "",
    }


def region_columns(record: dict[str, Any]) -> dict[str, Any]:
    """``empty_regions`` (a count), ``min_region_area``, ``max_region_area`` of a job record.

    None for each when the record has no regions (a failed job).
    """
    areas = record.get("areas")
    empty = record.get("empty_regions")
    return {
        "empty_regions": None if empty is None else len(empty),
        "min_region_area": float(min(areas)) if areas else None,
        "max_region_area": float(max(areas)) if areas else None,
    }


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_summary(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a ``summary.csv``, with numbers and booleans parsed back.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    list of dict
        One dict per row, keys :data:`SUMMARY_COLUMNS`; empty cells are None.
    """
    floats = {"beta", "example_quality", "guaranteed_quality", "seconds", "min_region_area",
              "max_region_area"}
    ints = {"samples", "seed", "empty_regions", "found", "tried", "certified", "held"}
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for raw in csv.DictReader(fh):
            row: dict[str, Any] = {}
            for key, text in raw.items():
                if key in floats:
                    row[key] = float(text) if text != "" else None
                elif key in ints:
                    row[key] = int(text) if text != "" else None
                elif key == "force_closure":
                    row[key] = {"true": True, "false": False}.get(text)
                else:
                    row[key] = text
            rows.append(row)
    return rows


class SummaryFile:
    """Rows of finished jobs, rewritten to disk atomically.

    A finished job is on disk in the summary within ``interval`` seconds: the file
    is rewritten at once when the last rewrite is older than that, otherwise by a
    timer when it is (so a burst of short jobs costs one rewrite, and a row never
    waits for the next job to finish).
    """

    def __init__(self, out: str, order: dict[str, int], interval: float) -> None:
        import importlib.util
        import threading

        self.out = out
        self.order = order
        self.interval = interval
        self.rows: dict[str, dict[str, Any]] = {}
        self.last = -math.inf
        self.parquet = importlib.util.find_spec("pyarrow") is not None
        self._lock = threading.Lock()
        self._timer: Any = None
        self._dirty = False

    def add(self, row: dict[str, Any]) -> None:
        import threading

        with self._lock:
            self.rows[row["job"]] = row
            self._dirty = True
            wait = self.interval - (time.monotonic() - self.last)
            if wait <= 0:
                self._write()
            elif self._timer is None:
                self._timer = threading.Timer(wait, self._deferred)
                self._timer.daemon = True
                self._timer.start()

    def _deferred(self) -> None:
        with self._lock:
            self._timer = None
            if self._dirty:
                self._write()

    def flush(self) -> None:
        """Write now and stop the timer (the end of a run)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
            self._write()

    def _write(self) -> None:
        rows = sorted(self.rows.values(), key=lambda r: self.order[r["job"]])
        buf = _stdio.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(SUMMARY_COLUMNS)
        for r in rows:
            writer.writerow([_csv_value(r[c]) for c in SUMMARY_COLUMNS])
        write_atomic(os.path.join(self.out, "summary.csv"), buf.getvalue())
        if self.parquet:
            write_atomic(os.path.join(self.out, "summary.parquet"), _parquet_bytes(rows))
        self.last = time.monotonic()
        self._dirty = False


def _parquet_bytes(rows: list[dict[str, Any]]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"beta": pa.float64(), "example_quality": pa.float64(), "guaranteed_quality": pa.float64(),
             "seconds": pa.float64(), "samples": pa.int64(), "seed": pa.int64(),
             "force_closure": pa.bool_(), "empty_regions": pa.int64(),
             "min_region_area": pa.float64(), "max_region_area": pa.float64(),
             "found": pa.int64(), "tried": pa.int64(), "certified": pa.int64(), "held": pa.int64()}
    schema = pa.schema([(c, types.get(c, pa.string())) for c in SUMMARY_COLUMNS])
    table = pa.Table.from_pylist([{c: r[c] for c in SUMMARY_COLUMNS} for r in rows], schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()

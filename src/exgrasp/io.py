"""The public file-format functions in one place (kept for ``exgrasp.io.load_grasp`` and friends).

The code lives in :mod:`exgrasp.formats`; this module only re-exports its
public names so that the documented ``exgrasp.io`` calls keep working. Modules
inside exgrasp import from :mod:`exgrasp.formats` directly.
"""

from __future__ import annotations

from .formats.atomic import remove_stale_temporaries, write_atomic
from .formats.fields import TASK_DIMS
from .formats.grasp import (
    GRASP_FORMAT,
    contact_model_from_dict,
    grasp_from_dict,
    grasp_to_dict,
    load_grasp,
    posture_from_dict,
)
from .formats.jsonfile import dumps, json_format, parse_json, read_json
from .formats.regions import GOAL_NAMES, REGIONS_FORMAT, parse_regions
from .formats.schemas import SCHEMA_DIR, load_schema, schema_errors, schema_names, schema_text
from .formats.task import TASK_FORMAT, TASK_TYPES, load_task, task_from_dict

__all__ = [
    "GOAL_NAMES", "GRASP_FORMAT", "REGIONS_FORMAT", "SCHEMA_DIR", "TASK_DIMS", "TASK_FORMAT", "TASK_TYPES",
    "contact_model_from_dict", "dumps", "grasp_from_dict", "grasp_to_dict", "json_format",
    "load_grasp", "load_schema", "posture_from_dict", "load_task", "parse_json", "parse_regions", "read_json",
    "remove_stale_temporaries", "schema_errors", "schema_names", "schema_text", "task_from_dict",
    "write_atomic",
]

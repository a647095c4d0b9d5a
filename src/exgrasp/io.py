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
from .tol import LIMITS

# The documented ``exgrasp.io.MAX_*`` names, kept as aliases of :data:`exgrasp.tol.LIMITS`.
MAX_CONTACTS = LIMITS.contacts
MAX_EDGES = LIMITS.edges
MAX_FRICTION = LIMITS.friction
MAX_INPUT_BYTES = LIMITS.input_bytes
MAX_MAGNITUDE = LIMITS.magnitude
MAX_REAL = LIMITS.real
MAX_TASK_SAMPLES = LIMITS.task_samples
MAX_TASK_STEPS = LIMITS.task_steps
MAX_TASK_WRENCHES = LIMITS.task_wrenches

__all__ = [
    "GOAL_NAMES", "GRASP_FORMAT", "MAX_CONTACTS", "MAX_EDGES", "MAX_FRICTION", "MAX_INPUT_BYTES",
    "MAX_MAGNITUDE", "MAX_REAL", "MAX_TASK_SAMPLES", "MAX_TASK_STEPS", "MAX_TASK_WRENCHES",
    "REGIONS_FORMAT", "SCHEMA_DIR", "TASK_DIMS", "TASK_FORMAT", "TASK_TYPES",
    "contact_model_from_dict", "dumps", "grasp_from_dict", "grasp_to_dict", "json_format",
    "load_grasp", "load_schema", "posture_from_dict", "load_task", "parse_json", "parse_regions", "read_json",
    "remove_stale_temporaries", "schema_errors", "schema_names", "schema_text", "task_from_dict",
    "write_atomic",
]

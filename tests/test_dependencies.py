"""Issue 10: each core dependency is kept only if something needs it (pyproject says why)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SHARED = Path(__file__).resolve().parents[1].parent / "shared"

_BLOCK = """
import importlib.abc, sys
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == {mod!r} or name.startswith({mod!r} + "."):
            raise ImportError("blocked " + name)
sys.meta_path.insert(0, _Block())
"""


def _run_without(module: str, code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _BLOCK.format(mod=module) + code],
                          capture_output=True, text=True, timeout=300)


def test_networkx_is_not_needed_by_mesh_loading_examples_or_projection():
    code = f"""
import warnings
warnings.simplefilter("ignore")
from exgrasp.mesh.examples import BUILTIN_EXAMPLES, builtin_example
from exgrasp.core.family import Family
from exgrasp.mesh.builtin import builtin_object
from exgrasp.mesh.load import load_object
from exgrasp.regions import compute_regions
from exgrasp.core.task import gravity_task
for name in BUILTIN_EXAMPLES:
    builtin_example(name)
load_object({str(SHARED / "meshes" / "mug.obj")!r})
fam = Family.build(builtin_example("octahedron-8-hard"), gravity_task(), "quality", 0.8)
r = compute_regions(fam, builtin_object("octahedron"), method="project", samples=200)
assert r.params["faces"] == 8, r.params
print("ok")
"""
    res = _run_without("networkx", code)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr[-2000:]


def test_rtree_is_needed_by_the_builtin_mug_example():
    res = _run_without("rtree", "from exgrasp.mesh.examples import builtin_example\n"
                                "builtin_example('mug-5-hard')\n")
    assert res.returncode != 0 and "blocked rtree" in res.stderr

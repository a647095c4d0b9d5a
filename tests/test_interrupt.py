"""An interrupted ``exgrasp regions`` leaves the previous complete output or none, never a part.

The command runs in a subprocess and is sent SIGINT, SIGTERM or SIGKILL at a
random moment, or while it is writing ``regions.json`` (the driver slows
``os.fsync`` down so that the window between writing the temporary file and
renaming it is wide enough to aim at). Afterwards the output directory holds
either nothing, the previous file byte for byte, or a complete new one (valid,
with the regions of an uninterrupted run); SIGINT and SIGTERM leave no
temporary file behind, and one left by SIGKILL is removed by the next run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from exgrasp.formats.atomic import remove_stale_temporaries, write_atomic
from exgrasp.regions.file import load_regions

ARGS = ["regions", "builtin:octahedron-8-hard", "--object", "builtin:octahedron", "--task",
        "gravity", "--samples", "3000"]
FSYNC_DELAY_S = 0.4
DRIVER = f"""
import os, sys, time
_fsync = os.fsync
def slow_fsync(fd):
    time.sleep({FSYNC_DELAY_S})
    _fsync(fd)
os.fsync = slow_fsync
from exgrasp.cli import main
sys.argv[0] = "exgrasp"
main(sys.argv[1:])
"""


def command(slow: bool) -> list[str]:
    if slow:
        return [sys.executable, "-c", DRIVER]
    exe = Path(sys.executable).with_name("exgrasp")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "exgrasp.cli"]


def run(out: Path, seed: int, slow: bool = False, force: bool = True) -> subprocess.Popen:
    args = [*ARGS, "--seed", str(seed), "--out", str(out)] + (["--force"] if force else [])
    return subprocess.Popen([*command(slow), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def temporaries(out: Path) -> list[Path]:
    return sorted(out.glob(".regions.json.*.tmp")) if out.exists() else []


def content(path: Path) -> dict:
    """What must match between two complete outputs of one run: everything but timings."""
    doc = json.loads(path.read_text())
    load_regions(str(path))  # valid as a whole
    doc.pop("timings")
    return doc


@pytest.fixture(scope="module")
def references(tmp_path_factory) -> dict[int, dict]:
    """Complete outputs of uninterrupted runs, seeds 1 (the 'previous' output) and 2."""
    out = {}
    for seed in (1, 2):
        d = tmp_path_factory.mktemp(f"ref{seed}")
        proc = run(d, seed)
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        out[seed] = content(d / "regions.json")
    return out


def kill_at(proc: subprocess.Popen, sig: int, when: float) -> None:
    deadline = time.monotonic() + when
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)
    if proc.poll() is None:
        proc.send_signal(sig)


def kill_while_writing(proc: subprocess.Popen, out: Path, sig: int, delay: float) -> bool:
    """Send ``sig`` ``delay`` s after the temporary file appears; False if it never did."""
    while proc.poll() is None:
        if temporaries(out):
            time.sleep(delay)
            if proc.poll() is None:
                proc.send_signal(sig)
            return True
        time.sleep(0.002)
    return False


def check_outcome(proc: subprocess.Popen, out: Path, sig: int, previous: bytes | None,
                  references: dict[int, dict]) -> str:
    """Assert the directory holds nothing, the previous file or a complete new one."""
    _, err = proc.communicate(timeout=300)
    code = proc.returncode
    assert code in (0, -sig, {signal.SIGINT: 130, signal.SIGTERM: 143}.get(sig, -sig)), (code, err)
    if code in (130, 143):  # handled by exgrasp's main: one line, no traceback
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert err.startswith("exgrasp: error: ")
    target = out / "regions.json"
    visible = sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) if out.exists() else []
    assert set(visible) <= {"regions.json", *PICTURES}
    for name in set(visible) & set(PICTURES):
        PICTURES[name](out / name)  # each picture, if there, is complete
    if sig != signal.SIGKILL or code == 0:
        assert temporaries(out) == []
    if not target.exists():
        assert previous is None
        return "none"
    data = target.read_bytes()
    if previous is not None and data == previous:
        return "previous"
    assert content(target) == references[2]
    return "new"


SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGKILL]


def _complete_png(path: Path) -> None:
    from PIL import Image

    with Image.open(path) as im:
        im.load()


def _complete_glb(path: Path) -> None:
    data = path.read_bytes()
    assert data[:4] == b"glTF" and int.from_bytes(data[8:12], "little") == len(data)


PICTURES = {"regions.png": _complete_png, "regions.glb": _complete_glb}
"""Pictures ``exgrasp regions`` writes beside regions.json, each atomically too."""


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: signal.Signals(s).name)
@pytest.mark.parametrize("with_previous", [False, True], ids=["fresh", "over-previous"])
def test_killed_at_random_moments(sig, with_previous, references, tmp_path):
    rng = np.random.default_rng(int(sig) * 10 + with_previous)
    seen = set()
    for round_ in range(2):
        out = tmp_path / f"out{round_}"
        previous = None
        if with_previous:
            out.mkdir()
            write_atomic(out / "regions.json", json.dumps(references[1]))
            previous = (out / "regions.json").read_bytes()
        slow = round_ != 0
        proc = run(out, 2, slow=slow)
        kill_at(proc, sig, float(rng.uniform(0.05, 2.5)))
        seen.add(check_outcome(proc, out, sig, previous, references))
    assert seen <= {"none", "previous", "new"}


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_killed_while_writing(sig, references, tmp_path):
    rng = np.random.default_rng(100 + int(sig))
    out = tmp_path / "out"
    out.mkdir()
    write_atomic(out / "regions.json", json.dumps(references[1]))
    previous = (out / "regions.json").read_bytes()
    proc = run(out, 2, slow=True)
    assert kill_while_writing(proc, out, sig, float(rng.uniform(0.0, 0.8 * FSYNC_DELAY_S)))
    assert check_outcome(proc, out, sig, previous, references) == "previous"
    if sig == signal.SIGKILL:
        assert len(temporaries(out)) == 1  # the killed writer's; hidden, and cleaned up next:
    proc = run(out, 2)
    assert check_outcome(proc, out, sig, previous, references) == "new"
    assert temporaries(out) == []


def test_refuses_to_overwrite_without_force(references, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    write_atomic(out / "regions.json", json.dumps(references[1]))
    before = (out / "regions.json").read_bytes()
    proc = run(out, 2, force=False)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2
    assert err == f"exgrasp: error: --out {out}: regions.json already exists; pass --force to " \
                  "overwrite it\n"
    assert (out / "regions.json").read_bytes() == before


def test_stale_temporaries_of_live_processes_are_kept(tmp_path):
    target = tmp_path / "regions.json"
    live = tmp_path / f".regions.json.{os.getpid()}.abcd1234.tmp"
    live.write_text("{")
    dead_pid = 2**22 + 12345  # above the default pid_max: no such process
    dead = tmp_path / f".regions.json.{dead_pid}.abcd1234.tmp"
    dead.write_text("{")
    other = tmp_path / f".summary.json.{dead_pid}.abcd1234.tmp"
    other.write_text("{")
    assert remove_stale_temporaries(target) == [str(dead)]
    assert live.exists() and other.exists() and not dead.exists()


SWALLOWING_DRIVER = """
import os, signal, sys
import click
from exgrasp import cli

@cli.cli.command("swallow-test")
def swallow_test():
    # what trimesh does to a signal raised while it imports its optional modules
    try:
        os.kill(os.getpid(), signal.{sig})
    except BaseException as exc:
        raise ImportError("initialization failed") from exc

sys.argv[0] = "exgrasp"
cli.main(["swallow-test"])
"""


@pytest.mark.parametrize(("sig", "code", "word"), [("SIGTERM", 143, "terminated"),
                                                    ("SIGINT", 130, "interrupted")])
def test_signal_swallowed_by_a_library_is_still_reported(sig, code, word):
    """issue 11.1: a SIGTERM (or ^C) swallowed below the CLI and resurfacing as another
    exception is reported as the signal, never as an internal error (exit 70)."""
    proc = subprocess.run([sys.executable, "-c", SWALLOWING_DRIVER.format(sig=sig)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == code, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == f"exgrasp: error: {word}"


def test_resource_warnings_of_libraries_are_not_printed(monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """The cause of a flaky ``fresh-SIGTERM`` case: a SIGTERM landing while threadpoolctl
    read ``/proc/self/maps`` left that file to the garbage collector, whose ResourceWarning
    the CLI printed before ``terminated``. User-facing warnings still print."""
    import warnings

    from exgrasp import cli

    def fake_main(argv: object, error_type: object) -> None:
        message = "unclosed file <_io.BufferedReader name='/proc/self/maps'>"
        warnings.warn(message, ResourceWarning, stacklevel=1)
        warnings.warn("a user-facing warning", UserWarning, stacklevel=1)

    monkeypatch.setattr(cli, "_main", fake_main)
    with warnings.catch_warnings():
        cli.main([])
    err = capsys.readouterr().err
    assert "unclosed file" not in err
    assert "exgrasp: warning: a user-facing warning" in err


def test_quiet_of_an_earlier_call_does_not_leak_into_the_next(monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    """``main(["-q", ...])`` then ``main([...])`` in one process: the second one warns
    (the order dependence that made the test above fail under ``-n 2``)."""
    import warnings

    from exgrasp import cli

    with warnings.catch_warnings():
        with pytest.raises(SystemExit):
            cli.main(["-q", "objects", "--no-such-option"])

        def fake_main(argv: object, error_type: object) -> None:
            warnings.warn("a user-facing warning", UserWarning, stacklevel=1)

        monkeypatch.setattr(cli, "_main", fake_main)
        cli.main([])
    assert "exgrasp: warning: a user-facing warning" in capsys.readouterr().err

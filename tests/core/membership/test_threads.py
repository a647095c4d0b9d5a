"""The kernel's threads (core/membership/threads.py): how many, the pool, a forked child."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from exgrasp.core.membership import threads
from exgrasp.core.membership.threads import (
    ENV,
    kernel_threads,
    run_all,
    split_evenly,
    use_threads,
)
from exgrasp.errors import InputError


@pytest.mark.parametrize("n,parts", [(0, 2), (1, 2), (2, 2), (7, 2), (8, 3), (3, 5), (5, 1)])
def test_split_evenly_covers_the_range_in_near_equal_pieces(n, parts):
    got = split_evenly(n, parts)
    covered = [i for a, b in got for i in range(a, b)]
    assert covered == list(range(n))
    sizes = [b - a for a, b in got]
    assert len(got) == max(1, min(parts, n))
    assert max(sizes) - min(sizes) <= 1 and sizes == sorted(sizes, reverse=True)


def test_threads_from_the_environment_and_the_override(monkeypatch):
    monkeypatch.setenv(ENV, "3")
    assert kernel_threads() == 3
    with use_threads(1):
        assert kernel_threads() == 1
    assert kernel_threads() == 3
    monkeypatch.delenv(ENV)
    assert 1 <= kernel_threads() <= threads.MAX_THREADS
    with pytest.raises(ValueError, match="count >= 1"):
        with use_threads(0):
            pass


@pytest.mark.parametrize("text", ["0", "-2", "two", "1.5"])
def test_a_bad_thread_count_in_the_environment_names_the_variable_and_value(monkeypatch, text):
    monkeypatch.setenv(ENV, text)
    with pytest.raises(InputError) as err:
        kernel_threads()
    message = str(err.value)
    assert ENV in message and repr(text) in message and "\n" not in message


def test_run_all_returns_in_order_and_runs_the_others_on_other_threads():
    seen = []

    def call(k):
        def f():
            seen.append(threading.get_ident())
            return k * k
        return f

    assert run_all([call(k) for k in range(4)]) == [0, 1, 4, 9]
    assert threading.get_ident() in seen
    assert len(set(seen)) >= 2  # the first on this thread, the others on the pool's
    assert run_all([]) == [] and run_all([call(5)]) == [25]


def test_run_all_waits_for_every_call_before_it_raises():
    done = threading.Event()

    def slow():
        done.wait(5.0)
        return "late"

    def fail():
        done.set()  # lets the other call end only once this one has raised
        raise RuntimeError("first call failed")

    with pytest.raises(RuntimeError, match="first call failed"):
        run_all([fail, slow])
    assert done.is_set()

    def other():
        raise KeyError("second")

    with pytest.raises(KeyError, match="second"):
        run_all([lambda: 1, other])


def test_run_all_runs_here_what_a_shut_down_pool_does_not_take(monkeypatch):
    from concurrent.futures import Future

    class ClosingPool:  # takes one call, then refuses as a pool does at interpreter exit
        taken = 0

        def submit(self, call):
            if self.taken:
                raise RuntimeError("cannot schedule new futures after interpreter shutdown")
            self.taken += 1
            f = Future()
            f.set_result(call())
            return f

    monkeypatch.setattr(threads, "_pool", lambda workers: ClosingPool())
    runs = []

    def call(k):
        def f():
            runs.append(k)
            return 10 * k
        return f

    assert run_all([call(k) for k in range(4)]) == [0, 10, 20, 30]
    assert sorted(runs) == [0, 1, 2, 3]  # each call once


_FORK_SCRIPT = """
import os, signal, sys
from exgrasp.core.membership.threads import run_all
run_all([lambda: 0, lambda: 0])  # the pool exists (its thread idles), big enough for the child
pid = os.fork()
if pid == 0:  # the child: without the reset it would wait for a thread that was not forked
    signal.alarm(20)  # a hung child is killed, not left behind
    os._exit(0 if run_all([lambda: 1, lambda: 2]) == [1, 2] else 3)
_, status = os.waitpid(pid, 0)
sys.exit(os.waitstatus_to_exitcode(status))
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no os.fork on this platform")
def test_a_forked_child_gets_a_pool_of_its_own():
    """In a fresh interpreter (no test-runner threads at the fork): the parent's pool has an
    idle thread; a forked child's run_all still completes (it would hang on the parent's
    pool, whose thread the child does not have)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(threads.__file__).resolve().parents[3])]
        + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    try:
        out = subprocess.run([sys.executable, "-c", _FORK_SCRIPT], env=env, timeout=60,
                             capture_output=True, text=True)
    except subprocess.TimeoutExpired:
        pytest.fail("the forked child hung on the parent's pool")
    assert out.returncode == 0, out.stderr


def test_growth_views_write_through_to_the_whole():
    from exgrasp.core.membership.kernel import JointGrowth

    g = JointGrowth.empty(4, 10, 3, 6, 6, 5)
    part = g.rows(2, 4)
    part.members[:] = True
    part.counts[:] = 7
    assert g.members[2:].all() and not g.members[:2].any()
    assert np.array_equal(g.counts, [0, 0, 7, 7])

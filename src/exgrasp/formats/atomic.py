"""Atomic output files: write to a temporary, fsync, rename; clean up stale temporaries."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[^.]+\.tmp$")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's process
        return True
    except OSError:  # pragma: no cover - platform without signals
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike) -> list[str]:
    """Remove temporary files a killed :func:`write_atomic` left next to ``path``.

    Only files named ``.NAME.PID.XXXX.tmp`` for this ``NAME`` whose writing
    process ``PID`` no longer exists are removed. Returns their paths.
    """
    target = Path(path)
    removed = []
    if not target.parent.is_dir():
        return removed
    for entry in target.parent.iterdir():
        m = _TMP.match(entry.name)
        if not m or m.group("name") != target.name or _pid_alive(int(m.group("pid"))):
            continue
        try:
            entry.unlink()
            removed.append(str(entry))
        except FileNotFoundError:  # pragma: no cover - raced with another cleaner
            pass
    return removed


def current_umask() -> int:
    """The process's file-mode creation mask, read without changing it where possible.

    Linux reports it in ``/proc/self/status``; elsewhere it is read by setting
    and restoring it (``os.umask`` has no getter).
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):  # pragma: no cover - not Linux
        pass
    mask = os.umask(0o077)  # pragma: no cover - not Linux
    os.umask(mask)  # pragma: no cover
    return mask  # pragma: no cover


def write_atomic(path: str | os.PathLike, text: str | bytes) -> None:
    """Write a file so that readers see the old content or the new, never a part.

    The data goes to a temporary file ``.NAME.PID.XXXX.tmp`` in the same
    directory, is flushed and fsync'ed, then renamed over ``path`` (atomic on
    POSIX), and the directory is fsync'ed. On an exception (``KeyboardInterrupt``
    and ``SystemExit`` included) the temporary file is removed; one left by a
    ``kill -9`` is removed by the next write to the same path. The file gets
    the mode an ordinary ``open(path, "w")`` would give it, ``0o666`` less the
    umask (``mkstemp`` alone would leave ``0o600``).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target)
    data = text.encode("utf-8") if isinstance(text, str) else text
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp",
                               dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), 0o666 & ~current_umask())
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    dir_fd = os.open(target.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)

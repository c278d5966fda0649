"""One sweep at a time per results directory: a lock file held for the whole sweep.

:func:`sweep_lock` takes ``DIR/.sweep.lock`` with an exclusive ``flock`` (the kernel drops it when the
holder exits, however it exits: a SIGKILLed sweep leaves the file but not the lock) and writes the
holder's pid, host and start time into it. A second sweep on the same directory is refused with one
line naming the lock file and that holder (:class:`~irs_lib.core.errors.SweepLockedError`); a lock file
whose holder is gone is taken over, and the previous holder is reported. On a network file system the
lock is as good as its ``flock`` (NFS v4 and Lustre forward it to the server); where the file system
refuses locks the sweep stops and says so rather than run unguarded.

Only the sweep's own process holds the lock; its workers (local processes or a Dask cluster) write the
points under it. Local workers are forked from the sweep's process (:func:`irs_lib.pipeline.reuse.make_executor`)
and would inherit the lock's descriptor, and with it the lock, past the sweep's own end: a forked child
closes every lock descriptor this process holds (``os.register_at_fork``), so the lock still ends with
the sweep's process.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from irs_lib.core.errors import DiskFullError, SweepLockedError

SWEEP_LOCK_FILE = ".sweep.lock"
_held: set[int] = set()          # descriptors of the locks this process holds


def _close_in_child() -> None:
    """In a forked child: close the inherited lock descriptors (the parent's stay open and locked)."""
    for fd in _held:
        try:
            os.close(fd)
        except OSError:
            pass
    _held.clear()


os.register_at_fork(after_in_child=_close_in_child)


def _holder_text(fd: int) -> str:
    """What the lock file says about its holder ("pid 123 on host, since ..."), or a placeholder."""
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 4096)
    try:
        h = json.loads(raw)
        return f"pid {int(h['pid'])} on {h['host']}, since {h['since']}"
    except (ValueError, KeyError, TypeError):
        return "a holder that has not written its pid yet" if not raw else "an unreadable holder record"


def _open_locked(path: Path) -> tuple[int, str]:
    """(fd holding an exclusive flock on ``path``, what the file said before: its previous holder or "")."""
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise DiskFullError(f"{path}: no space left on device for the sweep's lock file") from None
            raise
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder_text(fd)
            os.close(fd)
            raise SweepLockedError(f"{path}: another sweep is writing this directory ({holder}); wait for it, "
                                   "or stop it first") from None
        except OSError as exc:
            os.close(fd)
            raise SweepLockedError(f"{path}: this file system refuses file locks ({exc.strerror}); a sweep "
                                   "needs them to keep two sweeps from writing one directory") from None
        # the holder before us may have removed the file after we opened it: lock the file on disk, not a ghost
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            previous = _holder_text(fd) if os.fstat(fd).st_size else ""
            return fd, previous
        os.close(fd)


@contextmanager
def sweep_lock(folder: str | Path, *, announce=print) -> Iterator[Path]:
    """Hold ``folder/.sweep.lock`` while the block runs (the folder must exist); yields the lock's path.

    Raises SweepLockedError naming the lock and its holder when another process holds it. A lock file
    left by a holder that is gone (killed, or its machine lost) is taken over and ``announce`` is called
    with one line naming that holder. The file is removed when the block ends."""
    path = Path(folder) / SWEEP_LOCK_FILE
    fd, previous = _open_locked(path)
    _held.add(fd)
    try:
        if previous:
            announce(f"{path}: taking over the lock of a sweep that is gone ({previous})")
        record = {"pid": os.getpid(), "host": socket.gethostname(),
                  "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        try:
            os.write(fd, json.dumps(record).encode())
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise DiskFullError(f"{path}: no space left on device for the sweep's lock file") from None
            raise
        yield path
    finally:
        try:
            path.unlink(missing_ok=True)     # while still locked: a waiting sweep then finds no holder
        finally:
            _held.discard(fd)
            os.close(fd)

"""One run at a time per output folder: an OS lock on ``DIR/.lock``.

``fcntl.flock`` belongs to the open file, so the kernel drops it when the process
ends however it ends (SIGKILL, a crash, a lost node): a lock is never stale, and
``--resume`` after a kill finds the folder free. The file stays (removing it would let
a waiting process lock a file that a newcomer then recreates); it holds the pid, host
and start time of the last holder, for the message a second run gets.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
from pathlib import Path

from cpgjax.errors import JobError

LOCK = ".lock"
_SIZE = 256  # bytes of the record, padded with spaces


def _holder(fd: int) -> str:
    """Who holds the lock, from the file it wrote (it may be mid-write: say what we can)."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
        return f"pid {int(info['pid'])} on host {info['host']}, started {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not said which"


@contextlib.contextmanager
def hold(folder: str | Path):
    """Lock ``folder`` (created if missing) until the block ends, or raise
    :class:`~cpgjax.errors.JobError` naming the folder and the process holding it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise JobError(f"{folder}: another run is writing to this folder ({_holder(fd)}); "
                           "wait for it to end, or choose another --out") from None
        stamp = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
        data = json.dumps({"pid": os.getpid(), "host": socket.gethostname()[:100], "started": stamp}).encode()
        # One fixed-size write(2) over the previous holder's: the file is always one whole record.
        os.pwrite(fd, data.ljust(_SIZE - 1) + b"\n", 0)
        yield path
    finally:
        os.close(fd)  # releases the lock

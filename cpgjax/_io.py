"""Atomic file writes: a file is either its old self or wholly the new one.

Each write goes to a temporary file beside the target (same folder, so the rename stays
on one file system), is flushed and fsynced, then renamed over the target. The file
gets the permissions a plain ``open(path, "w")`` would give: a file that exists keeps
its mode; a new one gets 0o666 less the umask (0644 under the usual 022), because the
temporary file is created with mode 0o666 and the kernel applies the umask (and a
folder's default ACL) at creation. ``tempfile.mkstemp`` would make every output 0600,
unreadable to a colleague or a web server on a shared machine.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

_TRIES = 100


def _exclusive_name(path: Path, suffix: str, make) -> tuple[object, Path]:
    """``make(candidate)`` on a fresh hidden name beside ``path``; retried on a collision."""
    for _ in range(_TRIES):
        candidate = path.with_name(f".{path.name}.{secrets.token_hex(4)}{suffix}")
        try:
            return make(candidate), candidate
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path}")


def _keep_mode(path: Path, set_mode) -> None:
    """An existing target's permission bits, as a plain overwrite would keep them."""
    try:
        set_mode(stat.S_IMODE(os.stat(path).st_mode))
    except FileNotFoundError:
        pass


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    fd, tmp = _exclusive_name(path, ".tmp", lambda p: os.open(p, flags, 0o666))
    try:
        with os.fdopen(fd, "wb") as f:
            _keep_mode(path, lambda mode: os.fchmod(f.fileno(), mode))
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def temporary_folder(path: Path, suffix: str = ".tmp") -> Path:
    """A new empty folder beside ``path``, to be filled and renamed onto it: mode 0o777
    less the umask, or ``path``'s own mode if it exists (``tempfile.mkdtemp`` gives 0700)."""
    path = Path(path)
    _, tmp = _exclusive_name(path, suffix, lambda p: os.mkdir(p, 0o777))
    _keep_mode(path, lambda mode: os.chmod(tmp, mode))
    return tmp

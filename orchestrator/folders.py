"""Output folders shared by every command: which process is alive, whether a path can become a
folder, and one cosim process at a time per folder (an exclusive lock held while it is in use)."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from orchestrator.errors import InputError

LOCK_NAME = ".cosim-lock"


def process_alive(pid: int) -> bool:
    """Whether process `pid` exists (one of another user counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def refuse_unusable_folder(path: Path, option: str) -> None:
    """InputError unless `path` is a folder or can become one: not a symbolic link, not a file, and
    not under a file. `option` names the command-line option that gave it."""
    if path.is_symlink():
        raise InputError(f"{option} {path}: is a symbolic link; give the folder itself")
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is not a folder")
    blocking = next((a for a in path.parents if a.exists() or a.is_symlink()), None)
    if blocking is not None and not blocking.is_dir():
        raise InputError(f"{option} {path}: cannot make the folder there ({blocking} is not a folder)")
    if blocking is not None and not os.access(blocking, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: cannot make the folder there ({blocking} is not writable)")


class FolderLock:
    """An flock on FOLDER/.cosim-lock for this process's lifetime (or until `release`); InputError
    when another process holds it. The lock file holds the owner's process id, for the message."""

    def __init__(self, folder: Path, what: str) -> None:
        self.path = Path(folder) / LOCK_NAME
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(self.fd, 32).decode(errors="replace").strip() or "?"
            os.close(self.fd)
            raise InputError(f"{what} {folder}: another cosim process ({owner}) is using this folder; "
                             "wait for it to end") from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"{os.getpid()}\n".encode())

    def release(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

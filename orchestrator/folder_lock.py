"""One cosim process at a time per output folder: an exclusive lock held while the folder is in use."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from orchestrator.errors import InputError

LOCK_NAME = ".cosim-lock"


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

"""Ctrl-C during a run: a flag the masters' progress callback reads, so the compiled loop (which
Python cannot interrupt) stops within one callback interval and the partial series is kept."""

from __future__ import annotations

import signal
import threading
from types import FrameType


class InterruptFlag:
    """`with InterruptFlag() as flag: ...`: SIGINT sets `flag.requested` instead of raising; a second
    Ctrl-C raises KeyboardInterrupt as usual. Off the main thread it does nothing."""

    def __init__(self) -> None:
        self.requested = False
        self._previous = None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> "InterruptFlag":
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)

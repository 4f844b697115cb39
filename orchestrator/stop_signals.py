"""Stop requests during a command: Ctrl-C (SIGINT), and SIGTERM and SIGHUP, which a batch system or a
closed terminal sends. During a run they set a flag the masters' progress callback reads, so the
compiled loop (which Python cannot interrupt) stops within one callback interval and the partial
series is kept. Outside a run they end the command as Ctrl-C does (`Interrupted`)."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from types import FrameType
from typing import Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)  # each asks a run to stop and keep its series


def obeyed(signum: int) -> bool:
    """Whether this process acts on `signum`: Ctrl-C and SIGTERM always (a Ctrl-C typed at the
    terminal cosim runs in, a batch system's stop), even when the parent started cosim with them
    ignored (a shell script's `&`); SIGHUP unless it is ignored (`nohup`)."""
    return signum != signal.SIGHUP or signal.getsignal(signum) is not signal.SIG_IGN


def describe(signum: int) -> str:
    """'Ctrl-C' for SIGINT, else the signal's name."""
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


class Interrupted(KeyboardInterrupt):
    """A stop signal outside a run (or a second one during it); `signum` says which."""

    def __init__(self, signum: int = signal.SIGINT, detail: str = "") -> None:
        super().__init__(detail)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class CommandState:
    """`finished`: the command's work is done and said; a stop signal from then on is ignored. Set it
    with one attribute store (`command.finished = True`): no Python code runs between the end of
    the work and the store, so there is no moment in which the handler could still raise."""

    finished = False


command = CommandState()


def raise_interrupted(signum: int, frame: FrameType | None) -> None:
    if not command.finished:
        raise Interrupted(signum)


def end_command_on_stop_signals() -> None:
    """Ctrl-C, SIGTERM and SIGHUP (see `obeyed`) end the command alike (cleanup runs, one line, exit
    128 + signal) until `command.finished`; then they are ignored."""
    command.finished = False
    if threading.current_thread() is threading.main_thread():
        for signum in STOP_SIGNALS:
            if obeyed(signum) and signal.getsignal(signum) in (signal.SIG_DFL, signal.SIG_IGN,
                                                                signal.default_int_handler, None):
                signal.signal(signum, raise_interrupted)


class InterruptFlag:
    """`with InterruptFlag() as flag: ...`: a stop signal sets `flag.requested` (and `flag.signum`)
    instead of raising; a second one raises `Interrupted` as usual. Off the main thread it does nothing."""

    def __init__(self) -> None:
        self.requested = False
        self.signum = signal.SIGINT
        self._previous: dict[int, object] = {}

    @property
    def description(self) -> str:
        return describe(self.signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise Interrupted(signum)
        self.requested, self.signum = True, signum

    def __enter__(self) -> "InterruptFlag":
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in STOP_SIGNALS if obeyed(s)}
        return self

    def __exit__(self, *exc: object) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)


@contextmanager
def stop_signals_held() -> Iterator[None]:
    """Stop signals blocked for the duration (the kernel keeps them pending): this process acts on
    one when the block ends, not in the middle of what it does meanwhile, and a process it starts
    meanwhile inherits the block (it must unblock them itself: `release_stop_signals`)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def release_stop_signals() -> None:
    """In a process started under `stop_signals_held`: unblock them (set their handlers first)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)

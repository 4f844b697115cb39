"""FMI 2.0 callback functions that collect each FMU instance's log messages in its own log, so an
error can be reported with what that FMU said about it.

The variadic logger is a small C function (`logger_proxy.c`) that formats the message and passes it
to one Python receiver; the componentEnvironment pointer says which `MessageLog` it belongs to.
"""

from __future__ import annotations

import itertools
import threading
import weakref
from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p, cast
from pathlib import Path

from fmpy import fmi2

from orchestrator.fmu.c_helpers import load_helper

STATUS_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
_Receiver = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
_logs: "weakref.WeakValueDictionary[int, MessageLog]" = weakref.WeakValueDictionary()
_ids = itertools.count(1)
_lock = threading.Lock()
_proxy_address: int | None = None


def _receive(environment, instance, status, category, message) -> None:  # noqa: ANN001 (ctypes)
    log = _logs.get(environment or 0)
    if log is not None:
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        log.messages.append((label, message.decode("utf-8", "replace") if message else ""))


_receiver = _Receiver(_receive)  # module-level: lives as long as the process


def _proxy() -> int:
    global _proxy_address
    with _lock:
        if _proxy_address is None:
            library = load_helper(Path(__file__).with_name("logger_proxy.c"))
            library.cosim_set_log_receiver.argtypes = [_Receiver]
            library.cosim_set_log_receiver(_receiver)
            _proxy_address = cast(library.cosim_log, c_void_p).value
    return _proxy_address


class MessageLog:
    """The log of one FMU instance; pass `callbacks` to fmi2Instantiate (keep this object alive)."""

    def __init__(self) -> None:
        self.messages: list[tuple[str, str]] = []  # (status label, message)
        self.id = next(_ids)
        _logs[self.id] = self
        self.callbacks = fmi2.fmi2CallbackFunctions()
        self.callbacks.logger = cast(_proxy(), fmi2.fmi2CallbackLoggerTYPE)
        self.callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        self.callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        self.callbacks.componentEnvironment = c_void_p(self.id)

    def errors(self) -> list[str]:
        return [m for label, m in self.messages if label in ("ERROR", "FATAL")]

    def last_error(self) -> str:
        errors = self.errors()
        return errors[-1] if errors else "(the FMU logged no message)"

"""FMI 2.0 callback functions that collect an FMU's log messages instead of printing them, so an
error can be reported with what the FMU said about it."""

from __future__ import annotations

from ctypes import byref

from fmpy import fmi2
from fmpy.logging import addLoggerProxy

STATUS_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


class MessageLog:
    """Owns the ctypes callback structure (keep this object alive as long as the FMU instance)."""

    def __init__(self) -> None:
        self.messages: list[tuple[str, str]] = []  # (status label, message)
        self._logger = fmi2.fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2.fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        self.callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        addLoggerProxy(byref(self.callbacks))

    def _log(self, env, instance_name, status, category, message) -> None:  # noqa: ANN001 (ctypes)
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        self.messages.append((label, message.decode("utf-8", "replace") if message else ""))

    def errors(self) -> list[str]:
        return [m for label, m in self.messages if label in ("ERROR", "FATAL")]

    def last_error(self) -> str:
        errors = self.errors()
        return errors[-1] if errors else "(the FMU logged no message)"

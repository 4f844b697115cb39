"""The outcome of one co-simulation run: recorded signals, status and timings; why a run ended early."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING

import numpy as np

from orchestrator.master.strings import BYTES_PER_ENTRY, StringTable

if TYPE_CHECKING:
    import pandas as pd

    from orchestrator.master.loaded import LoadedSystem
    from orchestrator.system import System


@dataclass
class RunResult:
    columns: list[str]  # 'component.variable'
    time: np.ndarray  # s, one per recorded row
    values: np.ndarray  # rows x columns
    status: str = "ok"  # ok | terminated (an FMU ended the simulation) | failed | cancelled | interrupted
    reason: str = ""
    failure_time: float | None = None
    steps: int = 0
    loop_seconds: float = 0.0  # wall time of the stepping loop
    # The call timer times the FMU calls on a sample of the steps (the compiled master; every step in
    # the reference master) and scales the sums to all steps; this is the sampled steps' own duration
    # scaled alike (what the call times are a share of). None: not measured, the share is of loop_seconds.
    timed_loop_seconds: float | None = None
    step_seconds: dict[str, float] = field(default_factory=dict)  # per component, inside fmi2DoStep
    call_seconds: dict[str, float] = field(default_factory=dict)  # per component, set + step + get
    loop_started: float | None = None  # time.time() when the first step began (the FMUs set up)
    types: list[str] = field(default_factory=list)  # FMI type of each column (empty: all Real)
    strings: list[str] = field(default_factory=list)  # the String entries that String columns number

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def completed(self) -> bool:
        """The run ended normally: at the stop time, or earlier because an FMU ended the simulation."""
        return self.status in ("ok", "terminated")

    def frame(self) -> pd.DataFrame:
        """A DataFrame with a `time` column and one column per recorded signal, each of its type:
        float64 (Real), int32 (Integer, Enumeration), bool (Boolean) or str (String)."""
        import pandas as pd

        if all(kind == "Real" for kind in self.types):
            return pd.DataFrame(np.column_stack([self.time, self.values]), columns=["time", *self.columns])
        return pd.DataFrame({"time": self.time, **{name: self.signal(name) for name in self.columns}})

    def signal(self, name: str) -> np.ndarray:
        """The series of one column, of its type (see `frame`)."""
        k = self.columns.index(name)
        return typed_series(self.values[:, k], self.types[k] if self.types else "Real", self.strings)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.loop_seconds if self.loop_seconds > 0 else float("nan")

    @property
    def timed_seconds(self) -> float:
        """The loop time the per-component times are shares of (s)."""
        return self.loop_seconds if self.timed_loop_seconds is None else self.timed_loop_seconds

    @property
    def orchestration_share(self) -> float:
        """Share of the loop's wall time spent outside FMU calls (gathering, recording, checks)."""
        inside = sum(self.call_seconds.values())
        return 1.0 - inside / self.timed_seconds if self.timed_seconds > 0 else float("nan")


def typed_series(values: np.ndarray, kind: str, strings: list[str]) -> np.ndarray:
    """A recorded float64 column as its FMI type: Integer and Enumeration as int32, Boolean as bool,
    String as the text of the entries it numbers (`RecordBuffers`)."""
    if kind in ("Integer", "Enumeration"):
        return values.astype(np.int32)
    if kind == "Boolean":
        return values != 0.0
    if kind == "String":
        return np.array(strings, dtype=object)[values.astype(np.int64)] if len(values) else np.array([], dtype=object)
    return values


class Failure(IntEnum):
    """Why a run ended early: the enum `Failure` of native_loop.c, whose names and values are
    checked against these when the compiled master loads."""

    NONE = 0
    FMU_ERROR = 1  # an FMU call returned fmi2Discard or worse
    NOT_FINITE = 2  # a signal became NaN or infinite
    LIMIT_LEFT = 3  # a signal left its configured limits
    CANCELLED = 4  # the progress callback asked to stop
    TERMINATED = 5  # an FMU ended the simulation: fmi2Discard from fmi2DoStep, fmi2Terminated true
    STRINGS_FULL = 6  # a String output's new value found no room in the run's string table
    LOOP_UNCONVERGED = 7  # an algebraic loop did not converge within experiment.loop_iterations


FMI2_DISCARD, FMI2_ERROR = 2, 3  # fmi2Status values


@dataclass
class Outcome:
    """How a run ended, as both masters report it (the struct `Outcome` of native_loop.c)."""

    steps_done: int = 0
    failure: Failure = Failure.NONE
    failed_component: int = -1  # for FMU_ERROR and TERMINATED
    fmi_status: int = FMI2_ERROR  # the fmi2Status of the failed call (fmi2Discard or worse), for FMU_ERROR
    failed_signal: int = -1  # buffer slot, for NOT_FINITE and LIMIT_LEFT
    failure_time: float = float("nan")  # s


def failure_reason(kind: Failure, component: str | None, signal: str | None, time: float, detail: str = "",
                   fmi_status: int = FMI2_ERROR) -> str:
    """The one wording of a failure, used by both masters."""
    if kind == Failure.FMU_ERROR and fmi_status == FMI2_DISCARD:
        return (f"{component} refused the step from t = {time:.6g} s with fmi2Discard and did not end the "
                f"simulation (fmi2Terminated false): {detail}")
    if kind == Failure.FMU_ERROR:
        return f"{component} returned an error at t = {time:.6g} s: {detail}"
    if kind == Failure.NOT_FINITE:
        return f"{signal} is not finite at t = {time:.6g} s (the simulation diverged)"
    if kind == Failure.LIMIT_LEFT:
        return f"{signal} left its limits {detail} at t = {time:.6g} s"
    if kind == Failure.CANCELLED:
        return f"cancelled at t = {time:.6g} s"
    if kind == Failure.STRINGS_FULL:
        return (f"{signal}: no room for another String value at t = {time:.6g} s (the run keeps about "
                f"{BYTES_PER_ENTRY} bytes per String output and step; record fewer String signals or shorten the run)")
    if kind == Failure.TERMINATED:
        return f"{component} ended the simulation at t = {time:.6g} s (fmi2Terminated)"
    if kind == Failure.LOOP_UNCONVERGED:
        return (f"the algebraic loop of {detail} did not converge in the step from t = {time:.6g} s: {signal} "
                "still changed after experiment.loop_iterations exchanges (raise it or experiment.loop_tolerance, "
                "or tear the loop: experiment.algebraic_loops: tear)")
    return ""


# The FMU calls `RecordBuffers.where[2]` names (an index into this tuple): what a component was doing
# when its process died. The masters' loops write only the component and the time: STEPPING.
FMU_CALLS = ("fmi2Set*/fmi2DoStep/fmi2Get*", "loading its shared library", "fmi2Instantiate",
             "fmi2SetupExperiment", "fmi2Set* of a parameter", "fmi2EnterInitializationMode", "fmi2SetReal",
             "fmi2GetReal", "fmi2ExitInitializationMode", "fmi2Reset", "fmi2Terminate", "fmi2FreeInstance",
             "fmi2GetInteger/fmi2GetBoolean/fmi2GetString", "fmi2SetInteger/fmi2SetBoolean/fmi2SetString")
STEPPING = 0
CLOSING_CALLS = ("fmi2Terminate", "fmi2FreeInstance")  # after the run; every other call but STEPPING is set-up
NO_COMPONENT = -1.0
WHERE_SIZE = 3  # component, time, call


def new_crash_location() -> np.ndarray:
    """A `RecordBuffers.where` of its own: [component, time (s), call], no call under way."""
    return np.array([NO_COMPONENT, np.nan, STEPPING])


@dataclass
class RecordBuffers:
    """Where a master records: `record` (rows x signals, float64: a Real as it is, an Integer,
    Enumeration or Boolean as its exact value, a String as its entry in `strings`), `record_time`
    (rows, NaN until written), `where` ([component index, time in s, call] of the FMU call under way
    or last begun: the component -1 while none is, the call an index into FMU_CALLS; the loaded
    system marks its set-up calls there, the masters' loops their steps) and `strings` (the run's
    String values)."""

    record: np.ndarray
    record_time: np.ndarray
    where: np.ndarray
    strings: StringTable

    @staticmethod
    def shape(system) -> tuple[int, int]:  # noqa: ANN001 (System)
        from orchestrator.master.loaded import steps_of

        n_steps, _ = steps_of(system.config.experiment)
        return n_steps // system.config.record.decimation + 2, max(len(system.recorded), 1)

    @staticmethod
    def _string_capacity(system) -> tuple[int, int]:  # noqa: ANN001
        from orchestrator.master.loaded import steps_of

        n_steps, _ = steps_of(system.config.experiment)
        return StringTable.capacity(len(system.string_outputs()), n_steps)

    @classmethod
    def _parts(cls, system) -> list[tuple[str, type, int]]:  # noqa: ANN001
        rows, columns = cls.shape(system)
        entries, text = cls._string_capacity(system)
        return [("record", np.float64, rows * columns), ("record_time", np.float64, rows),
                ("where", np.float64, WHERE_SIZE), ("used", np.int64, 2), ("offset", np.int64, entries),
                ("text", np.uint8, -(-text // 8) * 8)]

    @classmethod
    def size(cls, system) -> int:  # noqa: ANN001
        """Bytes of memory the buffers of `system`'s run take."""
        return sum(np.dtype(dtype).itemsize * n for _, dtype, n in cls._parts(system))

    @classmethod
    def allocate(cls, system, memory=None) -> "RecordBuffers":  # noqa: ANN001
        """Buffers for `system`'s run, in `memory` (a writable buffer of at least `size(system)` bytes,
        e.g. shared with another process) if given."""
        memory = np.zeros(cls.size(system), dtype=np.uint8) if memory is None else memory
        views, start = {}, 0
        for name, dtype, n in cls._parts(system):
            views[name] = np.frombuffer(memory, dtype=dtype, count=n, offset=start)
            start += np.dtype(dtype).itemsize * n
        rows, columns = cls.shape(system)
        buffers = cls(views["record"].reshape(rows, columns), views["record_time"], views["where"],
                      StringTable(views["used"], views["offset"], views["text"]))
        buffers.record_time[:] = np.nan
        buffers.where[:] = new_crash_location()
        return buffers


def ending(outcome: Outcome, loaded: LoadedSystem, buffer: np.ndarray) -> tuple[str, str]:
    """Status and reason of a run that ended with `outcome`, `buffer` holding the signals then."""
    if outcome.failure == Failure.NONE:
        return "ok", ""
    layout = loaded.layout
    component = signal = None
    detail = ""
    if outcome.failure in (Failure.FMU_ERROR, Failure.TERMINATED):
        component = loaded.system.components[outcome.failed_component].name
    if outcome.failure == Failure.FMU_ERROR:
        detail = loaded.last_error(outcome.failed_component)
    elif outcome.failure in (Failure.NOT_FINITE, Failure.LIMIT_LEFT, Failure.STRINGS_FULL, Failure.LOOP_UNCONVERGED):
        signal = layout.slots[outcome.failed_signal]
    if outcome.failure == Failure.LOOP_UNCONVERGED:
        detail = ", ".join(loaded.system.components[k].name for k in loaded.system.loop_members)
    if outcome.failure == Failure.LIMIT_LEFT:
        k = layout.limit_slots.index(outcome.failed_signal)
        detail = f"[{layout.limit_low[k]:g}, {layout.limit_high[k]:g}] (value {buffer[outcome.failed_signal]:.6g})"
    status = {Failure.CANCELLED: "cancelled", Failure.TERMINATED: "terminated"}.get(outcome.failure, "failed")
    return status, failure_reason(outcome.failure, component, signal, outcome.failure_time, detail, outcome.fmi_status)


def recorded_result(system: "System", buffers: RecordBuffers | None, rows: int, **fields) -> RunResult:
    """A RunResult of the first `rows` rows `buffers` recorded for `system` (none: no rows), with
    `fields` (status, timings, ...)."""
    columns = [s.name for s in system.recorded]
    if buffers is None:
        return RunResult(columns=columns, time=np.empty(0), values=np.empty((0, len(columns))),
                         types=[s.type for s in system.recorded], **fields)
    return RunResult(columns=columns, time=buffers.record_time[:rows].copy(),
                     values=buffers.record[:rows, : len(columns)].copy(), types=[s.type for s in system.recorded],
                     strings=buffers.strings.values(), **fields)


def finish(result: RunResult, outcome: Outcome, loaded: "LoadedSystem", buffer: np.ndarray) -> RunResult:
    """`result` with the status, reason and failure time of a run that ended with `outcome`."""
    result.status, result.reason = ending(outcome, loaded, buffer)
    if outcome.failure:
        result.failure_time = outcome.failure_time
    return result

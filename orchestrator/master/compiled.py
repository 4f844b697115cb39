"""The compiled master: `native_loop.c`, built once with the system C compiler and called with ctypes.

Python prepares the tables (component handles, the FMUs' own fmi2Set* / fmi2DoStep / fmi2Get*
function pointers, buffer slots, each observer's settings) and makes one call that runs the whole
experiment in C. Every struct is mirrored here with ctypes; loading the library checks the mirrors
against the library's own layout version and struct sizes, and `Failure` against its failure names.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, c_char_p, c_double, c_int, c_int64, c_long, c_size_t, c_uint, c_void_p
from pathlib import Path
from typing import Callable

import numpy as np

from orchestrator.errors import BuildError
from orchestrator.fmu.c_helpers import load_helper
from orchestrator.master.loaded import TYPED, LoadedSystem, steps_of
from orchestrator.master.result import Failure, RecordBuffers, RunResult, finish, recorded_result
from orchestrator.master.result import Outcome as RunOutcome

SOURCE = Path(__file__).with_name("native_loop.c")
LAYOUT_VERSION = 5  # LAYOUT_VERSION of native_loop.c: the structs below mirror its structs
ProgressCallback = ctypes.CFUNCTYPE(c_int, c_long, c_long)


class TypedPorts(ctypes.Structure):
    _fields_ = [("n", c_int), ("vr", POINTER(c_uint)), ("slot", POINTER(c_int)), ("values", c_void_p)]


class StringTable(ctypes.Structure):
    _fields_ = [
        ("capacity", c_int64),
        ("text_capacity", c_int64),
        ("used", POINTER(c_int64)),
        ("offset", POINTER(c_int64)),
        ("text", c_void_p),
    ]


class LoopComponent(ctypes.Structure):
    _fields_ = [
        ("component", c_void_p),
        ("set_real", c_void_p),
        ("get_real", c_void_p),
        ("do_step", c_void_p),
        ("get_boolean_status", c_void_p),
        ("n_inputs", c_int),
        ("input_vr", POINTER(c_uint)),
        ("input_source", POINTER(c_int)),
        ("input_stale", POINTER(c_int)),
        ("input_factor", POINTER(c_double)),
        ("input_offset", POINTER(c_double)),
        ("input_values", POINTER(c_double)),
        ("n_outputs", c_int),
        ("output_vr", POINTER(c_uint)),
        ("output_offset", c_int),
        ("typed", c_int),
        ("set_integer", c_void_p),
        ("get_integer", c_void_p),
        ("set_boolean", c_void_p),
        ("get_boolean", c_void_p),
        ("set_string", c_void_p),
        ("get_string", c_void_p),
        ("integer_inputs", TypedPorts),
        ("boolean_inputs", TypedPorts),
        ("string_inputs", TypedPorts),
        ("integer_outputs", TypedPorts),
        ("boolean_outputs", TypedPorts),
        ("string_outputs", TypedPorts),
    ]


class InputTable(ctypes.Structure):
    _fields_ = [
        ("n_columns", c_int),
        ("slot", POINTER(c_int)),
        ("linear", POINTER(c_int)),
        ("n_rows", c_long),
        ("time", POINTER(c_double)),
        ("values", POINTER(c_double)),
        ("next_row", c_long),
    ]


class Stepping(ctypes.Structure):
    _fields_ = [
        ("n_components", c_int),
        ("components", POINTER(LoopComponent)),
        ("order", POINTER(c_int)),
        ("jacobi", c_int),
        ("extrapolation", c_int),
        ("accumulate_time", c_int),
        ("start", c_double),
        ("step", c_double),
        ("n_steps", c_long),
        ("n_buffer", c_int),
        ("buffer", POINTER(c_double)),
        ("at_step_start", POINTER(c_double)),
        ("at_previous_step", POINTER(c_double)),
        ("inputs", POINTER(InputTable)),
        ("strings", POINTER(StringTable)),
        ("n_loop_members", c_int),
        ("loop_members", POINTER(c_int)),
        ("loop_iterations", c_int),
        ("loop_tolerance", c_double),
        ("loop_scratch", POINTER(c_double)),
    ]


class Outcome(ctypes.Structure):
    _fields_ = [
        ("steps_done", c_long),
        ("failure", c_int),
        ("failed_component", c_int),
        ("fmi_status", c_int),
        ("failed_signal", c_int),
        ("failure_time", c_double),
        ("loop_seconds", c_double),
    ]


class CrashLocation(ctypes.Structure):
    _fields_ = [("where", POINTER(c_double))]


class CallTimer(ctypes.Structure):
    _fields_ = [
        ("every", c_int),
        ("step_seconds", POINTER(c_double)),
        ("call_seconds", POINTER(c_double)),
        ("timed_loop_seconds", c_double),
        ("n_components", c_int),  # from here on: the C side's working state
        ("steps_begun", c_long),
        ("timed_steps", c_long),
        ("timing", c_int),
        ("step_started", c_double),
        ("call_started", c_double),
        ("do_step_started", c_double),
    ]


class LimitChecker(ctypes.Structure):
    _fields_ = [
        ("n_limits", c_int),
        ("slot", POINTER(c_int)),
        ("low", POINTER(c_double)),
        ("high", POINTER(c_double)),
    ]


class Progress(ctypes.Structure):
    _fields_ = [("callback", ProgressCallback), ("every", c_long)]


class Recorder(ctypes.Structure):
    _fields_ = [
        ("n_signals", c_int),
        ("slot", POINTER(c_int)),
        ("decimation", c_int),
        ("rows", POINTER(c_double)),
        ("time", POINTER(c_double)),
        ("rows_written", c_long),
    ]


class LoopRun(ctypes.Structure):
    _fields_ = [
        ("stepping", Stepping),
        ("inputs", InputTable),
        ("strings", StringTable),
        ("crash_location", CrashLocation),
        ("call_timer", CallTimer),
        ("limit_checker", LimitChecker),
        ("progress", Progress),
        ("recorder", Recorder),
        ("outcome", Outcome),
    ]


MIRRORS = (LoopComponent, InputTable, Stepping, Outcome, CrashLocation, CallTimer, LimitChecker, Progress, Recorder,
           LoopRun, StringTable, TypedPorts)
# The call timer times every TIMED_EVERY-th step: four clock reads per component and step cost
# about 0.3 us of a 10 us step, and the steps are alike.
TIMED_EVERY = 16

_library: ctypes.CDLL | None = None


def load_library() -> ctypes.CDLL:
    """The compiled loop, its structs and failure names checked against the mirrors here."""
    global _library
    if _library is None:
        library = load_helper(SOURCE)
        library.cosim_loop_run.argtypes = [POINTER(LoopRun)]
        library.cosim_loop_run.restype = c_int
        library.cosim_layout_version.restype = c_int
        library.cosim_struct_size.argtypes = [c_char_p]
        library.cosim_struct_size.restype = c_size_t
        library.cosim_failure_name.argtypes = [c_int]
        library.cosim_failure_name.restype = c_char_p
        check_layout(library)
        _library = library
    return _library


def check_layout(library: ctypes.CDLL, mirrors: tuple[type[ctypes.Structure], ...] = MIRRORS) -> None:
    """Raise BuildError unless the library's layout version, the size of each struct and the
    failure names agree with the ctypes mirrors and `Failure`."""
    where = f"{SOURCE.name} and its ctypes mirrors in {Path(__file__).name}"
    version = library.cosim_layout_version()
    if version != LAYOUT_VERSION:
        raise BuildError(f"{where} disagree: layout version {version} in C, {LAYOUT_VERSION} in Python "
                         "(change both together)")
    for mirror in mirrors:
        size = library.cosim_struct_size(mirror.__name__.encode())
        if size != ctypes.sizeof(mirror):
            said = f"{size} bytes" if size else "unknown"
            raise BuildError(f"{where} disagree: struct {mirror.__name__} is {said} in C and "
                             f"{ctypes.sizeof(mirror)} bytes in Python (layout version {version} in both: "
                             "change the fields of both together and bump LAYOUT_VERSION)")
    names = []
    while (name := library.cosim_failure_name(len(names))) is not None:
        names.append(name.decode())
    if names != [f.name for f in Failure]:
        raise BuildError(f"{where} disagree: the failures are {names} in C and {[f.name for f in Failure]} "
                         "in Python (orchestrator/master/result.py)")


def _pointer(array: np.ndarray, ctype):  # noqa: ANN001, ANN202
    return array.ctypes.data_as(POINTER(ctype))


def _function_address(slave, name: str) -> int:  # noqa: ANN001
    return ctypes.cast(getattr(slave.dll, name), c_void_p).value


class NativeMaster:
    """The compiled loop bound to one loaded system; the tables are built once and reused per run."""

    def __init__(self, loaded: LoadedSystem) -> None:
        self.loaded = loaded
        self.library = load_library()
        layout = loaded.layout
        self._keep: list[object] = []  # arrays the C structures point into
        n = len(loaded.system.components)
        self.components = (LoopComponent * n)()
        for k, (slave, component) in enumerate(zip(loaded.slaves, layout.components)):
            c = self.components[k]
            c.set_real = _function_address(slave, "fmi2SetReal")
            c.get_real = _function_address(slave, "fmi2GetReal")
            c.do_step = _function_address(slave, "fmi2DoStep")
            c.get_boolean_status = _function_address(slave, "fmi2GetBooleanStatus")
            c.n_inputs = len(component.input_vrs)
            c.input_vr = self._array(component.input_vrs, np.uint32, c_uint)
            c.input_source = self._array(component.input_sources, np.int32, c_int)
            c.input_stale = self._array(component.input_stale, np.int32, c_int)
            if component.transformed:  # otherwise NULL: the values pass unchanged
                c.input_factor = self._array(component.input_factor, np.float64, c_double)
                c.input_offset = self._array(component.input_offset, np.float64, c_double)
            c.input_values = self._array(np.zeros(len(component.input_vrs)), np.float64, c_double)
            c.n_outputs = len(component.output_vrs)
            c.output_vr = self._array(component.output_vrs, np.uint32, c_uint)
            c.output_offset = component.output_offset
            if component.typed:
                self._typed(c, slave, component)
        self.order = self._array(loaded.system.order, np.int32, c_int)
        self.loop_members = self._array(loaded.system.loop_members, np.int32, c_int)
        self.loop_scratch = self._array(np.zeros(max([len(c.output_vrs) for c in layout.components], default=1)),
                                        np.float64, c_double)
        self.record_index = self._array(layout.record_slots, np.int32, c_int)
        self.limit_index = self._array(layout.limit_slots, np.int32, c_int)
        self.limit_low = self._array(layout.limit_low, np.float64, c_double)
        self.limit_high = self._array(layout.limit_high, np.float64, c_double)
        self.step_seconds = np.zeros(n)
        self.call_seconds = np.zeros(n)
        driven, table = loaded.system.driven, loaded.system.inputs
        self.inputs = InputTable(n_columns=len(driven))
        if driven:
            self.inputs.slot = self._array(layout.driven_slots, np.int32, c_int)
            self.inputs.linear = self._array([d.linear for d in driven], np.int32, c_int)
            self.inputs.n_rows = table.time.size
            self.inputs.time = self._array(table.time, np.float64, c_double)
            self.inputs.values = self._array(table.values[:, [d.column for d in driven]], np.float64, c_double)

    def _typed(self, c: LoopComponent, slave, component) -> None:  # noqa: ANN001
        """The non-Real ports of one component: functions, value references, slots, scratch."""
        c.typed = 1
        scratch = {"Integer": ctypes.c_int, "Boolean": ctypes.c_int, "String": c_char_p}  # fmi2Integer, fmi2Boolean, fmi2String
        for kind in TYPED:
            setattr(c, f"set_{kind.lower()}", _function_address(slave, f"fmi2Set{kind}"))
            setattr(c, f"get_{kind.lower()}", _function_address(slave, f"fmi2Get{kind}"))
            for direction, ports in (("inputs", component.typed_inputs[kind]), ("outputs", component.typed_outputs[kind])):
                target = getattr(c, f"{kind.lower()}_{direction}")
                target.n = len(ports.vrs)
                target.vr = self._array(ports.vrs, np.uint32, c_uint)
                target.slot = self._array(ports.slots, np.int32, c_int)
                values = (scratch[kind] * max(len(ports.vrs), 1))()
                self._keep.append(values)
                target.values = ctypes.cast(values, c_void_p)

    def _array(self, values, dtype, ctype):  # noqa: ANN001, ANN202
        array = np.ascontiguousarray(np.asarray(values, dtype=dtype))
        if array.size == 0:
            array = np.zeros(1, dtype=dtype)
        self._keep.append(array)
        return _pointer(array, ctype)

    def run(self, buffer: np.ndarray, progress: Callable[[int, int], bool] | None = None,
            progress_every: int = 1000, into: RecordBuffers | None = None) -> RunResult:
        """Step the initialized system from `buffer` to the stop time in one native call; `into`:
        arrays to record into (shared with a parent process that survives a crash of this one)."""
        loaded, layout = self.loaded, self.loaded.layout
        system = loaded.system
        experiment = system.config.experiment
        n_steps, accumulate = steps_of(experiment)
        into = into or RecordBuffers.allocate(system)
        buffer = np.ascontiguousarray(buffer, dtype=np.float64)
        scratch = np.empty((2, max(buffer.size, 1)))
        for k, slave in enumerate(loaded.slaves):
            self.components[k].component = slave.component
        loaded.number_strings(buffer, into.strings)
        run = LoopRun()
        run.inputs = self.inputs
        strings = into.strings
        run.strings.capacity, run.strings.text_capacity = strings.offset.size, strings.text.size
        run.strings.used = _pointer(strings.used, c_int64)
        run.strings.offset = _pointer(strings.offset, c_int64)
        run.strings.text = strings.text.ctypes.data
        s = run.stepping
        s.n_components = len(system.components)
        s.components = self.components
        s.order = self.order
        s.jacobi = int(experiment.master == "jacobi")
        s.extrapolation = experiment.extrapolation
        s.accumulate_time = int(accumulate)
        s.start, s.step, s.n_steps = experiment.start, experiment.step, n_steps
        s.n_buffer = buffer.size
        s.buffer = _pointer(buffer, c_double)
        s.at_step_start = _pointer(scratch[0], c_double)
        s.at_previous_step = _pointer(scratch[1], c_double)
        s.n_loop_members = len(system.loop_members)
        s.loop_members, s.loop_scratch = self.loop_members, self.loop_scratch
        s.loop_iterations, s.loop_tolerance = experiment.loop_iterations, experiment.loop_tolerance
        run.crash_location.where = _pointer(into.where, c_double)
        run.call_timer.every = TIMED_EVERY
        run.call_timer.step_seconds = _pointer(self.step_seconds, c_double)
        run.call_timer.call_seconds = _pointer(self.call_seconds, c_double)
        limits = run.limit_checker
        limits.n_limits = len(layout.limit_slots)
        limits.slot, limits.low, limits.high = self.limit_index, self.limit_low, self.limit_high
        callback = ProgressCallback(lambda step, total: int(bool(progress(step, total)))) if progress else ProgressCallback()
        run.progress.callback = callback
        run.progress.every = progress_every
        recorder = run.recorder
        recorder.n_signals = len(layout.record_slots)
        recorder.slot = self.record_index
        recorder.decimation = system.config.record.decimation
        recorder.rows = _pointer(into.record, c_double)
        recorder.time = _pointer(into.record_time, c_double)
        self.library.cosim_loop_run(ctypes.byref(run))
        return self._result(run, into, buffer)

    def _result(self, run: LoopRun, into: RecordBuffers, buffer: np.ndarray) -> RunResult:
        system = self.loaded.system
        names = [c.name for c in system.components]
        n_rows = run.recorder.rows_written
        c = run.outcome
        outcome = RunOutcome(steps_done=c.steps_done, failure=Failure(c.failure), failed_component=c.failed_component,
                             fmi_status=c.fmi_status, failed_signal=c.failed_signal, failure_time=c.failure_time)
        result = recorded_result(system, into, n_rows, steps=outcome.steps_done, loop_seconds=c.loop_seconds,
                                 timed_loop_seconds=run.call_timer.timed_loop_seconds,
                                 step_seconds=dict(zip(names, self.step_seconds.tolist())),
                                 call_seconds=dict(zip(names, self.call_seconds.tolist())))
        return finish(result, outcome, self.loaded, buffer)

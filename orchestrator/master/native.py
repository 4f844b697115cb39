"""The compiled master: `native_loop.c`, built once with the system C compiler and called with ctypes.

Python prepares the tables (component handles, the FMUs' own fmi2SetReal / fmi2DoStep / fmi2GetReal
function pointers, buffer slots) and makes one call that runs the whole experiment in C.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, c_double, c_int, c_long, c_uint, c_void_p
from pathlib import Path
from typing import Callable

import numpy as np

from orchestrator.fmu.native import load_helper
from orchestrator.master.loaded import LoadedSystem, steps_of
from orchestrator.master.result import RecordBuffers, RunResult, failure_reason

SOURCE = Path(__file__).with_name("native_loop.c")
ProgressCallback = ctypes.CFUNCTYPE(c_int, c_long, c_long)


class LoopComponent(ctypes.Structure):
    _fields_ = [
        ("component", c_void_p),
        ("set_real", c_void_p),
        ("get_real", c_void_p),
        ("do_step", c_void_p),
        ("n_inputs", c_int),
        ("input_vr", POINTER(c_uint)),
        ("input_source", POINTER(c_int)),
        ("input_stale", POINTER(c_int)),
        ("input_values", POINTER(c_double)),
        ("n_outputs", c_int),
        ("output_vr", POINTER(c_uint)),
        ("output_offset", c_int),
        ("step_seconds", c_double),
        ("call_seconds", c_double),
    ]


class LoopRun(ctypes.Structure):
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
        ("n_record", c_int),
        ("record_index", POINTER(c_int)),
        ("decimation", c_int),
        ("record", POINTER(c_double)),
        ("record_time", POINTER(c_double)),
        ("n_limits", c_int),
        ("limit_index", POINTER(c_int)),
        ("limit_low", POINTER(c_double)),
        ("limit_high", POINTER(c_double)),
        ("progress", ProgressCallback),
        ("progress_every", c_long),
        ("where", POINTER(c_double)),
        ("steps_done", c_long),
        ("rows_written", c_long),
        ("failure", c_int),
        ("failed_component", c_int),
        ("failed_signal", c_int),
        ("fmi_status", c_int),
        ("failure_time", c_double),
        ("loop_seconds", c_double),
        ("timed_loop_seconds", c_double),
    ]


_library: ctypes.CDLL | None = None


def load_library() -> ctypes.CDLL:
    global _library
    if _library is None:
        _library = load_helper(SOURCE)
        _library.cosim_loop_run.argtypes = [POINTER(LoopRun)]
        _library.cosim_loop_run.restype = c_int
    return _library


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
            c.n_inputs = len(component.input_vrs)
            c.input_vr = self._array(component.input_vrs, np.uint32, c_uint)
            c.input_source = self._array(component.input_sources, np.int32, c_int)
            c.input_stale = self._array(component.input_stale, np.int32, c_int)
            c.input_values = self._array(np.zeros(len(component.input_vrs)), np.float64, c_double)
            c.n_outputs = len(component.output_vrs)
            c.output_vr = self._array(component.output_vrs, np.uint32, c_uint)
            c.output_offset = component.output_offset
        self.order = self._array(loaded.system.order, np.int32, c_int)
        self.record_index = self._array(layout.record_slots, np.int32, c_int)
        self.limit_index = self._array(layout.limit_slots, np.int32, c_int)
        self.limit_low = self._array(layout.limit_low, np.float64, c_double)
        self.limit_high = self._array(layout.limit_high, np.float64, c_double)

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
        decimation = system.config.record.decimation
        into = into or RecordBuffers.allocate(system)
        record, record_time = into.record, into.record_time
        buffer = np.ascontiguousarray(buffer, dtype=np.float64)
        scratch = np.empty((2, max(buffer.size, 1)))
        for k, slave in enumerate(loaded.slaves):
            self.components[k].component = slave.component
            self.components[k].step_seconds = 0.0
            self.components[k].call_seconds = 0.0
        run = LoopRun()
        run.n_components = len(system.components)
        run.components = self.components
        run.order = self.order
        run.jacobi = int(experiment.master == "jacobi")
        run.extrapolation = experiment.extrapolation
        run.accumulate_time = int(accumulate)
        run.start, run.step, run.n_steps = experiment.start, experiment.step, n_steps
        run.n_buffer = buffer.size
        run.buffer = _pointer(buffer, c_double)
        run.at_step_start = _pointer(scratch[0], c_double)
        run.at_previous_step = _pointer(scratch[1], c_double)
        run.n_record = len(layout.record_slots)
        run.record_index = self.record_index
        run.decimation = decimation
        run.record = _pointer(record, c_double)
        run.record_time = _pointer(record_time, c_double)
        run.n_limits = len(layout.limit_slots)
        run.limit_index, run.limit_low, run.limit_high = self.limit_index, self.limit_low, self.limit_high
        callback = ProgressCallback(lambda step, total: int(bool(progress(step, total)))) if progress else ProgressCallback()
        run.progress = callback
        run.progress_every = progress_every
        run.where = _pointer(into.where, c_double)
        self.library.cosim_loop_run(ctypes.byref(run))
        return self._result(run, record, record_time, buffer)

    def _result(self, run: LoopRun, record: np.ndarray, record_time: np.ndarray, buffer: np.ndarray) -> RunResult:
        system, layout = self.loaded.system, self.loaded.layout
        names = [c.name for c in system.components]
        n_rows = run.rows_written
        result = RunResult(
            columns=[s.name for s in system.recorded],
            time=record_time[:n_rows].copy(),
            values=record[:n_rows, : len(layout.record_slots)].copy(),
            steps=run.steps_done,
            loop_seconds=run.loop_seconds,
            timed_loop_seconds=run.timed_loop_seconds,
            step_seconds={names[k]: self.components[k].step_seconds for k in range(len(names))},
            call_seconds={names[k]: self.components[k].call_seconds for k in range(len(names))},
        )
        if run.failure:
            result.status = "cancelled" if run.failure == 4 else "failed"
            result.failure_time = run.failure_time
            component = names[run.failed_component] if run.failure == 1 else None
            signal = layout.slots[run.failed_signal] if run.failure in (2, 3) else None
            detail = ""
            if run.failure == 1:
                detail = self.loaded.last_error(run.failed_component)
            elif run.failure == 3:
                k = layout.limit_slots.index(run.failed_signal)
                detail = (f"[{layout.limit_low[k]:g}, {layout.limit_high[k]:g}] "
                          f"(value {buffer[run.failed_signal]:.6g})")
            result.reason = failure_reason(run.failure, component, signal, run.failure_time, detail)
        return result

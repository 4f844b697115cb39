"""The plain Python master over fmpy: the reference the compiled loop is tested against.

The same stepping algorithm and the same observers, in the same order, as `native_loop.c`, one fmpy
call at a time; it is slow (several microseconds per call) and exists to be obviously right.
"""

from __future__ import annotations

import time as clock
from typing import Callable

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Terminated

from orchestrator.master.loaded import LoadedSystem, drive_inputs, get_typed_outputs, set_typed_inputs, steps_of
from orchestrator.master.observers import (CallTimer, CrashLocation, Hooks, LimitChecker, NanProbe, Observer,
                                           Progress, Recorder)
from orchestrator.master.result import FMI2_ERROR, Failure, Outcome, RecordBuffers, RunResult, finish, recorded_result
from orchestrator.master.strings import StringTable, StringTableFull

# The reference times every step: sampling saves nothing where each call costs microseconds.
TIMED_EVERY = 1


class SteppingAlgorithm:
    """Gauss-Seidel or Jacobi exchange and the fmi2DoStep calls of one communication step
    (`algorithm_step` in native_loop.c)."""

    def __init__(self, loaded: LoadedSystem, buffer: np.ndarray, hooks: Hooks, strings: StringTable) -> None:
        experiment = loaded.system.config.experiment
        self.loaded, self.buffer, self.hooks, self.strings = loaded, buffer, hooks, strings
        self.strings_full_slot = -1  # the String slot whose new value found no room
        self.order = loaded.system.order
        self.h = experiment.step
        self.jacobi = experiment.master == "jacobi"
        self.extrapolation = experiment.extrapolation
        self.at_start, self.at_previous = buffer.copy(), buffer.copy()

    def _inputs(self, k: int, source: np.ndarray, have_history: bool) -> list[float]:
        component = self.loaded.layout.components[k]
        values = []
        for slot, stale in zip(component.input_sources, component.input_stale):
            v = float(source[slot])
            if self.extrapolation and have_history and stale:
                v = v + 0.5 * (v - float(self.at_previous[slot]))
            values.append(v)
        if component.transformed:
            values = [f * v + o for v, f, o in zip(values, component.input_factor, component.input_offset)]
        return values

    def _keep_string(self, slot: int, value: str) -> None:
        try:
            self.buffer[slot] = self.strings.intern(int(self.buffer[slot]), value)
        except StringTableFull:
            self.strings_full_slot = slot
            raise

    def _call(self, k: int, values: list[float], source: np.ndarray, t: float) -> None:
        component, slave, hooks = self.loaded.layout.components[k], self.loaded.slaves[k], self.hooks
        for hook in hooks.call_begins:
            hook(k, t)
        try:
            if values:
                slave.setReal(component.input_vrs, values)
            if component.typed:
                set_typed_inputs(slave, component, source, lambda slot: self.strings[int(source[slot])])
            for hook in hooks.do_step_begins:
                hook(k)
            try:
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=self.h)
            finally:
                for hook in hooks.do_step_ends:
                    hook(k)
            if component.output_vrs:
                out = slave.getReal(component.output_vrs)
                self.buffer[component.output_offset:component.output_offset + len(out)] = out
            if component.typed:
                get_typed_outputs(slave, component, self.buffer, self._keep_string)
        finally:
            for hook in hooks.call_ends:
                hook(k)

    def step(self, step: int, t: float, outcome: Outcome) -> bool:
        """Every component from t (s) in order; False, with the FMU failure in `outcome`, when a call failed."""
        if self.loaded.system.driven:
            drive_inputs(self.loaded.system, self.loaded.layout, self.buffer, t)
        if self.jacobi or self.extrapolation:  # the snapshots only these read
            self.at_previous[:] = self.at_start
            self.at_start[:] = self.buffer
        source = self.at_start if self.jacobi else self.buffer
        for k in self.order:
            values = self._inputs(k, source, step > 0)
            try:
                self._call(k, values, source, t)
            except StringTableFull:
                outcome.failure, outcome.failed_signal = Failure.STRINGS_FULL, self.strings_full_slot
                return False
            except Exception as e:  # fmpy raises on fmi2Discard and worse
                ended = isinstance(e, FMICallException) and e.status == fmi2Discard and self._ended_simulation(k)
                outcome.failure = Failure.TERMINATED if ended else Failure.FMU_ERROR
                outcome.failed_component = k
                outcome.fmi_status = e.status if isinstance(e, FMICallException) else FMI2_ERROR
                return False
        return not self.loaded.system.loop_members or self._solve_loops(t, outcome)

    def _solve_loops(self, t: float, outcome: Outcome) -> bool:
        """Exchange the Real values of the algebraic loops' components (set inputs, get outputs, no
        step) until no output changes by more than the relative tolerance (`solve_loops` in
        native_loop.c); False, with the failure in `outcome`, if a call fails or they do not converge."""
        experiment = self.loaded.system.config.experiment
        worst_slot = -1
        for _ in range(experiment.loop_iterations):
            worst, worst_slot = 0.0, -1
            for k in self.loaded.system.loop_members:
                component, slave = self.loaded.layout.components[k], self.loaded.slaves[k]
                for hook in self.hooks.call_begins:
                    hook(k, t)
                try:
                    if component.input_vrs:
                        slave.setReal(component.input_vrs, component.input_values(self.buffer))
                    if component.output_vrs:
                        span = slice(component.output_offset, component.output_offset + len(component.output_vrs))
                        before = self.buffer[span].copy()
                        self.buffer[span] = slave.getReal(component.output_vrs)
                        change = np.abs(self.buffer[span] - before) / np.maximum(np.abs(self.buffer[span]), 1.0)
                        j = int(np.argmax(change))
                        if change[j] > worst:
                            worst, worst_slot = float(change[j]), component.output_offset + j
                except Exception as e:  # fmpy raises on fmi2Discard and worse
                    outcome.failure, outcome.failed_component = Failure.FMU_ERROR, k
                    outcome.fmi_status = e.status if isinstance(e, FMICallException) else FMI2_ERROR
                    return False
                finally:
                    for hook in self.hooks.call_ends:
                        hook(k)
            if not worst > experiment.loop_tolerance:  # a NaN is left to the finiteness check
                return True
        outcome.failure, outcome.failed_signal = Failure.LOOP_UNCONVERGED, worst_slot
        return False

    def _ended_simulation(self, k: int) -> bool:
        """Whether component k, having answered fmi2Discard, ended the simulation (fmi2Terminated;
        `ended_simulation` in native_loop.c)."""
        try:
            return self.loaded.slaves[k].getBooleanStatus(fmi2Terminated)
        except Exception:  # noqa: BLE001 (an FMU that cannot say has not ended the simulation)
            return False


def run_reference(loaded: LoadedSystem, buffer: np.ndarray, progress: Callable[[int, int], bool] | None = None,
                  progress_every: int = 1000, into: RecordBuffers | None = None) -> RunResult:
    """Step an initialized system from `buffer` (its outputs at the start time) to the stop time;
    `progress(step, total)` every `progress_every` steps, the run cancelled when it returns True;
    `into`: where to record (see `RecordBuffers`)."""
    system, layout = loaded.system, loaded.layout
    experiment = system.config.experiment
    n_steps, accumulate = steps_of(experiment)
    h, start = experiment.step, experiment.start
    into = into or RecordBuffers.allocate(system)
    timer = CallTimer(len(system.components), TIMED_EVERY)
    recorder = Recorder(into, layout.record_slots, system.config.record.decimation)
    observers: list[Observer] = [  # the order of cosim_loop_run in native_loop.c
        CrashLocation(into.where),
        NanProbe(),
        LimitChecker(layout.limit_slots, layout.limit_low, layout.limit_high),
        Progress(progress, progress_every, n_steps),
        recorder,
        timer,
    ]
    hooks = Hooks(observers)
    loaded.number_strings(buffer, into.strings)
    algorithm = SteppingAlgorithm(loaded, buffer, hooks, into.strings)
    outcome = Outcome()
    t = start
    loop_start = clock.perf_counter()
    for hook in hooks.run_begins:
        hook(buffer, t)
    for step in range(n_steps):
        if not accumulate:
            t = start + float(step) * h
        for hook in hooks.step_begins:
            hook(step)
        if not algorithm.step(step, t, outcome):
            outcome.failure_time = t
            break
        t = t + h if accumulate else start + float(step + 1) * h
        outcome.steps_done = step + 1
        for hook in hooks.step_complete:
            hook(buffer, outcome, t)
        if outcome.failure:
            outcome.failure_time = t
            break
    for hook in hooks.run_ends:
        hook()
    loop_seconds = clock.perf_counter() - loop_start
    names = [c.name for c in system.components]
    rows = recorder.rows_written
    result = recorded_result(system, into, rows, steps=outcome.steps_done, loop_seconds=loop_seconds,
                             timed_loop_seconds=timer.timed_loop_seconds,
                             step_seconds=dict(zip(names, timer.step_seconds)),
                             call_seconds=dict(zip(names, timer.call_seconds)))
    return finish(result, outcome, loaded, buffer)

"""The plain Python master over fmpy: the reference the compiled loop is tested against.

It performs the very same arithmetic, in the same order, as `native_loop.c`, one fmpy call at a
time; it is slow (several microseconds per call) and exists to be obviously right.
"""

from __future__ import annotations

import time as clock
from typing import Callable

import numpy as np

from orchestrator.master.loaded import LoadedSystem, steps_of
from orchestrator.master.result import RunResult, failure_reason


def run_reference(loaded: LoadedSystem, buffer: np.ndarray, progress: Callable[[int, int], bool] | None = None,
                  progress_every: int = 1000) -> RunResult:
    """Step an initialized system from `buffer` (its outputs at the start time) to the stop time;
    `progress(step, total)` every `progress_every` steps, the run cancelled when it returns True."""
    system, layout = loaded.system, loaded.layout
    experiment = system.config.experiment
    n_steps, accumulate = steps_of(experiment)
    h, start = experiment.step, experiment.start
    decimation = system.config.record.decimation
    record_slots = layout.record_slots
    rows = [buffer[record_slots].copy()]
    times = [start]
    at_start, at_previous = buffer.copy(), buffer.copy()
    names = [c.name for c in system.components]
    step_seconds = dict.fromkeys(names, 0.0)
    call_seconds = dict.fromkeys(names, 0.0)
    limits = list(zip(layout.limit_slots, layout.limit_low, layout.limit_high))
    result = RunResult(columns=[s.name for s in system.recorded], time=np.empty(0), values=np.empty((0, 0)))
    t = start
    loop_start = clock.perf_counter()
    for step in range(n_steps):
        if not accumulate:
            t = start + float(step) * h
        at_previous[:] = at_start
        at_start[:] = buffer
        source = at_start if experiment.master == "jacobi" else buffer
        for k in system.order:
            component = layout.components[k]
            slave = loaded.slaves[k]
            values = []
            for slot, stale in zip(component.input_sources, component.input_stale):
                v = float(source[slot])
                if experiment.extrapolation and step > 0 and stale:
                    v = v + 0.5 * (v - float(at_previous[slot]))
                values.append(v)
            t0 = clock.perf_counter()
            try:
                if values:
                    slave.setReal(component.input_vrs, values)
                t1 = clock.perf_counter()
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                step_seconds[names[k]] += clock.perf_counter() - t1
                if component.output_vrs:
                    out = slave.getReal(component.output_vrs)
                    buffer[component.output_offset:component.output_offset + len(out)] = out
            except Exception:
                call_seconds[names[k]] += clock.perf_counter() - t0
                result.status = "failed"
                result.failure_time = t
                result.reason = failure_reason(1, names[k], None, t, loaded.last_error(k))
                break
            call_seconds[names[k]] += clock.perf_counter() - t0
        if result.status != "ok":
            break
        t = t + h if accumulate else start + float(step + 1) * h
        result.steps = step + 1
        failure = _check(buffer, limits)
        if (step + 1) % decimation == 0 or failure:
            rows.append(buffer[record_slots].copy())
            times.append(t)
        if not failure and progress and (step + 1) % progress_every == 0 and progress(step + 1, n_steps):
            result.status, result.failure_time = "cancelled", t
            result.reason = failure_reason(4, None, None, t)
            if times[-1] != t:
                rows.append(buffer[record_slots].copy())
                times.append(t)
            break
        if failure:
            kind, slot = failure
            detail = ""
            if kind == 3:
                low, high = next((lo, hi) for s, lo, hi in limits if s == slot)
                detail = f"[{low:g}, {high:g}] (value {buffer[slot]:.6g})"
            result.status, result.failure_time = "failed", t
            result.reason = failure_reason(kind, None, layout.slots[slot], t, detail)
            break
    result.loop_seconds = clock.perf_counter() - loop_start
    result.time = np.array(times)
    result.values = np.array(rows).reshape(len(rows), len(record_slots))
    result.step_seconds, result.call_seconds = step_seconds, call_seconds
    return result


def _check(buffer: np.ndarray, limits: list[tuple[int, float, float]]) -> tuple[int, int] | None:
    finite = np.isfinite(buffer)
    if not finite.all():
        return 2, int(np.argmax(~finite))
    for slot, low, high in limits:
        if buffer[slot] < low or buffer[slot] > high:
            return 3, slot
    return None

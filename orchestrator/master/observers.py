"""The observers of a run in Python, for the reference master: the same hooks, at the same points,
with the same arithmetic as the observers of native_loop.c.

An observer overrides the hooks it needs; `Hooks` lists, for each hook, the observers that override
it, so that a hook nobody uses costs nothing. The call hooks bracket one component's set-step-get
(and its fmi2DoStep inside); `step_complete` sees every completed step in table order and ends the
run by setting `outcome.failure` (an observer after the one that did sees it, as the recorder does).
"""

from __future__ import annotations

import time as clock
from typing import Callable

import numpy as np

from orchestrator.master.result import Failure, Outcome, RecordBuffers

class Observer:
    """Hooks called at fixed points of a run; each does nothing unless overridden."""

    def run_begins(self, buffer: np.ndarray, t: float) -> None:
        """Before the first step; `buffer` holds the initialized signals, t the start time (s)."""

    def step_begins(self, step: int) -> None:
        """Before step `step` (0-based)."""

    def call_begins(self, component: int, t: float) -> None:
        """Before component `component`'s fmi2SetReal of the step from t (s)."""

    def do_step_begins(self, component: int) -> None:
        """Just before its fmi2DoStep."""

    def do_step_ends(self, component: int) -> None:
        """Just after its fmi2DoStep."""

    def call_ends(self, component: int) -> None:
        """After its fmi2GetReal (or the call that failed)."""

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        """After every component stepped to t (s); set `outcome.failure` to end the run."""

    def run_ends(self) -> None:
        """After the last step, whatever ended the run."""


class Hooks:
    """For each hook, the bound methods of the observers (in table order) that override it."""

    def __init__(self, observers: list[Observer]) -> None:
        def overriding(hook: str) -> list[Callable]:
            return [getattr(o, hook) for o in observers if getattr(type(o), hook) is not getattr(Observer, hook)]

        self.run_begins = overriding("run_begins")
        self.step_begins = overriding("step_begins")
        self.call_begins = overriding("call_begins")
        self.do_step_begins = overriding("do_step_begins")
        self.do_step_ends = overriding("do_step_ends")
        self.call_ends = overriding("call_ends")
        self.step_complete = overriding("step_complete")
        self.run_ends = overriding("run_ends")


class CrashLocation(Observer):
    """[component index, time] of the FMU call under way, in memory a parent process reads after
    this one died inside an FMU."""

    def __init__(self, where: np.ndarray) -> None:
        self.where = where

    def call_begins(self, component: int, t: float) -> None:
        self.where[0] = component
        self.where[1] = t


class CallTimer(Observer):
    """Time inside each component's set + step + get and inside its fmi2DoStep (s), measured on
    every `every`-th step and scaled to all steps begun."""

    def __init__(self, n_components: int, every: int) -> None:
        self.every = every
        self.step_seconds = [0.0] * n_components
        self.call_seconds = [0.0] * n_components
        self.timed_loop_seconds = 0.0
        self.steps_begun = self.timed_steps = 0
        self.timing = False
        self.step_started = self.call_started = self.do_step_started = 0.0

    def step_begins(self, step: int) -> None:
        self.steps_begun += 1
        self.timing = step % self.every == self.every - 1
        if self.timing:
            self.timed_steps += 1
            self.step_started = clock.perf_counter()

    def call_begins(self, component: int, t: float) -> None:
        if self.timing:
            self.call_started = clock.perf_counter()

    def do_step_begins(self, component: int) -> None:
        if self.timing:
            self.do_step_started = clock.perf_counter()

    def do_step_ends(self, component: int) -> None:
        if self.timing:
            self.step_seconds[component] += clock.perf_counter() - self.do_step_started

    def call_ends(self, component: int) -> None:
        if self.timing:
            self.call_seconds[component] += clock.perf_counter() - self.call_started

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        if self.timing:
            self.timed_loop_seconds += clock.perf_counter() - self.step_started

    def run_ends(self) -> None:
        factor = self.steps_begun / self.timed_steps if self.timed_steps else 0.0
        self.timed_loop_seconds *= factor
        self.step_seconds = [s * factor for s in self.step_seconds]
        self.call_seconds = [s * factor for s in self.call_seconds]


class NanProbe(Observer):
    """Ends the run when any buffered signal is NaN or infinite."""

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        if outcome.failure:
            return
        finite = np.isfinite(buffer)
        if not finite.all():
            outcome.failure, outcome.failed_signal = Failure.NOT_FINITE, int(np.argmax(~finite))


class LimitChecker(Observer):
    """Ends the run when a limited signal leaves [low, high]."""

    def __init__(self, slots: list[int], low: list[float], high: list[float]) -> None:
        self.limits = list(zip(slots, low, high))

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        if outcome.failure:
            return
        for slot, low, high in self.limits:
            if buffer[slot] < low or buffer[slot] > high:
                outcome.failure, outcome.failed_signal = Failure.LIMIT_LEFT, slot
                return


class Progress(Observer):
    """Calls `callback(step, n_steps)` every `every` steps; a callback that returns True cancels the run."""

    def __init__(self, callback: Callable[[int, int], bool] | None, every: int, n_steps: int) -> None:
        self.callback, self.every, self.n_steps = callback, every, n_steps

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        if outcome.failure or not self.callback or self.every <= 0 or outcome.steps_done % self.every:
            return
        if self.callback(outcome.steps_done, self.n_steps):
            outcome.failure = Failure.CANCELLED


class Recorder(Observer):
    """The recorded signals at the start, every `decimation`-th step, and at the step that ended the
    run early (placed after the observers that end runs, it sees their verdict), into `into`."""

    def __init__(self, into: RecordBuffers, slots: list[int], decimation: int) -> None:
        self.into, self.slots, self.decimation = into, slots, decimation
        self.rows_written = 0

    def _row(self, buffer: np.ndarray, t: float) -> None:
        self.into.record_time[self.rows_written] = t
        self.into.record[self.rows_written, : len(self.slots)] = buffer[self.slots]
        self.rows_written += 1

    def run_begins(self, buffer: np.ndarray, t: float) -> None:
        self.rows_written = 0
        self._row(buffer, t)

    def step_complete(self, buffer: np.ndarray, outcome: Outcome, t: float) -> None:
        if outcome.steps_done % self.decimation == 0 or outcome.failure:
            self._row(buffer, t)

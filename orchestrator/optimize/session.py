"""One optimization session as an object: a generation loop over pymoo's ask/tell, with the when-to-stop
rules (`Termination`) and the per-generation side effects (`Callback`: progress, checkpoint, outputs)
as separate objects, in the manner of pymoo's own `Termination` and `Callback`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TextIO

from orchestrator.optimize.evaluation_archive import Archive
from orchestrator.optimize.front import automatic_reference, feasible_front, hypervolume
from orchestrator.optimize.outputs import write_outputs
from orchestrator.optimize.spec import OptimizeConfig


@dataclass
class Session:
    """What a generation needs and leaves: the algorithm, the archive, the executor and the state."""

    config: OptimizeConfig
    problem: Any  # BoundsProblem
    algorithm: Any  # pymoo NSGA2
    archive: Archive
    executor: Any  # LocalExecutor | DaskExecutor
    state: Any  # driver.State
    out: Path
    tell: Any  # driver.tell
    simulated: int = 0  # evaluations simulated in this session (not found in the archive)
    started: float = field(default_factory=time.perf_counter)
    seconds_before: float = 0.0  # total seconds of the sessions before this one
    hypervolume: float = 0.0
    rows: list[dict] = field(default_factory=list)  # the archive's evaluations after the last generation

    @property
    def config_hash(self) -> str:
        return self.state.config_hash

    def generation(self) -> None:
        """Ask, evaluate what the archive does not hold, tell, and record the generation in the state."""
        t0 = time.perf_counter()
        population = self.algorithm.ask()
        X = population.get("X")
        generation = self.state.generation + 1
        records: list[dict | None] = [self.archive.lookup(self.config_hash, x) for x in X]
        todo = [i for i, r in enumerate(records) if r is None]

        def finished(k: int, record: dict) -> None:
            self.archive.add(self.config_hash, generation, record)
            records[todo[k]] = record

        t1 = time.perf_counter()
        self.executor.map([X[i] for i in todo], finished)
        t2 = time.perf_counter()
        self.simulated += len(todo)
        self.tell(self.config, self.problem, self.algorithm, population, records)
        state = self.state
        state.generation = generation
        rows = self.rows = self.archive.rows(self.config_hash)
        if state.reference_point is None:
            state.reference_point = automatic_reference(rows)
        self.hypervolume = hypervolume(feasible_front(rows), state.reference_point) if state.reference_point else 0.0
        state.history.append((generation, len(rows), self.hypervolume))
        state.seconds["evaluations"] += t2 - t1
        state.seconds["algorithm"] += (t1 - t0) + (time.perf_counter() - t2)
        state.seconds["total"] = self.seconds_before + time.perf_counter() - self.started
        state.evaluations = len(rows)


class Termination(Protocol):
    def reason(self, session: Session) -> str | None:
        """Why the optimization stops after this generation, or None to go on."""


class Callback(Protocol):
    def notify(self, session: Session) -> None:
        """After each generation."""


@dataclass
class Stopped:
    """A resumed optimization that had ended already."""

    reason_found: str | None

    def reason(self, session: Session) -> str | None:
        return self.reason_found


@dataclass
class MaxGenerations:
    n_gen: int

    def reason(self, session: Session) -> str | None:
        return "n_gen reached" if session.state.generation >= self.n_gen else None


@dataclass
class HypervolumeStall:
    """Stop when the hypervolume grew by less than `tolerance` (relative) over `window` generations."""

    window: int
    tolerance: float

    def reason(self, session: Session) -> str | None:
        history = session.state.history
        if len(history) <= self.window:
            return None
        old, now = history[-1 - self.window][2], history[-1][2]
        gain = (now - old) / now if now > 0 else 0.0
        if gain < self.tolerance:
            return (f"hypervolume gain {gain:.3g} over the last {self.window} generations is below "
                    f"{self.tolerance:g}")
        return None


class Checkpoint:
    """state.json after every generation, so a killed session resumes from the last one."""

    def __init__(self, save: Any) -> None:  # driver.save_state
        self.save = save

    def notify(self, session: Session) -> None:
        self.save(session.out, session.state)


class Outputs:
    """pareto.csv and hypervolume.csv after every generation."""

    def notify(self, session: Session) -> None:
        write_outputs(session.out, session.config, session.rows, session.state.history,
                      session.state.reference_point, final=False)


class Progress:
    """One line per generation (rewritten in place on a terminal)."""

    def __init__(self, stream: TextIO, n_gen: int) -> None:
        self.stream, self.n_gen = stream, n_gen
        self.tty = stream.isatty()
        self.started = time.perf_counter()

    def notify(self, session: Session) -> None:
        generation, evaluations = session.state.generation, session.state.evaluations
        elapsed = time.perf_counter() - self.started
        rate = session.simulated / elapsed if elapsed > 0 else 0.0
        left = elapsed / max(generation, 1) * (self.n_gen - generation)
        bar = "#" * int(20 * generation / self.n_gen)
        line = (f"gen {generation:4d}/{self.n_gen} [{bar:<20s}] {evaluations:6d} evals  {rate:6.2f} eval/s  "
                f"HV {session.hypervolume:.5g}  {left:6.0f} s left")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")


def run(session: Session, terminations: list[Termination], callbacks: list[Callback]) -> str:
    """Generations until a termination gives its reason (returned)."""
    while True:
        reasons = [r for r in (t.reason(session) for t in terminations) if r]
        if reasons:
            return reasons[0]
        session.generation()
        for callback in callbacks:
            callback.notify(session)

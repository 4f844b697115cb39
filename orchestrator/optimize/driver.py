"""`cosim optimize`: pymoo's NSGA-II over the co-simulation, with an archive that loses nothing.

The loop is pymoo's own ask/tell: the algorithm proposes a population, the executor evaluates the
designs the archive does not already hold, every finished evaluation is committed at once, and the
algorithm is told the results. After every generation the algorithm's state is checkpointed
atomically; `--resume` continues from the last checkpoint, finds the evaluations finished since in
the archive, and so repeats none and loses none, ending on the same front as an uninterrupted run.
"""

from __future__ import annotations

import os
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import yaml
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.evaluator import Evaluator
from pymoo.core.problem import Problem
from pymoo.problems.static import StaticProblem

from orchestrator.config.loader import read_yaml_mapping
from orchestrator.errors import InputError
from orchestrator.optimize.archive import Archive
from orchestrator.optimize.evaluation import build_base_system, check_design_targets
from orchestrator.optimize.executors import DaskExecutor, LocalExecutor, check_executor_args
from orchestrator.optimize.front import automatic_reference, feasible_front, hypervolume
from orchestrator.optimize.outputs import write_outputs, write_text_atomic
from orchestrator.optimize.spec import OptimizeConfig, config_hash, read_optimize_config

CHECKPOINT = "checkpoint.pkl"


class BoundsProblem(Problem):
    """What pymoo needs to know of the problem: sizes and bounds. Evaluation happens outside (ask/tell),
    so the algorithm's state stays small and picklable."""

    def __init__(self, config: OptimizeConfig) -> None:
        super().__init__(n_var=len(config.variables), n_obj=len(config.objectives),
                         n_ieq_constr=n_constraints(config),
                         xl=np.array([v.lower for v in config.variables]),
                         xu=np.array([v.upper for v in config.variables]))


def n_constraints(config: OptimizeConfig) -> int:
    """The configured constraints, plus one that marks a failed simulation (only for FMU problems, so a
    pure-function problem is exactly pymoo's)."""
    return len(config.constraints) + (1 if config.base else 0)


def to_arrays(config: OptimizeConfig, records: list[dict]) -> tuple[np.ndarray, np.ndarray | None]:
    """Objectives F and constraints G (≤ 0 feasible) as pymoo wants them; a failure is infeasible."""
    penalty = config.evaluation.penalty
    F, G = [], []
    for record in records:
        failed = record["status"] == "failed"
        F.append([penalty] * len(config.objectives) if failed else record["objectives"])
        row = [1.0] * len(config.constraints) if failed else list(record["constraints"] or [])
        if config.base:
            row.append(1.0 if failed else 0.0)
        G.append(row)
    return np.array(F, dtype=float), (np.array(G, dtype=float) if n_constraints(config) else None)


@dataclass
class State:
    """Everything a checkpoint holds."""

    algorithm: Any
    generation: int = 0
    reference_point: list[float] | None = None
    history: list[tuple[int, int, float]] = field(default_factory=list)  # generation, evaluations, hv
    config_hash: str = ""
    seconds: dict[str, float] = field(default_factory=lambda: {"evaluations": 0.0, "algorithm": 0.0, "total": 0.0})


def save_checkpoint(folder: Path, state: State) -> None:
    tmp = folder / f".{CHECKPOINT}.tmp"
    with open(tmp, "wb") as f:
        pickle.dump(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, folder / CHECKPOINT)


def _differences(old: Any, new: Any, path: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        found = []
        for key in sorted(set(old) | set(new), key=str):
            found += _differences(old.get(key), new.get(key), f"{path}.{key}" if path else str(key))
        return found
    return [] if old == new else [f"{path}: {old!r} -> {new!r}"]


class ProgressLine:
    def __init__(self, stream: TextIO, n_gen: int) -> None:
        self.stream, self.n_gen = stream, n_gen
        self.tty = stream.isatty()
        self.started = time.perf_counter()

    def show(self, generation: int, evaluations: int, simulated: int, hv: float) -> None:
        elapsed = time.perf_counter() - self.started
        rate = simulated / elapsed if elapsed > 0 else 0.0
        left = elapsed / max(generation, 1) * (self.n_gen - generation)
        bar = "#" * int(20 * generation / self.n_gen)
        line = (f"gen {generation:4d}/{self.n_gen} [{bar:<20s}] {evaluations:6d} evals  {rate:6.2f} eval/s  "
                f"HV {hv:.5g}  {left:6.0f} s left")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")


def _prepare_folder(out: Path, resume: bool, resolved: dict, chash: str) -> State | None:
    if resume:
        checkpoint = out / CHECKPOINT
        saved = read_yaml_mapping(out / "config.yaml", "saved configuration") if (out / "config.yaml").is_file() else {}
        if not checkpoint.is_file():
            if saved and saved == resolved:  # stopped during generation 1: start over (same seed, same
                return None                  # population); the archive supplies what had finished
            raise InputError(f"--resume {out}: no {CHECKPOINT} there (nothing to resume)")
        with open(checkpoint, "rb") as f:
            state: State = pickle.load(f)
        if state.config_hash != chash or saved != resolved:
            diffs = _differences(saved, resolved) or ["(the problem's hash differs)"]
            raise InputError(f"--resume {out}: the folder holds a different optimization; differences: "
                             + "; ".join(diffs[:5]) + (" ..." if len(diffs) > 5 else ""))
        return state
    if out.exists() and any(out.iterdir()):
        raise InputError(f"--out {out}: folder exists and is not empty (use --resume to continue it, or another folder)")
    return None  # a fresh folder: written only once the executor has started (see run_optimization)


def run_optimization(config_path: str | Path, overrides: list[str] | None, out: Path | None,
                     workers: int | None = None, scheduler: str | None = None, resume: bool = False,
                     stream: TextIO = sys.stdout) -> int:
    """The whole command: returns the exit code."""
    check_executor_args(workers, scheduler)
    config, loaded = read_optimize_config(config_path, overrides)
    base_data = None
    if config.base:
        system = build_base_system(config)
        try:
            check_design_targets(config, system)
        except InputError as e:
            raise InputError(f"{loaded.path}: {e}") from None
        base_data = system.config.model_dump(mode="json")
    chash = config_hash(config, base_data)
    resolved = {"optimization": config.model_dump(mode="json"), "base": base_data}
    out = Path(out or Path("results") / f"optimize_{Path(config_path).stem}")
    state = _prepare_folder(out, resume, resolved, chash)
    # Start the workers (or reach the scheduler) before writing anything: a refusal there (no
    # scheduler, a worker that cannot load the problem) must not leave a half-made folder behind.
    executor = DaskExecutor(config, scheduler) if scheduler else LocalExecutor(config, workers or 2)
    if state is None:
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "config.yaml", yaml.safe_dump(resolved, sort_keys=False))

    problem = BoundsProblem(config)
    if state is None:
        algorithm = NSGA2(pop_size=config.algorithm.pop_size)
        algorithm.setup(problem, termination=("n_gen", config.algorithm.n_gen), seed=config.algorithm.seed,
                        verbose=False)
        state = State(algorithm=algorithm, reference_point=config.reference_point, config_hash=chash)
    archive = Archive(out / "evaluations.sqlite")
    archive.set_meta("config_hash", chash)
    progress = ProgressLine(stream, config.algorithm.n_gen)
    started = time.perf_counter()
    total_before = state.seconds["total"]  # the sessions before this one (a resumed run)
    simulated = 0
    stop_reason = "n_gen reached"
    try:
        algorithm = state.algorithm
        while algorithm.has_next():
            t0 = time.perf_counter()
            population = algorithm.ask()
            X = population.get("X")
            generation = state.generation + 1
            records: list[dict | None] = [archive.lookup(chash, x) for x in X]
            todo = [i for i, r in enumerate(records) if r is None]

            def finished(k: int, record: dict, todo: list[int] = todo, records: list = records) -> None:
                archive.add(chash, generation, record)
                records[todo[k]] = record

            t1 = time.perf_counter()
            executor.map([X[i] for i in todo], finished)
            t2 = time.perf_counter()
            simulated += len(todo)
            F, G = to_arrays(config, records)
            Evaluator().eval(StaticProblem(problem, F=F, G=G) if G is not None else StaticProblem(problem, F=F),
                             population)
            algorithm.tell(infills=population)
            state.generation = generation
            all_records = archive.rows(chash)
            if state.reference_point is None:
                state.reference_point = automatic_reference(all_records)
            hv = hypervolume(feasible_front(all_records), state.reference_point) if state.reference_point else 0.0
            state.history.append((generation, len(all_records), hv))
            state.seconds["evaluations"] += t2 - t1
            state.seconds["algorithm"] += (t1 - t0) + (time.perf_counter() - t2)
            # checkpointed with the generation, so a killed session's time is not lost on --resume
            state.seconds["total"] = total_before + time.perf_counter() - started
            save_checkpoint(out, state)
            write_outputs(out, config, all_records, state.history, state.reference_point, final=False)
            progress.show(generation, len(all_records), simulated, hv)
            if config.stopping and len(state.history) > config.stopping.window:
                old = state.history[-1 - config.stopping.window][2]
                gain = (hv - old) / hv if hv > 0 else 0.0
                if gain < config.stopping.tolerance:
                    stop_reason = (f"hypervolume gain {gain:.3g} over the last {config.stopping.window} "
                                   f"generations is below {config.stopping.tolerance:g}")
                    break
    finally:
        progress.close()
        replaced, n_workers = executor.replaced, executor.n_workers
        executor.close()
    state.seconds["total"] = total_before + time.perf_counter() - started
    save_checkpoint(out, state)
    all_records = archive.rows(chash)
    write_outputs(out, config, all_records, state.history, state.reference_point, final=True,
                  run_info={"stop_reason": stop_reason, "seconds": state.seconds, "simulated_this_session": simulated,
                            "workers": n_workers, "scheduler": scheduler,
                            "workers_replaced": replaced, "seed": config.algorithm.seed, "config_hash": chash})
    archive.close()
    counts = {s: sum(1 for r in all_records if r["status"] == s) for s in ("ok", "infeasible", "failed")}
    front = feasible_front(all_records)
    print(f"optimize: {state.generation} generations, {len(all_records)} evaluations "
          f"({counts['ok']} ok, {counts['infeasible']} infeasible, {counts['failed']} failed); "
          f"{len(front)} designs on the front; stopped: {stop_reason}", file=stream)
    print(f"  written: {out}/ (pareto.csv, hypervolume.csv, pareto.png, hypervolume.png, evaluations.sqlite, "
          f"config.yaml, run.json)", file=stream)
    return 0

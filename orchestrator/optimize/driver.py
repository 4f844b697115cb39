"""`cosim optimize`: pymoo's NSGA-II over the co-simulation, with an archive that loses nothing.

The loop is pymoo's own ask/tell: the algorithm proposes a population, the executor evaluates the
designs the archive does not already hold, every finished evaluation is committed at once, and the
algorithm is told the results. After every generation a data-only state (state.json: generation,
hypervolume history, timings) is written atomically; `--resume` rebuilds the algorithm by replaying
the archived generations through ask/tell with the same seed (deterministic, no simulation), finds
the evaluations finished since in the archive, and so repeats none and loses none, ending on the same
front as an uninterrupted run. Nothing in a result folder is ever unpickled or imported.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.evaluator import Evaluator
from pymoo.core.problem import Problem
from pymoo.problems.static import StaticProblem

from orchestrator.config.loader import dump_yaml, read_yaml_mapping
from orchestrator.errors import InputError
from orchestrator.folders import LOCK_NAME, FolderLock, refuse_unusable_folder
from orchestrator.optimize.evaluation_archive import Archive, design_key
from orchestrator.optimize.bundle import BaseRun, pack
from orchestrator.optimize.evaluation import FunctionEvaluator, build_base_system, check_design_targets
from orchestrator.optimize.session import (Checkpoint, HypervolumeStall, MaxGenerations, Outputs, Progress, Session,
                                           Stopped)
from orchestrator.optimize.session import run as run_session
from orchestrator.optimize.executors import DaskExecutor, LocalExecutor, check_executor_args
from orchestrator.optimize.front import feasible_front
from orchestrator.optimize.outputs import write_outputs, write_text_atomic
from orchestrator.optimize.spec import OptimizeConfig, config_hash, read_optimize_config
from orchestrator.stop_signals import Interrupted

STATE_FILE = "state.json"


class BoundsProblem(Problem):
    """What pymoo needs to know of the problem: sizes and bounds. Evaluation happens outside (ask/tell)."""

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
    """What the folder keeps besides the archive, as plain data (`state.json`): never code, so a
    resumed folder cannot run anything. The algorithm itself is rebuilt by replaying the archived
    evaluations through pymoo's ask/tell with the same seed, which is deterministic."""

    generation: int = 0
    reference_point: list[float] | None = None
    history: list[tuple[int, int, float]] = field(default_factory=list)  # generation, evaluations, hv
    config_hash: str = ""
    seconds: dict[str, float] = field(default_factory=lambda: {"evaluations": 0.0, "algorithm": 0.0, "total": 0.0})
    evaluations: int = 0  # rows of the archive when the state was written
    stop_reason: str | None = None  # set once the optimization has ended


def save_state(folder: Path, state: State) -> None:
    write_text_atomic(folder / STATE_FILE, json.dumps(asdict(state), indent=1) + "\n")


def load_state(folder: Path) -> State:
    """The folder's state.json, or InputError naming it and what is wrong."""
    path = folder / STATE_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        state = State(**data)
        state.history = [(int(g), int(n), float(hv)) for g, n, hv in state.history]
        if not (isinstance(state.generation, int) and state.generation >= 0 and isinstance(state.config_hash, str)
                and isinstance(state.evaluations, int) and isinstance(state.seconds, dict)):
            raise ValueError("a field has the wrong type")
        state.seconds = {k: float(state.seconds.get(k, 0.0)) for k in ("evaluations", "algorithm", "total")}
        if state.reference_point is not None:
            state.reference_point = [float(v) for v in state.reference_point]
    except (OSError, UnicodeDecodeError, ValueError, TypeError) as e:
        raise InputError(f"--resume {folder}: {path.name} is unreadable or not written by cosim "
                         f"({type(e).__name__}: {e}); the folder cannot be resumed") from None
    return state


def new_algorithm(config: OptimizeConfig, problem: Problem) -> NSGA2:
    algorithm = NSGA2(pop_size=config.algorithm.pop_size)
    algorithm.setup(problem, termination=("n_gen", config.algorithm.n_gen), seed=config.algorithm.seed, verbose=False)
    return algorithm


def tell(config: OptimizeConfig, problem: Problem, algorithm: NSGA2, population: Any, records: list[dict]) -> None:
    F, G = to_arrays(config, records)
    Evaluator().eval(StaticProblem(problem, F=F, G=G) if G is not None else StaticProblem(problem, F=F), population)
    algorithm.tell(infills=population)


def replay(config: OptimizeConfig, problem: Problem, archive: Archive, state: State, out: Path) -> NSGA2:
    """The algorithm after the state's generations, rebuilt from the archive alone (no simulation);
    InputError when the archive lacks a design those generations evaluated."""
    algorithm = new_algorithm(config, problem)
    rows = archive.count(state.config_hash)
    if rows < state.evaluations:
        raise InputError(f"--resume {out}: evaluations.sqlite holds {rows} evaluations of this problem, "
                         f"{STATE_FILE} recorded {state.evaluations}; the archive is not the one of this state "
                         "(restore it, or start a new folder)")
    for generation in range(1, state.generation + 1):
        population = algorithm.ask()
        records = [archive.lookup(state.config_hash, x) for x in population.get("X")]
        missing = sum(r is None for r in records)
        if missing:
            raise InputError(f"--resume {out}: evaluations.sqlite lacks {missing} of the {len(records)} designs "
                             f"of generation {generation}, which {STATE_FILE} records as done; the archive is "
                             "not the one of this state (restore it, or start a new folder)")
        asked = {design_key(x) for x in population.get("X")}
        stray = [key for key in archive.keys_of(state.config_hash, generation) if key not in asked]
        if stray:
            raise InputError(f"--resume {out}: evaluations.sqlite holds {len(stray)} evaluations of generation "
                             f"{generation} that the optimization did not ask for; the archive was changed "
                             "(restore it, or start a new folder)")
        tell(config, problem, algorithm, population, records)
    return algorithm


def _differences(old: Any, new: Any, path: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        found = []
        for key in sorted(set(old) | set(new), key=str):
            found += _differences(old.get(key), new.get(key), f"{path}.{key}" if path else str(key))
        return found
    return [] if old == new else [f"{path}: {old!r} -> {new!r}"]


def _prepare_folder(out: Path, resume: bool, resolved: dict, chash: str) -> State | None:
    """The state to resume from (None: start from generation 1), or InputError before anything is written."""
    if resume:
        saved = read_yaml_mapping(out / "config.yaml", "saved configuration") if (out / "config.yaml").is_file() else {}
        if not (out / STATE_FILE).is_file():
            if saved and saved == resolved:  # stopped during generation 1: start over (same seed, same
                return None                  # population); the archive supplies what had finished
            old = " (its checkpoint.pkl is of an older cosim, which is never loaded)" if (out / "checkpoint.pkl").exists() else ""
            raise InputError(f"--resume {out}: no {STATE_FILE} there (nothing to resume){old}")
        state = load_state(out)
        if state.config_hash != chash or saved != resolved:
            diffs = _differences(saved, resolved) or ["(the problem's hash differs)"]
            raise InputError(f"--resume {out}: the folder holds a different optimization; differences: "
                             + "; ".join(diffs[:5]) + (" ..." if len(diffs) > 5 else ""))
        if not (out / "evaluations.sqlite").is_file():
            raise InputError(f"--resume {out}: evaluations.sqlite is missing, and {STATE_FILE} records "
                             f"{state.evaluations} evaluations; the folder cannot be resumed")
        return state
    refuse_unusable_folder(out, "--out")
    if out.exists() and any(p.name != LOCK_NAME for p in out.iterdir()):
        raise InputError(f"--out {out}: folder exists and is not empty (use --resume to continue it, or another folder)")
    return None  # a fresh folder: written only once the executor has started (see run_optimization)


def check_function_allowed(config: OptimizeConfig, origin: str, allow_code: bool) -> None:
    """InputError unless the config has no `function:` or the user allowed code (--allow-code)."""
    if config.function is None or allow_code:
        return
    module = config.function.partition(":")[0]
    raise InputError(f"{origin}: function: '{config.function}' imports module '{module}' and runs its code: "
                     "a config with a function is a program, not data. Pass --allow-code to run it")


def run_optimization(config_path: str | Path, overrides: list[str] | None, out: Path | None,
                     workers: int | None = None, scheduler: str | None = None, resume: bool = False,
                     stream: TextIO | None = None, allow_code: bool = False) -> int:
    """The whole command: returns the exit code. `allow_code`: the config's `function:` may import a
    module outside cosim (such a config is code, and runs with the user's rights)."""
    stream = stream or sys.stdout
    check_executor_args(workers, scheduler)
    config, loaded = read_optimize_config(config_path, overrides)
    check_function_allowed(config, loaded.origin(("function",)), allow_code)
    base_data, base = None, None
    if config.function:
        FunctionEvaluator(config).check_names()
    if config.base:
        base = BaseRun.load(config)
        system = build_base_system(base)
        try:
            check_design_targets(config, system)
        except InputError as e:
            raise InputError(f"{loaded.path}: {e}") from None
        base_data = system.config.model_dump(mode="json")
    chash = config_hash(config, base_data)
    resolved = {"optimization": config.model_dump(mode="json"), "base": base_data}
    out = Path(out or Path("results") / f"optimize_{Path(config_path).stem}")
    state = _prepare_folder(out, resume, resolved, chash)
    problem = BoundsProblem(config)
    algorithm = None
    if state is not None:
        archive = Archive.open_existing(out / "evaluations.sqlite")
        try:
            algorithm = replay(config, problem, archive, state, out)
        finally:
            archive.close()
    lock = FolderLock(out, "--resume") if resume else None  # after the checks: a refusal writes nothing
    # Start the workers (or reach the scheduler) before writing anything: a refusal there (no
    # scheduler, a worker that cannot load the problem) must not leave a half-made folder behind.
    bundle = pack(config, base)
    executor = DaskExecutor(config, scheduler, bundle=bundle) if scheduler else \
        LocalExecutor(config, workers or 2, bundle=bundle)
    if state is None:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            executor.close()
            raise InputError(f"--out {out}: cannot make the folder ({e.strerror})") from None
        if lock is None:
            lock = FolderLock(out, "--out")
            if (out / "config.yaml").exists():  # another run made the folder while the workers started
                lock.release()
                executor.close()
                raise InputError(f"--out {out}: another cosim optimize started in this folder meanwhile")
        write_text_atomic(out / "config.yaml", dump_yaml(resolved))
        state = State(reference_point=config.reference_point, config_hash=chash)
        algorithm = new_algorithm(config, problem)
    archive = Archive(out / "evaluations.sqlite")
    archive.set_meta("config_hash", chash)
    session = Session(config, problem, algorithm, archive, executor, state, out, tell,
                      seconds_before=state.seconds["total"])
    progress = Progress(stream, config.algorithm.n_gen)
    terminations = [Stopped(state.stop_reason)]
    if config.stopping:
        terminations.append(HypervolumeStall(config.stopping.window, config.stopping.tolerance))
    terminations.append(MaxGenerations(config.algorithm.n_gen))
    interrupted = False
    try:
        stop_reason = run_session(session, terminations, [Checkpoint(save_state), Outputs(), progress])
    except KeyboardInterrupt as e:  # Ctrl-C, SIGTERM or SIGHUP
        interrupted = True
        raise Interrupted(getattr(e, "signum", signal.SIGINT),
                          f"every finished evaluation is in {out / 'evaluations.sqlite'}; 'cosim optimize "
                          f"... --out {out} --resume' continues from generation {state.generation + 1}") from None
    finally:
        progress.close()
        replaced, n_workers = executor.replaced, executor.n_workers
        executor.close(kill=interrupted)
    state.seconds["total"] = session.seconds_before + time.perf_counter() - session.started
    all_records = archive.rows(chash)
    state.evaluations, state.stop_reason = len(all_records), stop_reason
    save_state(out, state)
    write_outputs(out, config, all_records, state.history, state.reference_point, final=True,
                  run_info={"stop_reason": stop_reason, "seconds": state.seconds, "simulated_this_session": session.simulated,
                            "workers": n_workers, "scheduler": scheduler,
                            "workers_replaced": replaced, "seed": config.algorithm.seed, "config_hash": chash})
    archive.close()
    lock.release()
    counts = {s: sum(1 for r in all_records if r["status"] == s) for s in ("ok", "infeasible", "failed")}
    front = feasible_front(all_records)
    print(f"optimize: {state.generation} generations, {len(all_records)} evaluations "
          f"({counts['ok']} ok, {counts['infeasible']} infeasible, {counts['failed']} failed); "
          f"{len(front)} designs on the front; stopped: {stop_reason}", file=stream)
    print(f"  written: {out}/ (pareto.csv, hypervolume.csv, pareto.png, hypervolume.png, evaluations.sqlite, "
          f"config.yaml, run.json)", file=stream)
    return 0

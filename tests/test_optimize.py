"""`cosim optimize` (orchestrator/optimize): NSGA-II against pymoo itself, resume after SIGKILL, worker
faults in native code, a Dask cluster, bad input, and a small XT28 optimization end to end.

Fixtures in tests/fixtures/configs: optimize_zdt1.yaml (a pure function, tests/fixtures/problems.py),
optimize_passive_small.yaml (configs/optimize/passive_track.yaml with
8 s of track, a shorter slope test, pop 6 x 3 generations), optimize_crash_probe.yaml
over xt28_crash_probe.yaml beside it (the crash_probe fixture FMU segfaults or hangs on demand).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.schema import read_run_config
from orchestrator.config.vehicle import load_topology
from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.optimize.evaluation_archive import Archive, design_key
from orchestrator.optimize.driver import BoundsProblem, load_state, replay
from orchestrator.optimize.evaluation import evaluate_design, make_evaluator
from orchestrator.optimize.executors import LocalExecutor
from orchestrator.optimize.spec import OptimizeConfig, read_optimize_config
from orchestrator.paths import configs_dir, project_root
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS

ZDT1 = (FIXTURE_CONFIGS / "optimize_zdt1.yaml", "--allow-code")  # its function is the tests' code
PASSIVE = FIXTURE_CONFIGS / "optimize_passive_small.yaml"
CRASH = FIXTURE_CONFIGS / "optimize_crash_probe.yaml"
POP = 6

# A tip-over limit the slope test of some designs exceeds on the way (their roll settles at
# -0.22 .. -0.27 rad on the 10 deg slope), and a slope constraint some of the rest violate.
LIMITS = ('base_overrides=[experiment.stop=8.0, "experiment.limits={body.roll: [-0.25, 0.25], '
          'body.pitch: [-0.7, 0.7]}"]')
CONSTRAINT = "constraints=[{metric: slope_load_transfer, max: 0.275}]"


def replayed(out: Path):  # noqa: ANN201
    """A finished folder's state and its algorithm, rebuilt from the archive as --resume does."""
    config = OptimizeConfig.model_validate(yaml.safe_load((out / "config.yaml").read_text())["optimization"])
    state = load_state(out)
    archive = Archive.open_existing(out / "evaluations.sqlite")
    try:
        return state, replay(config, BoundsProblem(config), archive, state, out)
    finally:
        archive.close()


def optimize(*args: str | Path) -> int:
    """`cosim optimize ARGS` in this process; the exit code."""
    return main(["optimize", *map(str, args)])


def archive_rows(db: Path) -> list[tuple]:
    """Every archived evaluation, read-only (never creates the file), [] while there is none yet."""
    if not db.is_file():
        return []
    try:
        connection = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5.0)
    except sqlite3.Error:
        return []
    try:
        return connection.execute(
            "SELECT id, generation, design_key, x, objectives, constraints, status, reason, worker, finished "
            "FROM evaluations ORDER BY id").fetchall()
    except sqlite3.Error:  # the table is not created yet
        return []
    finally:
        connection.close()


def records(db: Path) -> list[dict]:
    keys = ("id", "generation", "design_key", "x", "objectives", "constraints", "status", "reason", "worker",
            "finished")
    out = []
    for row in archive_rows(db):
        record = dict(zip(keys, row))
        for k in ("x", "objectives", "constraints"):
            record[k] = json.loads(record[k]) if record[k] else None
        out.append(record)
    return out


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a <= b) and np.any(a < b))


def assert_front_is_non_dominated(folder: Path, objectives: list[str]) -> pd.DataFrame:
    """pareto.csv: no row dominated by another row, nor by any feasible (ok) archived design."""
    front = pd.read_csv(folder / "pareto.csv")
    F = front[objectives].to_numpy()
    for i in range(len(F)):
        for j in range(len(F)):
            assert i == j or not dominates(F[j], F[i]), f"pareto.csv row {i} is dominated by row {j}"
    ok = np.array([r["objectives"] for r in records(folder / "evaluations.sqlite") if r["status"] == "ok"])
    for i in range(len(F)):
        assert not any(dominates(f, F[i]) for f in ok), f"pareto.csv row {i} is dominated by an archived design"
    return front


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file of a folder: its bytes and modification time. SQLite's shared-memory index
    (`*-shm`) is left out: any reader, this test's own included, touches it; it holds no data."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())
            if not p.name.endswith("-shm")}


# ---- 1. the pipeline is pymoo's own NSGA-II ---------------------------------------------------------

def test_zdt1_final_population_equals_pymoo(tmp_path):
    """optimize_zdt1.yaml through `cosim optimize` (2 worker processes, archive, ask/tell,
    checkpoints). Reference: pymoo's own minimize(get_problem("zdt1", n_var=5), NSGA2(pop_size=20),
    ("n_gen", 15), seed=1). The final non-dominated set (X and F) is identical, element by element in
    the same order (measured: bit-identical, 18 designs)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    out = tmp_path / "zdt1"
    assert optimize(*ZDT1, "--out", out, "--workers", "2") == 0
    state, algorithm = replayed(out)
    assert state.generation == 15
    ours_F, ours_X = algorithm.opt.get("F"), algorithm.opt.get("X")

    reference = minimize(get_problem("zdt1", n_var=5), NSGA2(pop_size=20), ("n_gen", 15), seed=1)
    assert ours_F.shape == reference.F.shape
    np.testing.assert_array_equal(ours_F, reference.F)
    np.testing.assert_array_equal(ours_X, reference.X)

    # hypervolume.csv: 15 generations, never decreasing (fixed reference point of the config).
    hv = pd.read_csv(out / "hypervolume.csv")
    assert list(hv["generation"]) == list(range(1, 16))
    assert list(hv["evaluations"]) == [20 * g for g in range(1, 16)]
    assert np.all(np.diff(hv["hypervolume"]) >= 0.0)
    assert 0.0 < hv["hypervolume"].iloc[-1] < 1.1 * 11.0

    front = assert_front_is_non_dominated(out, ["f1", "f2"])
    # ZDT1 itself: f1 = x1 for every design of the front.
    np.testing.assert_array_equal(front["f1"], front["x1"])
    assert len(records(out / "evaluations.sqlite")) == 300


# ---- 2. resume after SIGKILL -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def reference(fmus, tmp_path_factory) -> Path:  # noqa: ARG001 (fmus: the FMUs are built)
    """An uninterrupted run of passive_small.yaml (pop 6, 3 generations, 2 local workers)."""
    out = tmp_path_factory.mktemp("optimize") / "reference"
    assert optimize(PASSIVE, "--out", out, "--workers", "2") == 0
    return out


def kill_when(out: Path, log: Path, condition, resume: bool = False) -> list[tuple]:  # noqa: ANN001
    """Start `cosim optimize` on passive_small.yaml in its own session, SIGKILL its whole process
    group (driver and spawned workers) as soon as `condition(archive rows)` holds; the rows then."""
    db = out / "evaluations.sqlite"
    command = [sys.executable, "-m", "orchestrator", "optimize", str(PASSIVE), "--out", str(out), "--workers", "2"]
    with open(log, "a") as stream:
        process = subprocess.Popen(command + (["--resume"] if resume else []), stdout=stream,
                                   stderr=subprocess.STDOUT, cwd=project_root(), start_new_session=True)
        try:
            deadline = time.monotonic() + 180.0
            while not condition(archive_rows(db)):
                assert process.poll() is None, f"finished before the kill: {log.read_text()}"
                assert time.monotonic() < deadline, "the moment to kill never came"
                time.sleep(0.01)
        finally:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == -signal.SIGKILL
    deadline = time.monotonic() + 10.0
    while True:  # the spawned workers died with the driver
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "a worker process outlived the SIGKILL of its group"
        time.sleep(0.05)
    return archive_rows(db)


def test_resume_after_sigkill_loses_and_repeats_nothing(reference, tmp_path):
    """Kill `cosim optimize` (and its worker processes) with SIGKILL while generation 1 is partly
    evaluated (no checkpoint yet), `--resume` it and kill it again while generation 2 is partly
    evaluated, then `--resume` to the end. Reference: the uninterrupted run of the same config and
    seed. Every evaluation committed before a kill is still there unchanged (same row, same
    `finished` time); none is simulated again (the last session simulates exactly the missing
    ones, and no design is archived twice); the archive holds the same designs with the same
    results as the reference, and pareto.csv and hypervolume.csv are byte-identical to its."""
    expected = records(reference / "evaluations.sqlite")
    n_gen2 = sum(1 for r in expected if r["generation"] == 2)
    assert len(expected) == 3 * POP and n_gen2 == POP

    out, log = tmp_path / "killed", tmp_path / "killed.log"
    db = out / "evaluations.sqlite"
    in_gen = lambda g, rows: sum(1 for r in rows if r[1] == g)  # noqa: E731

    first = kill_when(out, log, lambda rows: 1 <= in_gen(1, rows) < POP)
    assert 1 <= in_gen(1, first) < POP and not (out / "state.json").exists()
    before = kill_when(out, log, lambda rows: 1 <= in_gen(2, rows) < n_gen2, resume=True)
    assert before[:len(first)] == first, "an evaluation committed before the first kill changed or vanished"
    done_gen2 = in_gen(2, before)
    assert in_gen(1, before) == POP and 1 <= done_gen2 < n_gen2
    assert load_state(out).generation == 1  # the last complete generation
    print(f"killed with {len(first)} of {POP} evaluations of generation 1, then with {done_gen2} of "
          f"{n_gen2} of generation 2")

    assert optimize(PASSIVE, "--out", out, "--workers", "2", "--resume") == 0
    after = archive_rows(db)
    assert after[:len(before)] == before, "an evaluation committed before the kill changed or vanished"
    keys = [r[2] for r in after]
    assert len(keys) == len(set(keys)) == len(expected)
    assert set(keys) == {r["design_key"] for r in expected}
    run = json.loads((out / "run.json").read_text())
    assert run["simulated_this_session"] == len(expected) - len(before)  # nothing simulated twice
    seconds = run["seconds"]  # the time split spans both sessions (up to the killed one's checkpoint)
    assert seconds["evaluations"] + seconds["algorithm"] <= seconds["total"]
    # the same results as the reference, design by design
    by_key = {r["design_key"]: r for r in expected}
    for r in records(db):
        ref = by_key[r["design_key"]]
        assert (r["objectives"], r["constraints"], r["status"], r["generation"]) == \
               (ref["objectives"], ref["constraints"], ref["status"], ref["generation"])
    assert (out / "pareto.csv").read_text() == (reference / "pareto.csv").read_text()
    assert (out / "hypervolume.csv").read_text() == (reference / "hypervolume.csv").read_text()
    assert len(pd.read_csv(out / "pareto.csv")) >= 1


def test_resume_of_a_different_problem_is_refused(reference, capsys):
    """`--resume` on a folder made with other base_overrides (experiment.stop 8 -> 7 s): exit 2, the
    message names the difference, and nothing in the folder changes (bytes and mtimes)."""
    rows = archive_rows(reference / "evaluations.sqlite")  # first: reading a WAL database may make its -wal file
    before = snapshot(reference)
    capsys.readouterr()
    assert optimize(PASSIVE, "--out", reference, "--resume", "--set", "base_overrides=[experiment.stop=7.0]") == 2
    err = capsys.readouterr().err
    assert "holds a different optimization" in err
    assert "experiment.stop: 8.0 -> 7.0" in err
    assert snapshot(reference) == before
    assert archive_rows(reference / "evaluations.sqlite") == rows


# ---- 3. faults: a worker that segfaults or hangs in native code ------------------------------------

def test_crash_and_hang_in_native_code_cost_only_their_evaluation(fmus):  # noqa: ARG001
    """crash_probe.yaml: probe.value = 1.0 raises SIGSEGV inside the FMU, 2.0 sleeps forever
    (evaluation.timeout 15 s). Through LocalExecutor(config, workers=2).map: the crash is `failed`
    ('worker process died (killed by SIGSEGV)'), the hang `failed` ('timed out after 15 s'), the two
    others ok with the objectives of an in-process evaluation of the same design (reference,
    exactly); both bad workers were replaced and the executor still evaluates afterwards."""
    config, _ = read_optimize_config(CRASH)
    ok1, crash, ok2, hang = (np.array([0.5, 2.0e5]), np.array([1.0, 2.0e5]), np.array([0.25, 1.5e5]),
                             np.array([2.0, 2.0e5]))
    evaluator = make_evaluator(config)
    expected = {k: evaluate_design(evaluator, x)["objectives"] for k, x in ((0, ok1), (2, ok2))}
    evaluator.close()
    assert all(v is not None for v in expected.values())

    executor = LocalExecutor(config, workers=2)
    try:
        results: dict[int, dict] = {}
        started = time.perf_counter()
        executor.map([ok1, crash, ok2, hang], results.__setitem__)
        elapsed = time.perf_counter() - started
        assert sorted(results) == [0, 1, 2, 3]
        assert results[0]["status"] == results[2]["status"] == "ok", (results[0], results[2])
        assert results[0]["objectives"] == expected[0] and results[2]["objectives"] == expected[2]
        assert results[1]["status"] == "failed"
        assert results[1]["reason"] == "worker process died (killed by SIGSEGV)"
        assert results[1]["x"] == [1.0, 2.0e5] and results[1]["objectives"] is None
        assert results[3]["status"] == "failed"
        assert results[3]["reason"] == "timed out after 15 s"
        assert results[3]["wall_time"] == 15.0
        assert executor.replaced == 2 and executor.n_workers == 2
        assert elapsed < 90.0

        later: dict[int, dict] = {}
        executor.map([ok2, np.array([0.75, 2.5e5])], later.__setitem__)
        assert later[0]["objectives"] == expected[2]
        assert later[1]["status"] == "ok"
        pid = lambda record: int(record["worker"].rsplit(":", 1)[1])  # noqa: E731 ('HOST:PID', 'local:PID')
        dead = {pid(results[1]), pid(results[3])}
        assert len(dead) == 2 and not dead & {pid(later[0]), pid(later[1])}  # the replacements ran these
    finally:
        executor.close()


@pytest.fixture(scope="module")
def two_generations(fmus, tmp_path_factory) -> Path:  # noqa: ARG001
    """passive_small.yaml for 2 generations with a tip-over limit (body.roll within +-0.25 rad, so the
    slope test of soft designs fails) and a tighter slope constraint (some designs infeasible)."""
    out = tmp_path_factory.mktemp("optimize") / "two_generations"
    assert optimize(PASSIVE, "--out", out, "--workers", "2", "--set", "algorithm.n_gen=2",
                    "--set", LIMITS, "--set", CONSTRAINT) == 0
    return out


def test_failed_simulation_is_recorded_and_infeasible(two_generations):
    """A design whose simulation fails (the machine leaves the body.roll limits on the slope) is in
    the archive as failed with the simulator's reason, is infeasible for pymoo (CV > 0 in the
    checkpointed population, as is an infeasible one, and only they), and is not in pareto.csv;
    nor is any infeasible design."""
    rows = records(two_generations / "evaluations.sqlite")
    failed = [r for r in rows if r["status"] == "failed"]
    assert failed, "the limit was meant to fail some designs"
    for r in failed:
        assert r["reason"].startswith("slope test: body.roll left its limits [-0.25, 0.25]"), r["reason"]
        assert r["objectives"] is None and r["constraints"] is None
    front = pd.read_csv(two_generations / "pareto.csv")
    names = [v for v in front.columns if v.startswith(("k_", "c_"))]
    assert len(names) == 6
    status_of = {design_key(r["x"]): r["status"] for r in rows}
    assert all(status_of[design_key(x)] == "ok" for x in front[names].to_numpy())
    assert (front["constraint_slope_load_transfer"] <= 0.275).all()

    _, algorithm = replayed(two_generations)
    judged = [status_of[design_key(individual.X)] for individual in algorithm.pop]
    for individual, status in zip(algorithm.pop, judged):
        assert (individual.CV[0] > 0.0) == (status != "ok"), status
    assert "failed" in judged or "failed" in status_of.values()
    for individual in algorithm.opt:
        assert status_of[design_key(individual.X)] == "ok"


# ---- 3b. the static slope test -----------------------------------------------------------------------

def _slope_evaluator(**slope):
    config, _ = read_optimize_config(PASSIVE)
    return make_evaluator(config.model_copy(update={"slope": config.slope.model_copy(update=slope)}))


QUASI_STATIC = {"ramp": 30.0, "settle": 10.0, "average": 1.0}  # a tilt slow enough to set nothing swinging


@pytest.mark.parametrize("corner", ["lower", "upper"])
def test_slope_test_reaches_the_static_equilibrium(fmus, corner):  # noqa: ARG001
    """The optimizer's slope test (dynamic relaxation: relaxation_rate 3 1/s, 4 ms step, 0.5 s tilt,
    5 s settle) against the quasi-static equilibrium of a 30 s tilt, at the softest and least damped
    corner of the box (k 50 kN/m, c 2 kN s/m, the slowest to settle) and at the stiffest. The tires
    hold the machine laterally where it stands and relax as they roll, so only a tilt that sets
    nothing swinging reaches the quasi-static state. Statics also require the vertical tire forces to
    carry the weight (the run starts at rest on the flat, where the tire forces are the weight), and
    the stiffest machine's transfer to be about a rigid one's, 2 h tan(10 deg) / track."""
    from orchestrator.optimize.evaluation import design_parameters

    fast = _slope_evaluator()
    slow = _slope_evaluator(**QUASI_STATIC)
    try:
        config = fast.config
        x = np.array([getattr(v, corner) for v in config.variables])
        parameters = design_parameters(config, x)
        response, reference = fast.slope_response(parameters), slow.slope_response(parameters)
        assert response["slope_load_transfer"] == pytest.approx(reference["slope_load_transfer"], abs=2e-3)
        assert response["slope_roll"] == pytest.approx(reference["slope_roll"], abs=2e-3)
        run_config, loaded = read_run_config(config.base, [*fast.slope.overrides, "record.signals=[tire.tire_fz_*]"])
        with Simulator(build_system(run_config, loaded)) as simulator:
            result = simulator.run(parameters=parameters)
        n = int(round(config.slope.average / config.slope.step))
        forces = [name for name in result.columns if name.startswith("tire.tire_fz_")]
        assert len(forces) == len(load_topology().names)
        total = sum(result.signal(name)[-n:].mean() for name in forces)
        weight = sum(result.signal(name)[0] for name in forces)  # at rest on the flat
        assert total == pytest.approx(weight, rel=1e-3)
        if corner == "upper":
            assert 0.22 < response["slope_load_transfer"] < 0.28
        print(f"{corner}: load transfer {response['slope_load_transfer']:.5f} "
              f"(0.5 s tilt) vs {reference['slope_load_transfer']:.5f} (30 s tilt); roll "
              f"{response['slope_roll']:.5f} vs {reference['slope_roll']:.5f} rad")
    finally:
        fast.close()
        slow.close()


def test_semiactive_slope_test_with_a_passive_damper_is_the_controllers_equilibrium(fmus):  # noqa: ARG001
    """semiactive_egh_track.yaml sets c_max = c_min in the slope test (slope.parameters): at rest the
    damper's force vanishes, so the equilibrium is the springs'. References: the quasi-static 30 s
    tilt with the same damper, and the controller itself on the slope for 120 s (near rest it asks for
    c_max and creeps, c_max / k = 6 s at the softest spring; on its way its rolling tires relax, so its
    equilibrium differs a little). The softest corner of the box, the slowest to settle."""
    from orchestrator.optimize.evaluation import design_parameters

    config, _ = read_optimize_config(configs_dir() / "optimize" / "semiactive_egh_track.yaml")
    assert config.slope.parameters == {"susp.c_max": 1000.0}
    fast = make_evaluator(config)
    quasi_static = make_evaluator(config.model_copy(update={"slope": config.slope.model_copy(update=QUASI_STATIC)}))
    controller = make_evaluator(config.model_copy(update={"slope": config.slope.model_copy(
        update={"settle": 120.0, "parameters": {}})}))
    try:
        parameters = design_parameters(config, np.array([v.lower for v in config.variables]))
        response = fast.slope_response(parameters)
        slow, own = quasi_static.slope_response(parameters), controller.slope_response(parameters)
        print(f"semi-active, softest corner: load transfer {response['slope_load_transfer']:.5f} "
              f"(passive damper) vs {slow['slope_load_transfer']:.5f} (30 s tilt), "
              f"{own['slope_load_transfer']:.5f} (controller, 120 s)")
        assert response["slope_load_transfer"] == pytest.approx(slow["slope_load_transfer"], abs=2e-3)
        assert response["slope_load_transfer"] == pytest.approx(own["slope_load_transfer"], abs=1e-2)
        assert response["slope_roll"] == pytest.approx(slow["slope_roll"], abs=2e-3)
    finally:
        fast.close()
        quasi_static.close()
        controller.close()


def test_slope_parameter_that_is_a_design_variable_or_unknown_is_refused(tmp_path, capsys, fmus):  # noqa: ARG001
    assert optimize(PASSIVE, "--out", tmp_path / "a", "--set", "slope.parameters={susp.k_front: 1.0}") == 2
    assert "slope.parameters: 'susp.k_front' is driven by design variable 'k_front'" in capsys.readouterr().err
    assert optimize(PASSIVE, "--out", tmp_path / "b", "--set", "slope.parameters={susp.c_maxx: 1.0}") == 2
    assert "slope.parameters: 'susp.c_maxx': susp has no parameter 'c_maxx'" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


# ---- 4. Dask --------------------------------------------------------------------------------------

def test_dask_cluster_gives_the_local_results(reference, tmp_path):
    """passive_small.yaml through `--scheduler` on a real LocalCluster (loopback, 2 worker processes,
    no retries). Reference: the local run. Both Dask workers evaluated designs; the archive holds the
    same designs with the same results, and pareto.csv is byte-identical."""
    import dask
    from distributed import LocalCluster

    out = tmp_path / "dask"
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            workers = set(cluster.scheduler_info["workers"])
            assert optimize(PASSIVE, "--out", out, "--scheduler", cluster.scheduler_address) == 0
    rows = records(out / "evaluations.sqlite")
    used = {r["worker"] for r in rows}
    assert used == workers and len(workers) == 2
    expected = {r["design_key"]: r for r in records(reference / "evaluations.sqlite")}
    assert {r["design_key"] for r in rows} == set(expected)
    for r in rows:
        ref = expected[r["design_key"]]
        assert (r["objectives"], r["constraints"], r["status"]) == \
               (ref["objectives"], ref["constraints"], ref["status"])
    assert (out / "pareto.csv").read_text() == (reference / "pareto.csv").read_text()
    run = json.loads((out / "run.json").read_text())
    assert run["scheduler"].startswith("tcp://127.0.0.1:") and run["workers"] == 2


def _unshared_mount_prefix() -> list[str] | None:
    """`unshare` options that give a child its own mount namespace here (as root, or as a user in a
    user namespace), or None where the kernel or the sandbox allows neither."""
    for options in (["-m"], ["-r", "-m"]):
        probe = subprocess.run(["unshare", *options, "sh", "-c", "mount -t tmpfs tmpfs /mnt"], capture_output=True)
        if probe.returncode == 0:
            return ["unshare", *options]
    return None


def test_a_dask_worker_that_cannot_see_the_project_gives_the_same_archive(reference, tmp_path):
    """A Dask worker in its own mount namespace, where the project folder is an empty tmpfs: it has
    the code (a copy of the package and the FMI headers, as an installed cosim has) but none of the
    configs, FMUs or road files. passive_small.yaml through --scheduler: the worker evaluates every
    design from the shipped bundle (its files in the worker's own cache), and the archive and
    pareto.csv equal the local run's."""
    import dask
    from distributed import Client, LocalCluster

    prefix = _unshared_mount_prefix() if shutil.which("unshare") else None
    if prefix is None:
        pytest.skip("needs a mount namespace (unshare -m, or unshare -r -m)")
    root = project_root()
    code = tmp_path / "code"
    shutil.copytree(root / "orchestrator", code / "orchestrator", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(root / "fmu_src" / "common", code / "fmu_src" / "common")
    shutil.copytree(root / "build" / "native", code / "build" / "native")
    out = tmp_path / "unseen"
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
            script = (f"mount -t tmpfs tmpfs {root} && exec {sys.executable} -m distributed.cli.dask_worker "
                      f"{cluster.scheduler_address} --nworkers 1 --nthreads 1 --no-nanny --no-dashboard")
            env = {**os.environ, "PYTHONPATH": str(code), "COSIM_CACHE": str(tmp_path / "cache"),
                   "HOME": str(tmp_path)}
            worker = subprocess.Popen([*prefix, "sh", "-c", script], cwd=tmp_path, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
            try:
                with Client(cluster.scheduler_address) as client:
                    client.wait_for_workers(1, timeout=120)
                    seen = client.run(lambda: [os.path.exists(root / "configs"), os.path.exists(root / "fmus")])
                    assert list(seen.values()) == [[False, False]], seen  # the worker sees no project
                    address = next(iter(seen))
                assert optimize(PASSIVE, "--out", out, "--scheduler", cluster.scheduler_address) == 0
            finally:
                os.killpg(worker.pid, signal.SIGTERM)
                worker.wait(timeout=30)
    rows = records(out / "evaluations.sqlite")
    assert {r["worker"] for r in rows} == {address}
    expected = {r["design_key"]: r for r in records(reference / "evaluations.sqlite")}
    assert {r["design_key"] for r in rows} == set(expected)
    for r in rows:
        ref = expected[r["design_key"]]
        assert (r["objectives"], r["constraints"], r["status"]) == (ref["objectives"], ref["constraints"], ref["status"])
    assert (out / "pareto.csv").read_text() == (reference / "pareto.csv").read_text()
    assert sorted(p.name for p in (tmp_path / "cache").iterdir())  # the files came through the bundle


def test_dask_scheduler_that_does_not_answer(tmp_path, capsys):
    """--scheduler on a loopback port nobody listens on: exit 2 within about 10 s (the connect
    timeout), a message saying how to start one, and no result folder."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "nowhere"
    started = time.perf_counter()
    assert optimize(*ZDT1, "--out", out, "--scheduler", f"tcp://127.0.0.1:{port}") == 2
    elapsed = time.perf_counter() - started
    err = capsys.readouterr().err
    assert f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answered within 10 s" in err
    assert "dask scheduler" in err
    assert elapsed < 15.0, elapsed
    assert not out.exists()


# ---- 5. bad input: exit 2, nothing written ---------------------------------------------------------

def _variant(tmp_path: Path, variables: list[dict]) -> Path:
    path = tmp_path / "variant.yaml"
    path.write_text(yaml.safe_dump({"include": str(PASSIVE), "variables": variables}))
    return path


@pytest.mark.parametrize("lower, upper", [(350000.0, 50000.0), (200000.0, 200000.0)])
def test_bounds_lower_not_below_upper(tmp_path, capsys, lower, upper):
    config = _variant(tmp_path, [{"name": "k_front", "lower": lower, "upper": upper, "drives": ["susp.k_front"]}])
    out = tmp_path / "out"
    assert optimize(config, "--out", out) == 2
    err = capsys.readouterr().err
    assert f"variable 'k_front': lower {lower} must be below upper {upper}" in err
    assert str(config) in err
    assert not out.exists()


def test_variable_driving_an_unknown_parameter(tmp_path, capsys, fmus):  # noqa: ARG001
    config = _variant(tmp_path, [{"name": "k", "lower": 1.0, "upper": 2.0, "drives": ["susp.k_frnt"]}])
    out = tmp_path / "out"
    assert optimize(config, "--out", out) == 2
    err = capsys.readouterr().err
    assert "'k' drives 'susp.k_frnt': susp has no parameter 'k_frnt' (did you mean 'k_front'?)" in err
    assert not out.exists()
    config = _variant(tmp_path, [{"name": "k", "lower": 1.0, "upper": 2.0, "drives": ["sups.k_front"]}])
    assert optimize(config, "--out", out) == 2
    assert "unknown component 'sups' (did you mean 'susp'?)" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("override, expected", [
    ("slope.ramps=1", "slope.ramps: unknown key (did you mean 'ramp'?); expected one of enabled, angle_deg, ramp"),
    ("algorithm.pop_size=-1", "algorithm.pop_size: Input should be greater than or equal to 2 (found -1)"),
    ("evaluation.timeot=5", "evaluation.timeot: unknown key (did you mean 'timeout'?); expected one of timeout, penalty"),
])
def test_bad_key_or_value_is_named_with_the_nearest_key(tmp_path, capsys, override, expected):
    assert optimize(PASSIVE, "--out", tmp_path / "out", "--set", override) == 2
    err = capsys.readouterr().err
    assert f"--set: {expected}" in err, err
    assert not (tmp_path / "out").exists()


def test_objective_that_is_not_a_metric(tmp_path, capsys, fmus):  # noqa: ARG001
    out = tmp_path / "out"
    assert optimize(PASSIVE, "--out", out, "--set", "objectives=[a_v, tire_force_rms]") == 2
    err = capsys.readouterr().err
    assert "objectives.1: 'tire_force_rms' is not a metric (did you mean 'tire_force_rms_sum'?)" in err
    assert not out.exists()


def test_out_folder_not_empty_without_resume(tmp_path, capsys):
    out = tmp_path / "used"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    before = snapshot(out)
    assert optimize(*ZDT1, "--out", out) == 2
    assert "folder exists and is not empty (use --resume" in capsys.readouterr().err
    assert snapshot(out) == before


# ---- 6. a two-generation XT28 optimization end to end ----------------------------------------------

def test_two_generation_xt28_optimization_outputs(two_generations):
    """The folder of a 2-generation passive_track optimization (pop 6, 8 s of track): every output
    is there and consistent with the archive; the archive is in WAL mode; run.json has the statuses,
    the evaluation rate and the time split."""
    out = two_generations
    for name in ("pareto.csv", "hypervolume.csv", "pareto.png", "hypervolume.png", "config.yaml", "run.json",
                 "evaluations.sqlite", "state.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for name in ("pareto.png", "hypervolume.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*tmp*")), "a temporary file was left behind"

    with sqlite3.connect(out / "evaluations.sqlite") as connection:
        assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    rows = records(out / "evaluations.sqlite")
    assert len(rows) == 2 * POP
    assert [sum(1 for r in rows if r["generation"] == g) for g in (1, 2)] == [POP, POP]
    counts = {s: sum(1 for r in rows if r["status"] == s) for s in ("ok", "infeasible", "failed")}
    assert sum(counts.values()) == 2 * POP and min(counts.values()) >= 1, counts

    run = json.loads((out / "run.json").read_text())
    assert run["statuses"] == counts
    assert run["generations"] == 2 and run["evaluations"] == 2 * POP
    assert run["stop_reason"] == "n_gen reached" and run["workers"] == 2 and run["workers_replaced"] == 0
    assert run["simulated_this_session"] == 2 * POP and run["seed"] == 1
    seconds = run["seconds"]
    assert set(seconds) == {"evaluations", "algorithm", "total"}
    assert 0.0 < seconds["evaluations"] and 0.0 < seconds["algorithm"]
    assert seconds["evaluations"] + seconds["algorithm"] <= seconds["total"]
    assert run["evaluations_per_second"] == pytest.approx(2 * POP / seconds["total"])
    assert run["mean_evaluation_seconds"] > 0.0

    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["optimization"]["algorithm"]["n_gen"] == 2
    assert saved["base"]["experiment"]["stop"] == 8.0
    assert saved["base"]["experiment"]["limits"]["body.roll"] == [-0.25, 0.25]

    hv = pd.read_csv(out / "hypervolume.csv")
    assert list(hv["generation"]) == [1, 2] and list(hv["evaluations"]) == [POP, 2 * POP]
    assert np.all(np.diff(hv["hypervolume"]) >= 0.0)

    front = assert_front_is_non_dominated(out, ["a_v", "tire_force_rms_sum"])
    assert 1 <= len(front) <= counts["ok"]
    assert list(front.columns[:6]) == ["k_front", "k_middle", "k_rear", "c_front", "c_middle", "c_rear"]


def test_a_function_that_does_not_import_is_refused_before_the_workers_start(tmp_path, capsys):
    """zdt1.yaml with a function that does not import: the driver tries the function once before
    starting any worker; exit 2 naming it, and no result folder."""
    out = tmp_path / "out"
    assert optimize(*ZDT1, "--out", out, "--set", "function=tests.fixtures.problems:zdt9") == 2
    err = capsys.readouterr().err
    assert "cannot import 'tests.fixtures.problems:zdt9'" in err
    assert not out.exists()


def test_a_machine_that_is_not_the_xt28_optimizes_from_a_config_alone(tmp_path, fmus):  # noqa: ARG001
    """tests/fixtures/configs/quarter_car_optimize.yaml: the quarter-vehicle fixture (one wheel, no seat, no
    topology: section) through `cosim optimize`, the slope test off, with no code for it. Every
    evaluation succeeds with a physical answer: the vertical weighted acceleration of the sprung mass
    on class C at 3 m/s is a few tenths of a m/s2, the dynamic tire load a few percent of the static."""
    out = tmp_path / "quarter"
    assert main(["optimize", str(FIXTURE_CONFIGS / "quarter_car_optimize.yaml"),
                 "--out", str(out), "--workers", "1"]) == 0
    with sqlite3.connect(out / "evaluations.sqlite") as connection:
        records = [{"status": s, "objectives": json.loads(f) if f else None}
                   for s, f in connection.execute("SELECT status, objectives FROM evaluations")]
    assert len(records) == 12 and all(r["status"] == "ok" for r in records)
    a_wz = [r["objectives"][0] for r in records]
    tire = [r["objectives"][1] for r in records]
    assert all(0.02 < a < 1.0 for a in a_wz) and len(set(a_wz)) == len(a_wz)
    assert all(100.0 < f < 0.2 * 47_000 for f in tire)
    front = pd.read_csv(out / "pareto.csv")
    assert list(front.columns[:4]) == ["k_front", "c_front", "a_wz", "tire_force_rms_sum"] and len(front) >= 1


def test_a_worker_that_cannot_load_the_problem_stops_the_executor(tmp_path, monkeypatch, fmus):  # noqa: ARG001
    """A bundle whose shipped FMU is damaged on the way: the worker refuses at start, and the
    executor raises bad input naming the worker's reason (the FMU), with no worker left running."""
    from orchestrator.optimize.bundle import pack

    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    config, _ = read_optimize_config(PASSIVE)
    bundle = pack(config)
    digest = next(d for d, content in bundle.files.items() if content[:2] == b"PK")  # an FMU (a zip)
    bundle.files[digest] = b"not an FMU"
    with pytest.raises(InputError, match="worker could not load the problem: .*\\.fmu"):
        LocalExecutor(config, 1, bundle=bundle)

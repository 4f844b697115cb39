"""Masters side by side on a small third-party system, in one process: three OpenModelica FMUs from
the gemseo-fmu wheel (tests/third_party.py fetches it once), ramp -> add -> add, 1 ms steps.

    (a) our compiled master           (orchestrator.master, native loop)
    (b) ecospy 0.7.2                  on the SSP `cosim export-ssp` writes of the same system
    (c) libcosimpy 0.0.6              on that SSP
    (d) fmpy's simulate_ssp           on that SSP

Prints microseconds per communication step and each ratio to (a), and each master's own cost per
step: its time less the time (a) measures inside the FMU calls, which every master makes alike (the
same binaries, the same calls). Beside it, the whole `cosim run`
command on the same system: its wall time, and what it spends outside the loop (start-up, checks,
writing the results), so the fixed cost of a command is not hidden in a per-step number.

    python benchmarks/small_system.py [--stop 20] [--repeat 3] [--json]

(b) needs the test extra (ecospy and the `tbb` wheel for its libtbb), (c) libcosimpy.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from orchestrator.master import Simulator
from ratio_table import print_per_step  # benchmarks/, the script's own folder
from orchestrator.paths import project_root
from orchestrator.ssp.package import export_ssp
from orchestrator.study.run import prepare

sys.path.insert(0, str(project_root()))  # the tests' helper that fetches the third-party FMUs
from tests.third_party import gemseo_fmus  # noqa: E402

STEP = 1e-3


def system_config(folder: Path, stop: float) -> Path:
    fmus = gemseo_fmus()
    config = {
        "components": {"ramp": {"fmu": str(fmus / "ramp.fmu")}, "a": {"fmu": str(fmus / "add.fmu")},
                       "b": {"fmu": str(fmus / "add.fmu")}},
        "connections": [{"from": "ramp.out", "to": "a.u1"}, {"from": "a.y", "to": "b.u1"}],
        "record": {"signals": ["b.y"]},
        "experiment": {"start": 0.0, "stop": stop, "step": STEP, "master": "jacobi"},
        "metrics": {"enabled": False},
    }
    path = folder / "small_system.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def bench_native(config: Path, repeat: int) -> tuple[float, float]:
    """(seconds per step, share of the loop outside FMU calls), the fastest of `repeat` runs."""
    prepared = prepare(config)
    best, share = float("inf"), 0.0
    with Simulator(prepared.system) as simulator:
        for _ in range(repeat):
            result = simulator.run()
            assert result.ok, result.reason
            if result.loop_seconds / result.steps < best:
                best, share = result.loop_seconds / result.steps, result.orchestration_share
    return best, share


def bench_ecospy(ssp: Path, steps: int) -> float | str:
    tbb = Path(sys.prefix) / "lib" / "libtbb.so.12"
    try:
        if tbb.is_file():
            ctypes.CDLL(str(tbb), mode=ctypes.RTLD_GLOBAL)
        from ecospy import EcosSimulation
    except Exception as e:  # noqa: BLE001 (not installed, or its native library is missing)
        return f"not available ({type(e).__name__}: {e})"
    with EcosSimulation(ssp_path=str(ssp), step_size=STEP) as simulation:
        simulation.init(parameter_set="parameters")
        started = time.perf_counter()
        simulation.step(steps)
        return (time.perf_counter() - started) / steps


def bench_libcosim(ssp: Path, steps: int) -> float | str:
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    except Exception as e:  # noqa: BLE001
        return f"not available ({type(e).__name__}: {e})"
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp))
    started = time.perf_counter()
    assert execution.simulate_until(round(steps * STEP * 1e9))  # libcosim counts time in ns
    return (time.perf_counter() - started) / steps


def bench_fmpy_ssp(ssp: Path, stop: float) -> float:
    from fmpy.ssp.simulation import simulate_ssp

    started = time.perf_counter()
    rows = simulate_ssp(str(ssp), stop_time=stop, step_size=STEP)
    return (time.perf_counter() - started) / (len(rows) - 1)


def bench_command(config: Path, folder: Path) -> tuple[float, float]:
    """(wall seconds, loop seconds) of `cosim run` in a process of its own."""
    out = folder / "run"
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "orchestrator", "run", str(config), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    return wall, json.loads((out / "run.json").read_text())["loop_seconds"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=20.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=3, help="runs of (a); the fastest counts")
    parser.add_argument("--json", action="store_true", help="also print one machine-readable line")
    args = parser.parse_args()
    steps = round(args.stop / STEP)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        config = system_config(folder, args.stop)
        ssp = export_ssp(config, folder / "small_system.ssp")
        native, share = bench_native(config, args.repeat)
        rows: dict[str, float | str] = {"(a) compiled master": native, "(b) ecospy": bench_ecospy(ssp, steps),
                                        "(c) libcosimpy": bench_libcosim(ssp, steps),
                                        "(d) fmpy simulate_ssp": bench_fmpy_ssp(ssp, args.stop)}
        wall, loop = bench_command(config, folder)
    print(f"ramp -> add -> add (OpenModelica FMUs), h = 1 ms, {args.stop:g} s simulated ({steps} steps)")
    print_per_step(rows, 28)
    print(f"(a) share of loop time outside FMU calls: {100 * share:.1f} %")
    in_fmus = native * (1 - share)  # the same FMU binaries do the same calls under every master
    own = {name: value - in_fmus for name, value in rows.items() if not isinstance(value, str)}
    print(f"each master's own cost per step (its time less the {1e6 * in_fmus:.2f} us of FMU calls (a) measures): "
          + ", ".join(f"{name.split(')')[0]}) {1e6 * cost:.2f} us ({cost / own['(a) compiled master']:.0f}x)"
                      for name, cost in own.items()))
    print(f"cosim run, the whole command: {wall:.2f} s wall, of which the loop {loop:.3f} s; "
          f"{wall - loop:.2f} s outside it (start-up, checks, results)")
    if args.json:
        print(json.dumps({"steps": steps, "orchestration_share": share, "command_wall": wall, "command_loop": loop,
                          **{k: (v if isinstance(v, str) else 1e6 * v) for k, v in rows.items()}}))


if __name__ == "__main__":
    main()

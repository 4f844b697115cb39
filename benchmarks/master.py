"""Masters side by side on the XT28 passive system over the test track, 1 ms step, in one process.

    (a) our compiled master          (orchestrator.master, native loop)
    (b) our Python reference master  (the same algorithm, one fmpy call at a time)
    (c) fmpy's simulate_ssp          (fmpy's own Jacobi SSP master) on the exported SSP
    (d) ecospy                       (Ecos, C++ co-simulation engine) on the same SSP, if it loads

Prints microseconds per communication step, the ratio of each to (a), and the share of (a)'s loop
time spent outside FMU calls. Absolute times drift on a shared machine; the ratios, measured in one
run, are what to read.

    python benchmarks/master.py [--stop 75] [--repeat 3] [--skip-slow] [--json]

(d) needs ecospy and its runtime library libtbb: the test extra installs both (`pip install -e '.[test]'`).
fmpy's SSP master cannot set String parameters, so in (c) the road runs in its default mode (an
ISO 8608 profile instead of the obstacle track); a step costs the road one interpolation either way.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.master import Simulator
from ratio_table import print_per_step  # benchmarks/, the script's own folder
from orchestrator.paths import configs_dir
from orchestrator.study.run import prepare

CONFIG = configs_dir() / "runs" / "passive_track.yaml"


def bench_native(overrides: list[str], repeat: int) -> tuple[float, float, int]:
    prepared = prepare(CONFIG, overrides)
    with Simulator(prepared.system) as simulator:
        best, share, steps = float("inf"), 0.0, 0
        for _ in range(repeat):
            result = simulator.run()
            assert result.ok, result.reason
            per_step = result.loop_seconds / result.steps
            if per_step < best:
                best, share, steps = per_step, result.orchestration_share, result.steps
    return best, share, steps


def bench_reference(overrides: list[str]) -> tuple[float, int]:
    prepared = prepare(CONFIG, overrides)
    with Simulator(prepared.system) as simulator:
        result = simulator.run(master="reference")
        assert result.ok, result.reason
    return result.loop_seconds / result.steps, result.steps


def bench_fmpy_ssp(ssp: Path, stop: float) -> tuple[float, int]:
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import ParameterSet, read_ssv

    parameters = read_ssv(str(ssp), "resources/parameters.ssv")
    numeric = ParameterSet(name=parameters.name)
    numeric.parameters = [p for p in parameters.parameters if p.type in ("Real", "Integer")]
    started = time.perf_counter()
    rows = simulate_ssp(str(ssp), stop_time=stop, step_size=1e-3, parameter_set=numeric)
    return (time.perf_counter() - started) / len(rows), len(rows)


def bench_ecospy(ssp: Path, stop: float) -> tuple[float, int] | str:
    tbb = Path(sys.prefix) / "lib" / "libtbb.so.12"  # ecospy's library needs oneTBB (the test extra's `tbb` wheel)
    try:
        if tbb.is_file():
            ctypes.CDLL(str(tbb), mode=ctypes.RTLD_GLOBAL)
        from ecospy import EcosSimulation
    except Exception as e:  # not installed, or its native library is missing
        return f"not available ({type(e).__name__}: {e})"
    steps = int(round(stop / 1e-3))
    with EcosSimulation(ssp_path=str(ssp), step_size=1e-3) as simulation:
        simulation.init(parameter_set="parameters")
        started = time.perf_counter()
        simulation.step(steps)
        elapsed = time.perf_counter() - started
    return elapsed / steps, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=75.0, help="simulated seconds (>= 60 for the table in docs/benchmarks.md)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of (a); the fastest counts")
    parser.add_argument("--skip-slow", action="store_true", help="skip (b) and (c)")
    parser.add_argument("--json", action="store_true", help="also print one machine-readable line")
    args = parser.parse_args()
    overrides = [f"experiment.stop={args.stop}"]

    rows: dict[str, float | str] = {}
    native, share, steps = bench_native(overrides, args.repeat)
    rows["(a) compiled master"] = native
    if not args.skip_slow:
        rows["(b) Python reference master"] = bench_reference(overrides)[0]
    from orchestrator.ssp.package import export_ssp

    with tempfile.TemporaryDirectory() as folder:
        ssp = export_ssp(CONFIG, Path(folder) / "xt28_passive_track.ssp", overrides)
        if not args.skip_slow:
            rows["(c) fmpy simulate_ssp"] = bench_fmpy_ssp(ssp, args.stop)[0]
        ecos = bench_ecospy(ssp, args.stop)
        rows["(d) ecospy"] = ecos if isinstance(ecos, str) else ecos[0]

    print(f"XT28 passive, test track, h = 1 ms, {args.stop:g} s simulated ({steps} steps)")
    print_per_step(rows, 32)
    print(f"(a) share of loop time outside FMU calls: {100 * share:.1f} %")
    if args.json:
        print(json.dumps({"stop": args.stop, "steps": steps, "orchestration_share": share,
                          **{k: (v if isinstance(v, str) else 1e6 * v) for k, v in rows.items()}}))


if __name__ == "__main__":
    main()

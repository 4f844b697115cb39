"""Reuse of one loaded system across many runs (the optimizer's path), measured.

2 000 reset-and-run cycles of the XT28 passive system (configs/runs/passive_iso_f.yaml, 1 s simulated
each, the suspension stiffness changed every run): the FMUs are extracted and loaded once, each run
resets them (fmi2Reset), applies new parameters, initializes and steps. Prints the resident memory
growth and whether the last run with the first run's parameters gives the first run's numbers.

    python benchmarks/reuse.py [--runs 2000] [--stop 1.0] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from orchestrator.master import Simulator
from orchestrator.paths import configs_dir
from orchestrator.study.run import prepare


def resident_mb() -> float:
    with open(f"/proc/{os.getpid()}/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--stop", type=float, default=1.0, help="simulated seconds per run")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    prepared = prepare(configs_dir() / "runs" / "passive_iso_f.yaml", [f"experiment.stop={args.stop}"])
    stiffness = [150_000.0, 200_000.0, 250_000.0]
    with Simulator(prepared.system) as simulator:
        first = simulator.run(parameters={("susp", "k_front"): stiffness[0]})
        after_first = resident_mb()
        started = time.perf_counter()
        for run in range(1, args.runs - 1):
            result = simulator.run(parameters={("susp", "k_front"): stiffness[run % 3]})
            assert result.ok, result.reason
        last = simulator.run(parameters={("susp", "k_front"): stiffness[0]})
        elapsed = time.perf_counter() - started
        after_last = resident_mb()
    same = bool(np.array_equal(first.values, last.values))
    row = {
        "runs": args.runs,
        "simulated_seconds_per_run": args.stop,
        "rss_after_first_mb": round(after_first, 1),
        "rss_after_last_mb": round(after_last, 1),
        "rss_growth_mb": round(after_last - after_first, 2),
        "last_equals_first": same,
        "seconds_per_run": elapsed / (args.runs - 1),
    }
    if args.json:
        print(json.dumps(row))
        return
    print(f"{args.runs} reset-and-run cycles, {args.stop:g} s simulated each ({row['seconds_per_run'] * 1e3:.1f} ms per run)")
    print(f"  resident memory after run 1: {after_first:.1f} MB, after run {args.runs}: {after_last:.1f} MB "
          f"(growth {after_last - after_first:+.2f} MB; target < 20 MB)")
    print(f"  run {args.runs} equals run 1 bit for bit: {same}")


if __name__ == "__main__":
    main()

"""How much a second worker can give on this machine: kernels alone and two at once, side by side.

For each workload the same work runs once alone, then in two processes at the same time; the
throughput of two is 2 x (time alone) / (time of each in parallel). Workloads:

    registers   a C loop of multiply-adds that touches no memory
    cholesky    a C loop factoring and solving a 12 x 12 system held in L1 (no code of ours)
    evaluation  one optimization evaluation of configs/optimize/passive_track.yaml (ours)

If the first gives about 2.0 and the second well under, the machine, not our process model, sets
the ceiling for code that touches memory; benchmarks/optimize.py's 2-worker ratio is to be read
against the third.

    python benchmarks/parallel_ceiling.py [--json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
from pathlib import Path

import orchestrator  # noqa: F401  (first: one BLAS thread per process, as in `cosim optimize`)

KERNELS = Path(__file__).with_name("parallel_ceiling.c")
WORK = {"registers": 150_000_000, "cholesky": 1_500_000}
EVALUATIONS = 12


def _run(workload: str, start: mp.Barrier, out: mp.Queue) -> None:  # noqa: ANN001
    import numpy as np

    if workload == "evaluation":
        from orchestrator.optimize.evaluation import evaluate_design, make_evaluator
        from orchestrator.optimize.spec import read_optimize_config
        from orchestrator.paths import configs_dir

        config, _ = read_optimize_config(configs_dir() / "optimize" / "passive_track.yaml")
        evaluator = make_evaluator(config)
        x = np.array([(v.lower + v.upper) / 2 for v in config.variables])
        evaluate_design(evaluator, x)  # warm
        start.wait()
        t0 = time.perf_counter()
        for _ in range(EVALUATIONS):
            evaluate_design(evaluator, x)
    else:
        import ctypes

        from orchestrator.fmu.c_helpers import load_helper

        function = getattr(load_helper(KERNELS), workload)
        function.argtypes, function.restype = [ctypes.c_long], ctypes.c_double
        start.wait()
        t0 = time.perf_counter()
        function(WORK[workload])
    out.put(time.perf_counter() - t0)


def timed(workload: str, copies: int) -> float:
    """Mean wall time of one copy when `copies` run at once."""
    context = mp.get_context("spawn")
    start, out = context.Barrier(copies), context.Queue()
    processes = [context.Process(target=_run, args=(workload, start, out)) for _ in range(copies)]
    for p in processes:
        p.start()
    times = [out.get() for _ in processes]
    for p in processes:
        p.join()
    return sum(times) / len(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = {}
    print(f"{'workload':12s} {'alone s':>9s} {'2 at once s':>12s} {'throughput of 2':>16s}")
    for workload in ("registers", "cholesky", "evaluation"):
        alone, together = timed(workload, 1), timed(workload, 2)
        rows[workload] = {"alone": alone, "two": together, "throughput_of_two": 2 * alone / together}
        print(f"{workload:12s} {alone:9.3f} {together:12.3f} {2 * alone / together:15.2f}x")
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()

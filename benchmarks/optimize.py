"""The passive test-track optimization (configs/optimize/passive_track.yaml), timed.

Each evaluation simulates 15 s of the non-linear XT28 at a 1 ms step plus the static slope test
(3 s by dynamic relaxation at a 4 ms step).
Runs the optimization with 1 and with 2 local workers side by side (same seed, same designs) and
prints evaluations per second, the ratio, and where the time goes (simulation, metrics, orchestration,
algorithm). The issue's full size is 30 x 100; `--pop/--gen` make a shorter measurement.

    python benchmarks/optimize.py [--pop 30] [--gen 100] [--json]
"""

from __future__ import annotations

import argparse
import io
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.optimize.driver import run_optimization
from orchestrator.paths import configs_dir

CONFIG = configs_dir() / "optimize" / "passive_track.yaml"


def split_of_one_evaluation(repeat: int = 7) -> dict[str, float]:
    """Time of one evaluation's parts (median of `repeat`), measured in this process on the default design."""
    from orchestrator.metrics.run_metrics import evaluate as run_metrics
    from orchestrator.optimize.evaluation import CosimEvaluator, design_parameters
    from orchestrator.optimize.spec import read_optimize_config

    config, _ = read_optimize_config(CONFIG)
    evaluator = CosimEvaluator(config)
    x = np.array([(v.lower + v.upper) / 2 for v in config.variables])
    parameters = design_parameters(config, x)
    evaluator.metrics(x)  # warm up
    rows = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = evaluator.simulator.run(parameters=parameters)
        t1 = time.perf_counter()
        run_metrics(result.frame(), evaluator.metrics_config)
        t2 = time.perf_counter()
        evaluator.slope_response(parameters)
        t3 = time.perf_counter()
        rows.append((t1 - t0, t2 - t1, t3 - t2, result.loop_seconds))
    evaluator.close()
    median = np.median(np.array(rows), axis=0)
    return {"simulation (15 s run)": median[0], "metrics": median[1], "slope test (3 s at 4 ms)": median[2],
            "inside the stepping loop": median[3]}


def timed_run(workers: int, pop: int, gen: int) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        started = time.perf_counter()
        run_optimization(CONFIG, [f"algorithm.pop_size={pop}", f"algorithm.n_gen={gen}", "stopping=null"], out,
                         workers=workers, stream=io.StringIO())
        wall = time.perf_counter() - started
        info = json.loads((out / "run.json").read_text())
    return {"workers": workers, "wall": wall, "evaluations": info["evaluations"],
            "per_second": info["evaluations"] / wall, "seconds": info["seconds"],
            "mean_evaluation": info["mean_evaluation_seconds"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pop", type=int, default=30)
    parser.add_argument("--gen", type=int, default=100)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    split = split_of_one_evaluation()
    one = timed_run(1, args.pop, args.gen)
    two = timed_run(2, args.pop, args.gen)
    print(f"passive test-track optimization, population {args.pop} x {args.gen} generations")
    print(f"{'workers':>8s} {'wall s':>8s} {'evaluations':>12s} {'eval/s':>8s}")
    for row in (one, two):
        print(f"{row['workers']:8d} {row['wall']:8.1f} {row['evaluations']:12d} {row['per_second']:8.2f}")
    print(f"2 workers / 1 worker throughput: {two['per_second'] / one['per_second']:.2f}x")
    total = two["seconds"]["total"]
    print(f"2 workers, share of the wall time: evaluations {100 * two['seconds']['evaluations'] / total:.0f} %, "
          f"algorithm + archive + outputs {100 * two['seconds']['algorithm'] / total:.0f} %")
    evaluation = sum(v for k, v in split.items() if k != "inside the stepping loop")
    print("one evaluation, measured alone: " + ", ".join(f"{k} {1e3 * v:.0f} ms" for k, v in split.items())
          + f" (of {1e3 * evaluation:.0f} ms)")
    if args.json:
        print(json.dumps({"pop": args.pop, "gen": args.gen, "one": one, "two": two, "split": split}))


if __name__ == "__main__":
    main()

"""The passive test-track optimization (configs/optimize/passive_track.yaml), timed.

Each evaluation simulates 15 s of the non-linear XT28 at a 1 ms step plus the static slope test
(0.5 s of tilt and 5 s of settling by dynamic relaxation at a 4 ms step).
Runs the full optimization (30 x 100) with 2 local workers and prints its wall time,
evaluations per second and where the time goes (simulation, metrics, slope test, algorithm); then
the 2-worker / 1-worker throughput ratio from interleaved short runs (same seed, same designs), with
the share of CPU time the hypervisor took during each (this machine is shared: its speed drifts).

    python benchmarks/optimize.py [--pop 30] [--gen 100] [--rounds 4] [--round-gen 5] [--json]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import tempfile
import time
from pathlib import Path

import orchestrator  # noqa: F401  (before numpy: one BLAS thread per process, as in `cosim optimize`)
import numpy as np

from orchestrator.optimize.driver import run_optimization
from orchestrator.paths import configs_dir
from evaluation_split import middle_design, timed_evaluation  # benchmarks/, the script's own folder

CONFIG = configs_dir() / "optimize" / "passive_track.yaml"


def split_of_one_evaluation(repeat: int = 7) -> dict[str, float]:
    """Time of one evaluation's parts (median of `repeat`), measured in this process on the default design."""
    from orchestrator.optimize.evaluation import CosimEvaluator
    from orchestrator.optimize.spec import read_optimize_config

    config, _ = read_optimize_config(CONFIG)
    evaluator = CosimEvaluator(config)
    x = middle_design(config)
    evaluator.metrics(x)  # warm up
    rows = []
    for _ in range(repeat):
        parts = timed_evaluation(evaluator, x)
        rows.append((parts["simulation"], parts["metrics"], parts["slope"], parts["loop"]))
    evaluator.close()
    median = np.median(np.array(rows), axis=0)
    return {"simulation (15 s run)": median[0], "metrics": median[1], "slope test (5.5 s at 4 ms)": median[2],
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
            # without the workers' start (about 3 s, a large part of a short run)
            "per_second_running": info["evaluations"] / info["seconds"]["total"],
            "mean_evaluation": info["mean_evaluation_seconds"]}


def cpu_steal() -> float | None:
    """Cumulative CPU time the hypervisor took from this VM (s, all CPUs), or None off Linux."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()
    except OSError:
        return None
    return int(fields[8]) / os.sysconf("SC_CLK_TCK")


def with_steal(run, *args) -> dict:  # noqa: ANN001
    before = cpu_steal()
    row = run(*args)
    after = cpu_steal()
    row["steal_share"] = None if before is None else (after - before) / (row["wall"] * (os.cpu_count() or 1))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pop", type=int, default=30)
    parser.add_argument("--gen", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=4, help="interleaved 1- and 2-worker runs for the ratio")
    parser.add_argument("--round-gen", type=int, default=5, help="generations of each interleaved run")
    parser.add_argument("--rounds-only", action="store_true", help="skip the full run")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    split = split_of_one_evaluation()
    full = {} if args.rounds_only else with_steal(timed_run, 2, args.pop, args.gen)
    if full:
        report_full(args, full, split)
    rounds, median = interleaved_rounds(args)
    if args.json:
        print(json.dumps({"pop": args.pop, "gen": args.gen, "full": full, "rounds": rounds,
                          "median_ratio": median, "split": split}))


def report_full(args: argparse.Namespace, full: dict, split: dict) -> None:
    print(f"passive test-track optimization, population {args.pop} x {args.gen} generations, 2 workers: "
          f"{full['wall']:.1f} s, {full['evaluations']} evaluations, {full['per_second']:.2f} evaluations/s"
          + (f" (hypervisor steal {100 * full['steal_share']:.0f} % of the CPU time)" if full["steal_share"] is not None else ""))
    total = full["seconds"]["total"]
    print(f"  share of the wall time: evaluations {100 * full['seconds']['evaluations'] / total:.0f} %, "
          f"algorithm + archive + outputs {100 * full['seconds']['algorithm'] / total:.0f} %")
    evaluation = sum(v for k, v in split.items() if k != "inside the stepping loop")
    print("  one evaluation, measured alone: " + ", ".join(f"{k} {1e3 * v:.0f} ms" for k, v in split.items())
          + f" (of {1e3 * evaluation:.0f} ms)")


def interleaved_rounds(args: argparse.Namespace) -> tuple[list[dict], float]:
    """The 2-worker / 1-worker ratio from interleaved short runs: this machine's speed drifts by tens
    of percent over minutes (other tenants), so two long runs one after the other do not compare.
    Rates exclude the workers' start, which is not what the ratio is about."""
    print(f"2 workers against 1, {args.rounds} interleaved rounds of {args.pop} x {args.round_gen} "
          "(evaluations/s once the workers run):")
    print(f"{'round':>6s} {'1 worker eval/s':>16s} {'2 workers eval/s':>17s} {'ratio':>6s} {'steal':>6s}")
    rounds = []
    for k in range(args.rounds):
        one = with_steal(timed_run, 1, args.pop, args.round_gen)
        two = with_steal(timed_run, 2, args.pop, args.round_gen)
        ratio = two["per_second_running"] / one["per_second_running"]
        steal = [r["steal_share"] for r in (one, two) if r["steal_share"] is not None]
        rounds.append({"one": one, "two": two, "ratio": ratio})
        print(f"{k + 1:6d} {one['per_second_running']:16.2f} {two['per_second_running']:17.2f} {ratio:6.2f}"
              + (f" {100 * max(steal):5.0f}%" if steal else ""))
    median = float(np.median([r["ratio"] for r in rounds]))
    print(f"2 workers / 1 worker throughput, median of {args.rounds} rounds: {median:.2f}x "
          "(steal: the largest share of CPU time the hypervisor took in the round's two runs)")
    return rounds, median


if __name__ == "__main__":
    main()

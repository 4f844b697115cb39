"""The linear body (`xt28_body_linear`) against the non-linear one (`xt28_body`), side by side in one process.

Per communication step: the XT28 passive system on the test track (enveloping tire) and on ISO 8608
class F (point tire), h = 1 ms, the compiled master, with (a) the non-linear body as the run configs
have it (RK4), (b) the non-linear body with the optimizer's midpoint rule (integrator_order=2) and
(c) the linear body. Prints µs per step, each ratio to (c), and where a step's time goes: inside
each FMU's fmi2DoStep, in the fmi2SetReal/fmi2GetReal calls of all FMUs, and outside the FMU calls.

Per evaluation: one optimizer evaluation (the 15 s run, its metrics and the static slope test) of
configs/optimize/passive_track.yaml and passive_iso_f.yaml, at the middle of the design box, with
the non-linear body (as the configs have it: midpoint rule) and with the linear one.

Every case is loaded once; the rounds alternate the cases, and the medians over the rounds are
printed (the machine is shared: its speed drifts, so the ratios are what to read).

    PYTHONPATH=. python benchmarks/linear_body.py [--stop 15] [--rounds 7] [--evaluations 5] [--json]

(PYTHONPATH=. makes the script import this folder's cosim, with its fmus/, whatever is installed.)
"""

from __future__ import annotations

import argparse
import json

import orchestrator  # noqa: F401  (before numpy: one BLAS thread per process, as in `cosim optimize`)
import numpy as np

from orchestrator.master import Simulator
from orchestrator.paths import configs_dir, fmu_out_dir
from orchestrator.study.run import prepare
from evaluation_split import middle_design, timed_evaluation  # benchmarks/, the script's own folder

LINEAR_BODY = [f"components.body.fmu={fmu_out_dir() / 'xt28_body_linear.fmu'}"]
MIDPOINT = ["components.body.parameters.integrator_order=2"]
BODIES = {"(a) non-linear, RK4": [], "(b) non-linear, midpoint": MIDPOINT, "(c) linear": LINEAR_BODY}
TERRAINS = {"track": "passive_track", "class F": "passive_iso_f"}


def per_step(stop: float, rounds: int) -> dict[str, dict[str, dict]]:
    """terrain -> body -> median µs per step, in each FMU's fmi2DoStep, and outside the FMU calls."""
    simulators = {(terrain, body): Simulator(prepare(configs_dir() / "runs" / f"{name}.yaml",
                                                     [f"experiment.stop={stop}", *overrides]).system)
                  for terrain, name in TERRAINS.items() for body, overrides in BODIES.items()}
    samples: dict[tuple[str, str], list[dict[str, float]]] = {key: [] for key in simulators}
    try:
        for _ in range(rounds):
            for key, simulator in simulators.items():
                result = simulator.run()
                assert result.ok, result.reason
                scale = result.loop_seconds / result.timed_seconds / result.steps  # the sampled calls to all steps
                row = {"step": result.loop_seconds / result.steps,
                       **{f"in {name}": seconds * scale for name, seconds in result.step_seconds.items()},
                       "set/get calls": scale * sum(result.call_seconds[name] - result.step_seconds.get(name, 0.0)
                                                    for name in result.call_seconds),
                       "outside FMU calls": result.orchestration_share * result.loop_seconds / result.steps}
                samples[key].append(row)
    finally:
        for simulator in simulators.values():
            simulator.close()
    table: dict[str, dict[str, dict]] = {}
    for (terrain, body), rows in samples.items():
        table.setdefault(terrain, {})[body] = {k: 1e6 * float(np.median([r[k] for r in rows])) for k in rows[0]}
    return table


def per_evaluation(repeat: int) -> dict[str, dict[str, dict]]:
    """optimize config -> body -> median wall time (ms) of one evaluation and of its parts."""
    from orchestrator.optimize.evaluation import CosimEvaluator
    from orchestrator.optimize.spec import read_optimize_config

    evaluators = {}
    for terrain, name in TERRAINS.items():
        for body, overrides in (("non-linear (midpoint)", []), ("linear", LINEAR_BODY)):
            config, _ = read_optimize_config(configs_dir() / "optimize" / f"{name}.yaml")
            config.base_overrides += overrides
            evaluators[(terrain, body)] = CosimEvaluator(config)
    samples: dict[tuple[str, str], list[tuple[float, ...]]] = {key: [] for key in evaluators}
    try:
        for k in range(repeat + 1):  # the first round warms up
            for key, evaluator in evaluators.items():
                parts = timed_evaluation(evaluator, middle_design(evaluator.config))
                if k:
                    samples[key].append(tuple(parts[p] for p in ("total", "simulation", "loop", "metrics", "slope")))
    finally:
        for evaluator in evaluators.values():
            evaluator.close()
    names = ("evaluation", "simulation", "in the stepping loop", "metrics", "slope test")
    table: dict[str, dict[str, dict]] = {}
    for (terrain, body), rows in samples.items():
        median = np.median(np.array(rows), axis=0)
        table.setdefault(terrain, {})[body] = {n: 1e3 * float(v) for n, v in zip(names, median)}
    return table


def print_per_step(table: dict[str, dict[str, dict]], stop: float, rounds: int) -> None:
    print(f"Per communication step: XT28 passive, h = 1 ms, {stop:g} s, compiled master, median of {rounds} rounds")
    for terrain, bodies in table.items():
        linear = bodies["(c) linear"]["step"]
        parts = [k for k in next(iter(bodies.values())) if k != "step"]
        print(f"  {terrain}:")
        print(f"    {'body':26s} {'us/step':>8s} {'to (c)':>7s}   " + "  ".join(f"{p:>12s}" for p in parts))
        for body, row in bodies.items():
            print(f"    {body:26s} {row['step']:8.2f} {row['step'] / linear:6.2f}x   "
                  + "  ".join(f"{row[p]:12.2f}" for p in parts))


def print_per_evaluation(table: dict[str, dict[str, dict]], repeat: int) -> None:
    print(f"Per evaluation (ms, median of {repeat}; middle of the design box)")
    for terrain, bodies in table.items():
        parts = list(next(iter(bodies.values())))
        print(f"  {terrain}:")
        print(f"    {'body':22s} " + "  ".join(f"{p:>20s}" for p in parts))
        for body, row in bodies.items():
            print(f"    {body:22s} " + "  ".join(f"{row[p]:20.1f}" for p in parts))
        ratio = bodies["non-linear (midpoint)"]["evaluation"] / bodies["linear"]["evaluation"]
        print(f"    non-linear / linear, whole evaluation: {ratio:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=15.0, help="simulated seconds of the per-step runs")
    parser.add_argument("--rounds", type=int, default=7, help="alternating rounds of the per-step runs")
    parser.add_argument("--evaluations", type=int, default=5, help="alternating rounds of the evaluations")
    parser.add_argument("--json", action="store_true", help="also print one machine-readable line")
    args = parser.parse_args()
    steps = per_step(args.stop, args.rounds)
    print_per_step(steps, args.stop, args.rounds)
    evaluations = per_evaluation(args.evaluations)
    print_per_evaluation(evaluations, args.evaluations)
    if args.json:
        print(json.dumps({"stop": args.stop, "per_step_us": steps, "per_evaluation_ms": evaluations}))


if __name__ == "__main__":
    main()

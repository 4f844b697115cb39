"""The enveloping tire against the point tire, side by side: the XT28 passive system over the test
track, 1 ms step, body RK4 (and the midpoint rule the optimizer uses), compiled master.

The two systems differ only in the tire file they include (configs/tires/envelope.yaml or point.yaml):
tire_envelope reads five cams per wheel from the road and tells it where they are; tire_point reads
the road under the hub. Runs alternate between the two (this machine's speed drifts), each system
loaded once and reset between runs; the best run of each counts. Prints microseconds per step, the
share of each FMU, and the ratio envelope / point.

    python benchmarks/tire.py [--stop 75] [--rounds 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from orchestrator.master import Simulator
from orchestrator.paths import configs_dir
from orchestrator.study.run import prepare

RUNS = configs_dir() / "runs"


def point_tire_config(folder: Path) -> Path:
    """passive_track.yaml with the point tire instead (one include line)."""
    path = folder / "passive_track_point.yaml"
    path.write_text(f"include: [{configs_dir() / 'xt28.yaml'}, {configs_dir() / 'tires' / 'point.yaml'}]\n"
                    "seed: 1\ncomponents:\n  body: {parameters: {speed: 1.0}}\n"
                    "  road: {parameters: {mode: track}}\n"
                    "experiment: {start: 0.0, stop: 75.0, step: 0.001, master: gauss-seidel}\n")
    return path


def measure(configs: dict[str, Path], overrides: list[str], rounds: int) -> dict[str, dict]:
    simulators = {name: Simulator(prepare(path, overrides).system) for name, path in configs.items()}
    best: dict[str, dict] = {}
    try:
        for _ in range(rounds):
            for name, simulator in simulators.items():
                result = simulator.run()
                assert result.ok, result.reason
                per_step = result.loop_seconds / result.steps
                if name not in best or per_step < best[name]["us_per_step"] / 1e6:
                    shares = {k: v / result.timed_seconds for k, v in result.step_seconds.items()}
                    best[name] = {"us_per_step": 1e6 * per_step, "steps": result.steps, "fmu_share": shares}
    finally:
        for simulator in simulators.values():
            simulator.close()
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--stop", type=float, default=75.0)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        configs = {"envelope": RUNS / "passive_track.yaml", "point": point_tire_config(Path(folder))}
        report = {}
        for integrator in (4, 2):
            overrides = [f"experiment.stop={args.stop}", "record.signals=[]", "metrics.enabled=false",
                         f"components.body.parameters.integrator_order={integrator}"]
            best = measure(configs, overrides, args.rounds)
            ratio = best["envelope"]["us_per_step"] / best["point"]["us_per_step"]
            report[f"order {integrator}"] = {**best, "ratio": ratio}
    if args.json:
        print(json.dumps(report, indent=2))
        return
    for label, entry in report.items():
        print(f"XT28 passive over the test track, {args.stop:g} s at 1 ms, body integrator {label}:")
        for name in ("point", "envelope"):
            shares = ", ".join(f"{k} {100 * v:.0f} %" for k, v in sorted(entry[name]["fmu_share"].items(),
                                                                          key=lambda kv: -kv[1]))
            print(f"  tire_{name:9s} {entry[name]['us_per_step']:7.2f} us per step  ({shares})")
        print(f"  ratio envelope / point: {entry['ratio']:.3f}")


if __name__ == "__main__":
    main()

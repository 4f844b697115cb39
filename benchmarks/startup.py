"""Start-up cost of the command line, side by side with the interpreter's own start.

    (a) python -c pass                          the interpreter alone
    (b) the libraries a run cannot start without, loaded as a run loads them: numpy, PyYAML, lxml,
        fmpy.fmi2, and pydantic with one model validated (`import pydantic` alone defers its
        machinery to the first model)
    (c) cosim --help
    (d) cosim run, from process start to the first step (run.json's startup_seconds): imports,
        reading and checking the config, unpacking the FMUs, instantiating and initializing them
    (e) cosim run, the whole wall time of a one-step run with metrics off

The passive test-track config, one 1 ms step. Each round runs (a)-(e) once, interleaved, and the
medians are printed with each ratio to (a): this machine is shared, and its speed drifts between runs.

    python benchmarks/startup.py [--rounds 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.paths import configs_dir

CONFIG = configs_dir() / "runs" / "passive_track.yaml"


LIBRARIES = ("import numpy, yaml, lxml.etree, fmpy.fmi2, pydantic\n"
             "class Probe(pydantic.BaseModel):\n    x: float = 0.0\nProbe(x=1.0)")


def cosim_command() -> list[str]:
    """This environment's `cosim` script (not the first on PATH, which may be a version manager's
    shim that adds its own start-up), or `python -m orchestrator`."""
    script = Path(sys.executable).with_name("cosim")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "orchestrator"]


def wall(command: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def one_step_run(folder: Path) -> tuple[float, float]:
    """(seconds to the first step, wall seconds) of a one-step `cosim run`."""
    out = folder / f"run-{time.monotonic_ns()}"
    command = [*cosim_command(), "run", str(CONFIG), "--set", "experiment.stop=0.001", "--set",
               "metrics.enabled=false", "--out", str(out)]
    total = wall(command)
    record = json.loads((out / "run.json").read_text())
    shutil.rmtree(out)
    return record["startup_seconds"], total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    samples: dict[str, list[float]] = {k: [] for k in "abcde"}
    with tempfile.TemporaryDirectory() as tmp:
        one_step_run(Path(tmp))  # warm the file cache and the native loop's build
        for _ in range(args.rounds):
            samples["a"].append(wall([sys.executable, "-c", "pass"]))
            samples["b"].append(wall([sys.executable, "-c", LIBRARIES]))
            samples["c"].append(wall([*cosim_command(), "--help"]))
            first_step, total = one_step_run(Path(tmp))
            samples["d"].append(first_step)
            samples["e"].append(total)
    medians = {k: statistics.median(v) for k, v in samples.items()}
    labels = {"a": "python -c pass", "b": "the libraries a run needs", "c": "cosim --help",
              "d": "cosim run: start to first step", "e": "cosim run: one step, wall"}
    if args.json:
        print(json.dumps({labels[k]: v for k, v in medians.items()}, indent=2))
        return
    print(f"start-up, median of {args.rounds} interleaved rounds")
    print(f"{'':34s} {'seconds':>8s}  {'ratio to (a)':>12s}")
    for key, label in labels.items():
        print(f"({key}) {label:30s} {medians[key]:8.3f}  {medians[key] / medians['a']:11.1f}x")


if __name__ == "__main__":
    main()

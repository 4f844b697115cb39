"""pythonfmu FMUs no one here wrote (the `crane-fmu` wheel's examples, tests/third_party.py), run
through `cosim run` and checked against `fmpy.simulate_fmu` at the same step:

- `cosim run X.fmu` alone, with the FMU's default experiment;
- the mobile crane driven from a CSV input file through inputs with structured, array and
  derivative names (`der(boom.boom[1])`), against fmpy's `input=` with the same table;
- an FMU of the wheel that cannot run (it imports a module it does not carry): a clear refusal.

Each run is its own process: pythonfmu FMUs import their Python modules by name, and the wheel's
FMUs carry different versions of the same modules (`component_model`, `crane_fmu`), which one
process would cache from the first FMU it loads.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.third_party import crane_fmus

ROOT = Path(__file__).resolve().parents[1]
DRIVE = {"der(boom.boom[1])": (0.0, 0.2), "der(pedestal.boom[2])": (0.5, 0.0)}  # offset, slope per s: a ramp


@pytest.fixture(scope="module")
def cranes() -> Path:
    return crane_fmus()


def cosim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], cwd=ROOT, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=300)


def fmpy_series(fmu: Path, outputs: list[str], stop: float, step: float, table: Path | None = None) -> pd.DataFrame:
    """fmpy.simulate_fmu of `fmu` in a process of its own; `table`: a CSV (time first) as `input=`."""
    script = f"""
import json, sys
import numpy as np, pandas as pd
from fmpy import simulate_fmu
table = {str(table)!r} if {table is not None} else None
signals = None
if table:
    frame = pd.read_csv(table)
    signals = np.array(list(frame.itertuples(index=False)), dtype=[(c, float) for c in frame.columns])
result = simulate_fmu({str(fmu)!r}, stop_time={stop}, step_size={step}, output_interval={step},
                      output={outputs!r}, input=signals)
json.dump({{name: result[name].tolist() for name in result.dtype.names}}, sys.stdout)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    return pd.DataFrame(json.loads(done.stdout.splitlines()[-1]))


def outputs_of(frame: pd.DataFrame, component: str) -> list[str]:
    return [c[len(component) + 1:] for c in frame.columns if c.startswith(component + ".")]


def assert_same_series(ours: pd.DataFrame, theirs: pd.DataFrame, component: str) -> None:
    """Round-off: fmpy passes each step as t(n+1) - t(n), cosim the constant step, so a model that
    integrates time (the driving force's sine) differs in the last bits."""
    assert len(ours) == len(theirs)
    np.testing.assert_allclose(ours["time"].to_numpy(), theirs["time"].to_numpy(), rtol=0, atol=1e-12)
    for name in outputs_of(ours, component):
        expected = theirs[name].to_numpy()
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(ours[f"{component}.{name}"].to_numpy(), expected, rtol=0, atol=1e-14 * scale,
                                   err_msg=name)


@pytest.mark.parametrize("fmu, component", [("DrivingForce", "DrivingForce"), ("MobileCrane", "MobileCrane"),
                                            ("MobileCraneStraight", "MobileCrane")])
def test_a_pythonfmu_fmu_alone_runs_its_default_experiment_as_fmpy_does(cranes, tmp_path, fmu, component):
    """Default experiment of each: 0 to 1 s at 0.01 s; every output recorded (the component is named
    by the FMU's model identifier)."""
    done = cosim("run", str(cranes / f"{fmu}.fmu"), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    ours = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    assert len(ours) == 101 and ours["time"].iloc[-1] == pytest.approx(1.0)
    assert_same_series(ours, fmpy_series(cranes / f"{fmu}.fmu", outputs_of(ours, component), 1.0, 0.01), component)


def test_the_crane_driven_from_an_input_file_matches_fmpy_input(cranes, tmp_path):
    """The boom's polar angle rate ramps (0.2 rad/s per s) while the pedestal turns at 0.5 rad/s: the
    boom tip and the torque on the fixation move, the same in both to round-off."""
    times = np.arange(0.0, 1.0 + 1e-9, 0.05)
    table = pd.DataFrame({"time": times, **{f"crane.{name}": offset + slope * times
                                            for name, (offset, slope) in DRIVE.items()}})
    table.to_csv(tmp_path / "drive.csv", index=False)
    (tmp_path / "crane.yaml").write_text(
        f"components:\n  crane: {{fmu: {cranes / 'MobileCrane.fmu'}}}\ninputs: {{file: drive.csv}}\n"
        "record: {signals: ['crane.*']}\nexperiment: {start: 0.0, stop: 1.0, step: 0.01}\nmetrics: {enabled: false}\n")
    done = cosim("run", str(tmp_path / "crane.yaml"), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    ours = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    table.rename(columns=lambda c: c.removeprefix("crane.")).to_csv(tmp_path / "fmpy_drive.csv", index=False)
    theirs = fmpy_series(cranes / "MobileCrane.fmu", outputs_of(ours, "crane"), 1.0, 0.01, tmp_path / "fmpy_drive.csv")
    assert np.ptp(theirs["boom.end[1]"]) > 0.05 and np.ptp(theirs["torque[0]"]) > 500.0  # it moves
    assert_same_series(ours, theirs, "crane")


def test_a_pythonfmu_fmu_missing_a_module_is_refused_naming_it(cranes, tmp_path):
    """HarmonicOscillator6D.fmu imports `examples.oscillator`, which the FMU does not carry."""
    done = cosim("run", str(cranes / "HarmonicOscillator6D.fmu"), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert "HarmonicOscillator6D (HarmonicOscillator6D.fmu): fmi2Instantiate refused" in done.stderr
    assert "No module named 'examples'" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def _two(tmp_path: Path, first: Path, second: Path) -> Path:
    path = tmp_path / "two.yaml"
    path.write_text(f"components:\n  a: {{fmu: {first}}}\n  b: {{fmu: {second}}}\n"
                    "experiment: {start: 0.0, stop: 0.1, step: 0.01}\nmetrics: {enabled: false}\n")
    return path


def test_two_pythonfmu_fmus_with_clashing_modules_are_refused_in_one_system(cranes, tmp_path):
    done = cosim("run", str(_two(tmp_path, cranes / "MobileCrane.fmu", cranes / "MobileCraneStraight.fmu")),
                 "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert ("components a (MobileCrane.fmu) and b (MobileCraneStraight.fmu) carry different versions of the "
            "Python module 'component_model'") in done.stderr
    assert not (tmp_path / "out").exists()


def test_two_instances_of_one_pythonfmu_fmu_run_side_by_side(cranes, tmp_path):
    done = cosim("run", str(_two(tmp_path, cranes / "MobileCrane.fmu", cranes / "MobileCrane.fmu")),
                 "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    frame = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    assert (frame["a.boom.end[2]"] == frame["b.boom.end[2]"]).all() and frame["a.boom.end[2]"].iloc[-1] == pytest.approx(3.0)

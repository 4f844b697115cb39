"""Normal termination (FMI 2.0, section 4.2.3): an FMU that answers fmi2DoStep with fmi2Discard and
reports fmi2Terminated ends the run there, with exit 0 and the series so far, in both masters and as
fmpy.simulate_fmu does; a discard without fmi2Terminated stays a failure. The end_probe fixture FMU
(tests/fixtures/fmu_src/end_probe) ends the simulation, or refuses a step, at a parameterized time.
Also `cosim run X.fmu` (one FMU with its DefaultExperiment)."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.cli import main
from orchestrator.config.schema import read_run_config
from orchestrator.master import Simulator
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS

MASTERS = ["native", "reference"]


def run_probe(master: str, *overrides: str):  # noqa: ANN201 (RunResult)
    config, loaded = read_run_config(FIXTURE_CONFIGS / "end_probe.yaml", list(overrides))
    with Simulator(build_system(config, loaded)) as simulator:
        return simulator.run(master=master)


@pytest.mark.parametrize("master", MASTERS)
def test_an_fmu_that_ends_the_simulation_ends_the_run_there_normally(fmus, master):
    """end_at = 0.25 s with h = 0.01 s: 25 steps done, the 26th answered with fmi2Terminated; the
    series is the 26 rows 0 .. 0.25 s, and the reason names the component and the time."""
    result = run_probe(master)
    assert result.status == "terminated" and result.completed and not result.ok
    assert result.reason == "probe ended the simulation at t = 0.25 s (fmi2Terminated)"
    assert result.failure_time == pytest.approx(0.25) and result.steps == 25
    assert len(result.time) == 26 and result.time[-1] == pytest.approx(0.25)
    assert result.signal("probe.clock") == pytest.approx(result.time, abs=1e-15)


@pytest.mark.parametrize("master", MASTERS)
def test_a_discard_without_terminated_is_a_failure_naming_the_component_and_time(fmus, master):
    result = run_probe(master, "components.probe.parameters.end_at=-1", "components.probe.parameters.discard_at=0.5")
    assert result.status == "failed"
    assert result.reason.startswith("probe refused the step from t = 0.5 s with fmi2Discard and did not end the "
                                    "simulation (fmi2Terminated false)")
    assert result.failure_time == pytest.approx(0.5) and result.time[-1] == pytest.approx(0.5)


def test_a_terminated_run_exits_0_with_its_status_series_and_a_note(fmus, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(FIXTURE_CONFIGS / "end_probe.yaml"), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "end_probe: terminated, 0.250 s simulated" in said
    assert "probe ended the simulation at t = 0.25 s (fmi2Terminated): the run ends there" in said
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "terminated" and run["failure_time"] == pytest.approx(0.25) and run["steps"] == 25
    assert pd.read_parquet(out / "timeseries.parquet")["time"].iloc[-1] == pytest.approx(0.25)


def test_a_discard_without_terminated_exits_1(fmus, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(FIXTURE_CONFIGS / "end_probe.yaml"), "--out", str(out), "--set",
                 "components.probe.parameters.end_at=-1", "--set", "components.probe.parameters.discard_at=0.1"]) == 1
    assert "probe refused the step from t = 0.1 s with fmi2Discard" in capsys.readouterr().out
    assert json.loads((out / "run.json").read_text())["status"] == "failed"


def test_the_metrics_of_a_terminated_run_are_those_of_its_series_up_to_the_end(fmus, tmp_path, capsys):
    """The XT28 with an extra end_probe that ends the run at 3 s of the planned 4 s: the metrics are
    computed on the 3 s series, said so in metrics.json, and equal `cosim metrics` on that series."""
    out = tmp_path / "out"
    assert main(["run", str(FIXTURE_CONFIGS / "xt28_end_probe.yaml"), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["over"] == "the series up to t = 3 s (ender ended the simulation at t = 3 s (fmi2Terminated))"
    assert pd.read_parquet(out / "timeseries.parquet")["time"].iloc[-1] == pytest.approx(3.0)
    assert main(["metrics", str(out)]) == 0
    again = json.loads((out / "metrics.json").read_text())
    assert again["a_v"] == metrics["a_v"] and again["vdv_8h"] == metrics["vdv_8h"] and np.isfinite(metrics["a_v"])


@pytest.mark.parametrize("master", MASTERS)
def test_a_single_fmu_run_ends_where_fmpy_ends_it_with_the_same_series(fmus, tmp_path, master):
    """`cosim run end_probe.fmu` (its DefaultExperiment: 0 .. 10 s, h = 1 ms) with end_at = 0.5 s and u
    and w (discrete) driven by an input file, against fmpy.simulate_fmu on the same FMU, input and output interval:
    both end at 0.5 s; u is interpolated linearly and w held, by both. fmpy records the end time twice (a row after the last step and one at
    fmi2LastSuccessfulTime), so its series is compared without the repeated row. y (= u) and the
    time agree to 0.0; x (the integral of u) to 1e-15, as fmpy's step sizes are differences of
    communication points (t_k+1 - t_k, not exactly h)."""
    from fmpy import simulate_fmu

    csv = tmp_path / "u.csv"
    csv.write_text("time,end_probe.u,end_probe.w\n0,0,5\n0.1,1,6\n0.2,1,7\n0.35,-2,8\n")
    out = tmp_path / "out"
    assert main(["run", str(fmus["end_probe"]), "--out", str(out), "--master", master, "--set", "end_at=0.5",
                 "--set", f"inputs.file={csv}"]) == 0
    ours = pd.read_parquet(out / "timeseries.parquet")
    signals = np.array([(0, 0, 5), (0.1, 1, 6), (0.2, 1, 7), (0.35, -2, 8)],
                       dtype=[("time", float), ("u", float), ("w", float)])
    theirs = simulate_fmu(str(fmus["end_probe"]), stop_time=10.0, output_interval=1e-3, input=signals,
                          start_values={"end_at": 0.5}, output=["y", "z", "x", "clock"])
    assert theirs["time"][-1] == theirs["time"][-2] == 0.5
    theirs = theirs[:-1]
    assert np.array_equal(ours["time"].to_numpy(), theirs["time"])
    assert np.array_equal(ours["end_probe.y"].to_numpy(), theirs["y"])
    assert np.array_equal(ours["end_probe.z"].to_numpy(), theirs["z"])  # held: fmpy's discrete inputs
    assert np.abs(ours["end_probe.x"].to_numpy() - theirs["x"]).max() < 1e-15


def test_a_single_product_fmu_runs_with_its_default_experiment_and_records_every_output(fmus, tmp_path, capsys):
    """fmus/road.fmu alone: its DefaultExperiment's 1 ms step, the stop time set, every Real output
    recorded as ROAD.VARIABLE; a parameter set by its own name reaches it (run.json's config)."""
    from fmpy import read_model_description

    out = tmp_path / "out"
    assert main(["run", str(fmus["road"]), "--out", str(out), "--set", "experiment.stop=0.05",
                 "--set", "tilt_height=0.5"]) == 0
    frame = pd.read_parquet(out / "timeseries.parquet")
    outputs = [v.name for v in read_model_description(str(fmus["road"])).modelVariables
               if v.causality == "output" and v.type == "Real"]
    assert list(frame.columns) == ["time", *[f"road.{name}" for name in outputs]]
    assert len(frame) == 51 and frame["time"].iloc[1] == pytest.approx(1e-3)
    import yaml

    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["components"]["road"]["parameters"] == {"tilt_height": 0.5}


def test_a_single_fmu_without_a_step_size_names_what_to_set(fmus, tmp_path, capsys):
    """end_probe.fmu with its DefaultExperiment's stepSize removed: exit 2 naming the FMU, the
    attribute and the --set that gives it; nothing written. Given the step, it runs."""
    fmu = tmp_path / "no_step.fmu"
    with zipfile.ZipFile(fmus["end_probe"]) as source, zipfile.ZipFile(fmu, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b' stepSize="0.001"', b"")
            target.writestr(item, data)
    out = tmp_path / "out"
    assert main(["run", str(fmu), "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "no_step.fmu: modelDescription.xml: DefaultExperiment has no stepSize; give one with " \
           "--set experiment.step=H" in error
    assert not out.exists()
    assert main(["run", str(fmu), "--out", str(out), "--set", "experiment.step=0.01"]) == 0


def test_a_single_fmu_parameter_misspelt_is_bad_input_with_the_nearest_name(fmus, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(fmus["end_probe"]), "--out", str(out), "--set", "end_att=0.5"]) == 2
    assert "end_probe.fmu has no parameter 'end_att' (did you mean 'end_at'?)" in capsys.readouterr().err
    assert not out.exists()
    shutil.rmtree(out, ignore_errors=True)


def _end_probe_ending_at(start: float, folder: Path) -> Path:
    """The end_probe fixture built with `end_at` starting at `start` s (a simulator that validate's
    ten 1 ms steps reach), as another tool would ship it."""
    from orchestrator.fmu.binaries import find_compiler
    from orchestrator.fmu.build import build_model
    from tests.fixture_paths import FIXTURE_FMU_SRC

    source = folder / "src" / "end_probe"
    shutil.copytree(FIXTURE_FMU_SRC / "end_probe", source)
    table = source / "model.yaml"
    table.write_text(table.read_text().replace("{name: end_at, type: Real, causality: parameter, unit: s, start: 1.0",
                                               f"{{name: end_at, type: Real, causality: parameter, unit: s, start: {start}"))
    return build_model(source, folder / "fmus", find_compiler(), work_dir=folder / "build").path


@pytest.mark.parametrize("end_at", [0.0045, 0.0])
def test_validate_passes_an_fmu_that_ends_the_simulation_within_its_trial_steps(fmus, tmp_path, capsys, end_at):
    """fmi2Discard with fmi2Terminated true is a normal end, for `cosim validate` as for `cosim run`."""
    fmu = _end_probe_ending_at(end_at, tmp_path)
    assert main(["validate", str(fmu)]) == 0, capsys.readouterr()
    assert "ok   end_probe.fmu" in capsys.readouterr().out
    assert main(["run", str(fmu), "--set", "experiment.stop=0.01", "--set", "experiment.step=0.001",
                 "--out", str(tmp_path / "out")]) == 0
    assert json.loads((tmp_path / "out" / "run.json").read_text())["status"] == "terminated"

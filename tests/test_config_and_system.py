"""Run configs and system building: includes, --set, and every bad input named clearly (exit code 2)."""

from __future__ import annotations

import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.config.schema import read_run_config
from orchestrator.errors import InputError
from orchestrator.fmu.archive import safe_extract
from orchestrator.paths import configs_dir
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS

RUNS = configs_dir() / "runs"


def cosim(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, cwd=cwd)


def write_config(tmp_path: Path, data: dict, name: str = "run.yaml") -> Path:
    path = tmp_path / name
    data = {"include": [str(configs_dir() / "xt28.yaml"), str(configs_dir() / "tires" / "point.yaml")], **data}
    path.write_text(yaml.safe_dump(data))
    return path


def base(**experiment) -> dict:
    return {"experiment": {"start": 0.0, "stop": 0.01, "step": 0.001, **experiment}}


def build(path: Path, overrides: list[str] | None = None):  # noqa: ANN201
    config, loaded = read_run_config(str(path), overrides)
    return build_system(config, loaded)


def error_of(path: Path, overrides: list[str] | None = None) -> str:
    with pytest.raises(InputError) as error:
        build(path, overrides)
    return str(error.value)


# ---- includes and overrides ------------------------------------------------------------

def test_include_merges_and_the_including_file_wins(fmus):
    config, loaded = read_run_config(str(RUNS / "passive_iso_f.yaml"))
    assert set(config.components) == {"body", "susp", "tire", "road"}
    assert config.components["road"].parameters["iso_class"] == "F"
    assert Path(config.components["body"].fmu).is_absolute()
    assert loaded.origin(("components", "road", "parameters", "iso_class")).endswith("passive_iso_f.yaml")
    assert loaded.origin(("connections", "0")).endswith("xt28.yaml")


def test_wheel_wildcard_expands_to_six_connections(fmus):
    system = build(RUNS / "passive_iso_f.yaml")
    assert sum(1 for link in system.links if link.target_name.startswith("road.hub_x_")) == 6
    assert [system.components[k].name for k in system.order] == ["susp", "road", "tire", "body"]


def test_set_overrides_a_parameter_and_an_experiment_value(fmus):
    config, loaded = read_run_config(str(RUNS / "passive_iso_f.yaml"),
                                     ["components.susp.parameters.k_front=90000", "experiment.step=0.0005"])
    assert config.components["susp"].parameters["k_front"] == 90000
    assert config.experiment.step == 0.0005
    assert loaded.origin(("experiment", "step")) == "--set"


def test_seed_reaches_components_with_a_seed_parameter(fmus):
    system = build(RUNS / "passive_iso_f.yaml", ["seed=7"])
    assert system.components[system.index("road")].parameters["seed"] == 7


@pytest.mark.parametrize(
    "override, expected",
    [
        ("components.sups.parameters.k_front=1", "unknown key 'components.sups' (did you mean 'susp'?)"),
        ("experiment.stpo=1", "--set: experiment.stpo: unknown key (did you mean 'stop'?)"),
        ("recrod.decimation=2", "unknown key 'recrod' (did you mean 'record'?)"),
        ("nonsense", "expected KEY=VALUE"),
    ],
)
def test_unknown_set_key_is_named_with_a_suggestion(override, expected):
    with pytest.raises(InputError) as error:
        read_run_config(str(RUNS / "passive_iso_f.yaml"), [override])
    assert expected in str(error.value)


# ---- schema errors name file, YAML path and value --------------------------------------

@pytest.mark.parametrize(
    "experiment, expected",
    [
        ({"step": 0.0}, "experiment.step: Input should be greater than 0 (found 0.0)"),
        ({"step": -0.001}, "experiment.step: Input should be greater than 0"),
        ({"step": 1.0}, "step 1.0 is larger than the simulated time"),
        ({"master": "gauss"}, "experiment.master: Input should be 'gauss-seidel' or 'jacobi'"),
    ],
)
def test_bad_experiment_values(tmp_path, experiment, expected):
    path = write_config(tmp_path, base(**experiment))
    message = error_of(path)
    assert str(path) in message and expected in message


def test_misspelt_top_level_key_suggests_the_right_one(tmp_path):
    path = write_config(tmp_path, {**base(), "recrod": {"signals": ["body.z_cm"]}})
    message = error_of(path)
    assert f"{path}: recrod: unknown key (did you mean 'record'?)" in message


# ---- system: components, parameters, connections ---------------------------------------

def test_unknown_parameter_suggests_the_nearest(tmp_path, fmus):
    path = write_config(tmp_path, {**base(), "components": {"susp": {"parameters": {"k_frnt": 1.0}}}})
    message = error_of(path)
    assert str(path) in message and "components.susp.parameters.k_frnt" in message
    assert "has no parameter 'k_frnt' (did you mean 'k_front'?)" in message


def test_parameter_outside_its_declared_range(tmp_path, fmus):
    path = write_config(tmp_path, {**base(), "components": {"tire": {"parameters": {"stiffness": -5.0}}}})
    assert "-5.0 is outside the declared range [1.0, None] of stiffness (N/m)" in error_of(path)


def test_parameter_of_the_wrong_type(tmp_path, fmus):
    path = write_config(tmp_path, {**base(), "components": {"body": {"parameters": {"arms_locked": "yes"}}}})
    assert "'yes' is not true or false (Boolean parameter)" in error_of(path)


def xt28_with_point_tire() -> dict:
    """configs/xt28.yaml with configs/tires/point.yaml merged in by hand, FMU paths absolute."""
    data = yaml.safe_load((configs_dir() / "xt28.yaml").read_text())
    for component in data["components"].values():
        component["fmu"] = str((configs_dir() / component["fmu"]).resolve())
    tire = yaml.safe_load((configs_dir() / "tires" / "point.yaml").read_text())
    for name, component in tire["components"].items():
        data["components"][name] = {"fmu": str((configs_dir() / "tires" / component["fmu"]).resolve())}
    data["connections"] += tire["connections"]
    return data


def _with_connection(tmp_path: Path, connection: dict, name: str = "run.yaml") -> Path:
    data = xt28_with_point_tire()
    data["connections"].append(connection)
    data.update(base())
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "connection, expected",
    [
        ({"from": "bdy.hub_z_fl", "to": "tire.hub_z_fl"}, "unknown component 'bdy' (did you mean 'body'?)"),
        ({"from": "body.hub_zz_fl", "to": "tire.hub_z_fl"}, "has no variable 'hub_zz_fl' (did you mean 'hub_z_fl'?)"),
        ({"from": "body.hub_z_fl", "to": "tire.tire_fz_fl"}, "tire.tire_fz_fl is an output, but a connection runs into an input"),
        ({"from": "tire.hub_z_fl", "to": "body.act_force_fl"}, "tire.hub_z_fl is an input, but a connection runs from an output"),
        ({"from": "body.hub_vz_fl", "to": "tire.hub_z_fl"}, "unit mismatch body.hub_vz_fl [m/s] -> tire.hub_z_fl [m]"),
        ({"from": "body.hub_z_fr", "to": "tire.hub_z_fl"}, "tire.hub_z_fl is already connected from body.hub_z_fl"),
    ],
)
def test_bad_connections_are_named(tmp_path, fmus, connection, expected):
    path = _with_connection(tmp_path, connection)
    message = error_of(path)
    index = len(xt28_with_point_tire()["connections"])  # the appended one
    assert str(path) in message and f"connections.{index}" in message and expected in message


WHEELS = list(yaml.safe_load((configs_dir() / "xt28.yaml").read_text())["topology"]["wheels"])


def _cycle_config(tmp_path: Path) -> Path:
    """tire.tire_fz depends on road_z directly; feeding tire.deflection back into the road's hub_x
    closes a direct-feedthrough loop road -> tire -> road on every wheel."""
    data = xt28_with_point_tire()
    data["connections"] = [c for c in data["connections"] if c["to"] != "road.hub_x_*"]
    data["connections"].append({"from": "tire.deflection_*", "to": "road.hub_x_*"})
    data.update(base())
    path = tmp_path / "cycle.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _torn(path: Path, overrides: list[str] | None = None) -> tuple[list[str], list[str]]:
    config, loaded = read_run_config(str(path), overrides)
    system = build_system(config, loaded)
    return [system.components[k].name for k in system.order], [f"{l.source_name} -> {l.target_name}" for l in system.torn]


def test_a_direct_feedthrough_cycle_is_torn_into_its_first_component(tmp_path, fmus):
    """Gauss-Seidel tears the cycle at the links into the cycle's component that comes first in the
    configuration (the road comes before the tire): the road reads the tire's deflection a step late,
    and the tire steps after the road."""
    order, torn = _torn(_cycle_config(tmp_path))
    assert torn == [f"tire.deflection_{w} -> road.hub_x_{w}" for w in WHEELS]
    assert order.index("road") < order.index("tire")


def test_experiment_tear_chooses_where_a_cycle_is_torn(tmp_path, fmus):
    """experiment.tear names the inputs to read a step late: tearing the tire's road inputs instead
    cuts the same cycles, so the tire steps before the road and no road input is torn."""
    tear = [f"tire.{name}_{w}" for w in WHEELS for name in ("road_z", "road_dzdx", "road_dzdy", "road_vz")]
    order, torn = _torn(_cycle_config(tmp_path), [f"experiment.tear=[{', '.join(tear)}]"])
    assert torn and all(link.split(" -> ")[1] in tear for link in torn)
    assert order.index("tire") < order.index("road")


def test_jacobi_needs_no_order_and_tears_nothing(tmp_path, fmus):
    """Jacobi reads every input at the step's start: the configuration's order, the cycle untouched."""
    path = _cycle_config(tmp_path)
    order, torn = _torn(path, ["experiment.master=jacobi"])
    assert torn == [] and order == list(yaml.safe_load(path.read_text())["components"])


def test_experiment_tear_of_an_input_not_connected_is_named(tmp_path, fmus):
    message = error_of(_cycle_config(tmp_path), ["experiment.tear=[tire.road_zz_fl]"])
    assert "experiment.tear.0" in message and "'tire.road_zz_fl' is not a connected input" in message
    assert "did you mean 'tire.road_z_fl'" in message


def test_missing_fmu_file(tmp_path):
    path = write_config(tmp_path, {**base(), "components": {"tire": {"fmu": "nowhere/tire.fmu"}}})
    message = error_of(path)
    assert "components.tire.fmu" in message and "FMU file not found" in message


def test_corrupt_fmu_file(tmp_path):
    (tmp_path / "broken.fmu").write_text("not a zip")
    path = write_config(tmp_path, {**base(), "components": {"tire": {"fmu": "broken.fmu"}}})
    assert "not an FMU (not a valid zip archive)" in error_of(path)


def test_fmu_for_another_platform(tmp_path, fmus):
    other = tmp_path / "win_tire.fmu"
    with zipfile.ZipFile(fmus["tire_point"]) as source, zipfile.ZipFile(other, "w") as target:
        for item in source.infolist():
            name = item.filename.replace("binaries/linux64/tire_point.so", "binaries/win64/tire_point.dll")
            target.writestr(name, source.read(item.filename))
    path = write_config(tmp_path, {**base(), "components": {"tire": {"fmu": str(other)}}})
    message = error_of(path)
    assert "no binary for this platform (linux64/tire_point.so)" in message and "win64" in message


@pytest.mark.parametrize("member", ["../evil.txt", "/etc/evil.txt", "a/../../evil.txt"])
def test_unzip_refuses_paths_that_leave_the_archive(tmp_path, member):
    archive = tmp_path / "evil.fmu"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(member, "x")
    with pytest.raises(InputError) as error:
        safe_extract(archive, tmp_path / "out")
    assert member in str(error.value)
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "out").exists()


def test_unzip_refuses_symbolic_links(tmp_path):
    archive = tmp_path / "link.fmu"
    info = zipfile.ZipInfo("resources/link")
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(info, "/etc/passwd")
    with pytest.raises(InputError) as error:
        safe_extract(archive, tmp_path / "out")
    assert "symbolic link" in str(error.value)


# ---- cosim run: exit codes and what is written ------------------------------------------

def test_cosim_run_writes_the_result_folder(tmp_path, fmus):
    out = tmp_path / "out"
    result = cosim("run", str(RUNS / "static_flat.yaml"), "--set", "experiment.stop=0.5",
                   "--set", "metrics.enabled=false", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [".cosim-result", "config.yaml", "run.json", "timeseries.parquet"]
    import json

    import pandas as pd

    frame = pd.read_parquet(out / "timeseries.parquet")
    assert frame.columns[0] == "time" and "body.seat_az" in frame.columns and len(frame) == 501
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "ok" and run["steps"] == 500 and set(run["fmu_step_seconds"]) == {"body", "susp", "tire", "road"}
    assert run["git"]["commit"] and run["versions"]["fmpy"]
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["experiment"]["stop"] == 0.5 and "include" not in resolved
    assert "ok, 0.500 s simulated" in result.stdout


def test_bad_input_exits_2_and_writes_nothing(tmp_path, fmus):
    out = tmp_path / "out"
    result = cosim("run", str(RUNS / "static_flat.yaml"), "--set", "components.susp.parameters.k_frnt=1", "--out", str(out))
    assert result.returncode == 2
    assert "did you mean 'k_front'" in result.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_failed_simulation_exits_1_with_reason_time_and_partial_series(tmp_path, fmus):
    """A machine with almost no suspension stiffness and a tight pitch limit: the limit trips."""
    out = tmp_path / "out"
    result = cosim("run", str(RUNS / "passive_track.yaml"), "--set", "experiment.stop=20",
                   "--set", "experiment.limits={body.roll: [-0.001, 0.001]}", "--out", str(out))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "body.roll left its limits [-0.001, 0.001]" in result.stdout and "at t = " in result.stdout
    import json

    import pandas as pd

    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and 0 < run["failure_time"] < 20
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert 0 < len(frame) < 20001 and frame["time"].iloc[-1] == pytest.approx(run["failure_time"])


@pytest.mark.parametrize("master", ["native", "reference"])
def test_a_signal_that_turns_nan_stops_the_run_as_diverged(fmus, master):
    """The crash_probe fixture's output turns NaN at 0.5 s (nan_after): both masters stop at the step
    that produced it, naming the signal and the time, and keep the rows before it."""
    from orchestrator.master import Simulator

    config, loaded = read_run_config(FIXTURE_CONFIGS / "xt28_crash_probe.yaml",
                                     ["components.probe.parameters.nan_after=0.5", "record.signals=[probe.y]",
                                      "experiment.stop=1.0"])
    simulator = Simulator(build_system(config, loaded))
    try:
        result = simulator.run(master=master)
    finally:
        simulator.close()
    assert result.status == "failed"
    assert result.reason == "probe.y is not finite at t = 0.5 s (the simulation diverged)"
    assert result.failure_time == pytest.approx(0.5)
    assert result.time[-1] == pytest.approx(0.5) and np.isnan(result.signal("probe.y")[-1])
    assert np.isfinite(result.signal("probe.y")[:-1]).all() and len(result.time) == 501


def test_existing_result_folder_is_not_overwritten_without_force(tmp_path, fmus):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    result = cosim("run", str(RUNS / "static_flat.yaml"), "--set", "experiment.stop=3", "--out", str(out))
    assert result.returncode == 2 and "not empty" in result.stderr
    assert (out / "keep.txt").read_text() == "mine"


def test_an_including_file_extends_the_connections(fmus):
    """configs/controllers.yaml adds only its sensor connections to those of xt28.yaml, and the tire
    file its road connections; each connection remembers the file that wrote it."""
    config, loaded = read_run_config(str(RUNS / "active_egh_iso_f.yaml"))
    targets = [c.target for c in config.connections]
    assert "road.hub_x_*" in targets and "susp.chassis_vz_*" in targets and "tire.road_z_*" in targets
    assert len(targets) == len(set(targets))
    origins = [Path(loaded.origin(("connections", str(k)))).name for k in range(len(targets))]
    assert origins[0] == "xt28.yaml"
    assert origins[targets.index("susp.chassis_vz_*")] == "controllers.yaml"
    assert origins[-1] == "point.yaml"


def test_set_reads_exponent_numbers_as_numbers():
    config, _ = read_run_config(str(RUNS / "passive_iso_f.yaml"), ["components.susp.parameters.k_front=4e5"])
    assert config.components["susp"].parameters["k_front"] == 400000.0

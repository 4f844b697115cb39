"""The FMU toolchain: variable tables, generation, build, validation, and the FMI layer's guards."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from xml.etree import ElementTree
from pathlib import Path

import pytest
import yaml
from fmpy import read_model_description

from orchestrator.errors import InputError
from orchestrator.fmu import build as build_module
from orchestrator.fmu.model_table import load_table
from orchestrator.paths import fmu_src_dir
from tests.fixture_paths import FIXTURE_FMU_SRC, FIXTURE_FMUS

ALL_MODELS = ("road", "susp_passive", "tire_point", "xt28_body")


def cosim(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, env=env)


def make_model(tmp_path: Path, rows: list[dict], name: str = "probe") -> Path:
    """A model folder holding a copy of the tire's physics with the given variable rows."""
    folder = tmp_path / name
    folder.mkdir()
    shutil.copy(fmu_src_dir() / "tire_point" / "model.c", folder / "model.c")
    (folder / "model.yaml").write_text(yaml.safe_dump({"name": name, "sources": ["model.c"], "variables": rows}))
    return folder


def tire_rows() -> list[dict]:
    return yaml.safe_load((fmu_src_dir() / "tire_point" / "model.yaml").read_text())["variables"]


# ---- every FMU validates in an importer we did not write ------------------------------------

def test_every_model_is_built(fmus):
    assert set(ALL_MODELS) <= set(fmus)


def test_cosim_validate_passes_on_every_fmu(fmus):
    result = cosim("validate", *[str(p) for p in fmus.values()])
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.count("ok ") == len(fmus)


def c_fmus(fmus: dict[str, Path]) -> dict[str, Path]:
    """The FMUs built from C (the Python-hosted ones ship Python sources, not C)."""
    from orchestrator.fmu.build import python_model_folders

    python = {folder.name for folder in python_model_folders()}
    return {name: path for name, path in fmus.items() if name not in python}


def test_fmu_ships_its_sources_listed_in_the_model_description(fmus):
    for name, path in c_fmus(fmus).items():
        with zipfile.ZipFile(path) as zf:
            shipped = {Path(n).name for n in zf.namelist() if n.startswith("sources/")}
            root = ElementTree.fromstring(zf.read("modelDescription.xml"))
        listed = {f.get("name") for f in root.findall("./CoSimulation/SourceFiles/File")}
        assert listed and listed <= shipped, name
        assert {"fmi2_layer.c", "model_vars.c", "model.h", "model_vars.h", "fmi2Functions.h"} <= shipped


def test_xml_and_c_table_come_from_the_same_rows(fmus):
    """Each variable in modelDescription.xml appears in model_vars.c with the same index order."""
    for name, path in c_fmus(fmus).items():
        description = read_model_description(str(path))
        with zipfile.ZipFile(path) as zf:
            c_table = zf.read("sources/model_vars.c").decode()
        c_names = re.findall(r'^    \{"([^"]+)", CAUSALITY', c_table, flags=re.M)
        xml_names = [v.name for v in sorted(description.modelVariables, key=lambda v: v.valueReference)]
        assert c_names == xml_names, name


def test_sources_inside_the_fmu_rebuild_it(fmus, tmp_path):
    """Another tool can rebuild the binary from sources/ alone (with its own FMI headers)."""
    with zipfile.ZipFile(fmus["tire_point"]) as zf:
        zf.extractall(tmp_path)
    sources = sorted(str(p) for p in (tmp_path / "sources").glob("*.c"))
    result = subprocess.run(["gcc", "-shared", "-fPIC", f"-I{tmp_path / 'sources'}", "-o",
                             str(tmp_path / "rebuilt.so"), *sources, "-lm"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_validate_catches_a_missing_exported_symbol(fmus, tmp_path):
    """fmpy's XML validation passes such an FMU; the real load must not."""
    with zipfile.ZipFile(fmus["tire_point"]) as zf:
        zf.extractall(tmp_path / "unzipped")
    layer = tmp_path / "unzipped" / "sources" / "fmi2_layer.c"
    text = layer.read_text()
    assert "FMI2_Export fmi2Status fmi2DoStep(" in text
    layer.write_text(text.replace("FMI2_Export fmi2Status fmi2DoStep(", "fmi2Status not_exported_do_step("))
    sources = sorted(str(p) for p in (tmp_path / "unzipped" / "sources").glob("*.c"))
    library = tmp_path / "unzipped" / "binaries" / "linux64" / "tire_point.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-fvisibility=hidden",
                    f"-I{tmp_path / 'unzipped' / 'sources'}", "-o", str(library), *sources, "-lm"], check=True)
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(broken, "w") as zf:
        for file in (tmp_path / "unzipped").rglob("*"):
            if file.is_file():
                zf.write(file, file.relative_to(tmp_path / "unzipped").as_posix())
    result = cosim("validate", str(broken))
    assert result.returncode == 1
    assert "broken.fmu" in result.stdout and "fmi2DoStep" in result.stdout


def test_validate_refuses_a_file_that_is_not_an_fmu(tmp_path):
    bogus = tmp_path / "bogus.fmu"
    bogus.write_text("not a zip")
    result = cosim("validate", str(bogus))
    assert result.returncode == 2 and "bogus.fmu: not an FMU" in result.stderr


# ---- build: incremental, atomic, clear errors -----------------------------------------------

def test_build_skips_what_did_not_change_and_rebuilds_what_did(tmp_path, monkeypatch):
    monkeypatch.setattr(build_module, "project_root", lambda: tmp_path)
    folder = make_model(tmp_path / "src", tire_rows()) if (tmp_path / "src").mkdir() is None else None
    compiler = build_module.find_compiler()
    out = tmp_path / "fmus"
    first = build_module.build_model(folder, out, compiler)
    second = build_module.build_model(folder, out, compiler)
    assert first.rebuilt and not second.rebuilt
    (folder / "model.c").write_text((folder / "model.c").read_text() + "\n/* changed */\n")
    third = build_module.build_model(folder, out, compiler)
    assert third.rebuilt
    assert [p.name for p in out.iterdir()] == ["probe.fmu"]  # no temporary file left behind


def test_fixtures_are_built_by_the_tests_with_the_product_builder(fmus):
    """The fixture FMUs (tests/fixtures/fmu_src) are no models of fmu_src/, so `cosim build` does
    not build them; the test session builds them with the same builder into build/tests/fmus."""
    product = {f.name for f in build_module.model_folders()}
    fixtures = {f.name for f in build_module.model_folders(FIXTURE_FMU_SRC)}
    assert fixtures == {"quarter_body", "crash_probe", "end_probe", "type_probe"} and not product & fixtures
    assert all(fmus[name].parent == FIXTURE_FMUS for name in fixtures)


def test_build_without_a_compiler_is_bad_input(tmp_path):
    env = {"PATH": "/usr/bin:/bin", "CC": "no-such-compiler-cc"}
    import os

    result = cosim("build", env={**os.environ, **env})
    assert result.returncode == 2
    assert "no C compiler found" in result.stderr and "no-such-compiler-cc" in result.stderr


def test_build_of_an_unknown_model_suggests_the_nearest():
    result = cosim("build", "tire_pont")
    assert result.returncode == 2 and "did you mean 'tire_point'" in result.stderr


@pytest.mark.parametrize(
    "mutate, expected",
    [
        (lambda rows: rows + [dict(rows[0])], "variable 'stiffness': duplicate name"),
        (lambda rows: [{**rows[0], "causality": "paramter"}] + rows[1:],
         "causality 'paramter' is not one of parameter, calculatedParameter, input, output, local (did you mean 'parameter'?)"),
        (lambda rows: [{k: v for k, v in rows[0].items() if k != "unit"}] + rows[1:], "variable 'stiffness': a Real needs a unit"),
        (lambda rows: [{**rows[0], "start": "vehicle:tire.stifness"}] + rows[1:], "did you mean 'stiffness'"),
        (lambda rows: [{**rows[0], "start": -5.0}] + rows[1:], "start -5.0 is outside [1.0, None]"),
        (lambda rows: [{**rows[0], "on_demand": True}] + rows[1:], "variable 'stiffness': on_demand: is for Real outputs"),
    ],
)
def test_wrong_model_table_is_rejected_naming_file_and_variable(tmp_path, mutate, expected):
    folder = make_model(tmp_path, mutate(tire_rows()))
    with pytest.raises(InputError) as error:
        load_table(folder)
    assert str(folder / "model.yaml") in str(error.value)
    assert expected in str(error.value)


def test_per_wheel_rows_expand_in_wheel_order():
    table = load_table(fmu_src_dir() / "tire_point")
    names = [v.name for v in table.variables if v.name.startswith("tire_fz_")]
    assert names == [f"tire_fz_{w}" for w in ("fl", "fr", "ml", "mr", "rl", "rr")]
    fz_fl = table.by_name()["tire_fz_fl"]
    assert fz_fl.depends == ["hub_z_fl", "hub_vx_fl", "hub_vy_fl", "hub_vz_fl", "wheel_heading_fl",
                             "wheel_roll_rate_fl", "road_z_fl", "road_dzdx_fl", "road_dzdy_fl", "road_vz_fl"]


# ---- the FMI layer's guards ---------------------------------------------------------------

def _slave(path: Path, tmp_path: Path):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from orchestrator.fmu.callbacks import MessageLog

    description = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path / "unzipped"))
    log = MessageLog()
    slave = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="probe")
    slave.instantiate(callbacks=log.callbacks)
    vr = {v.name: v.valueReference for v in description.modelVariables}
    return slave, vr, log


def test_parameter_out_of_range_is_refused_and_stepping_after_an_error_fails(fmus, tmp_path):
    slave, vr, log = _slave(fmus["tire_point"], tmp_path)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        with pytest.raises(Exception):
            slave.setReal([vr["stiffness"]], [-1.0])
        assert "variable 'stiffness' = -1 is outside its range [1, inf]" in log.last_error()
        with pytest.raises(Exception):
            slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        assert "called after an earlier error" in log.last_error()
        slave.reset()  # reset recovers the instance
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    finally:
        slave.freeInstance()


def test_inputs_are_set_fast_but_nan_and_bad_references_are_refused(fmus, tmp_path):
    """fmi2SetReal's fast path (inputs without a range, model_real_plain_input) still refuses NaN and
    value references that are not Reals, with the generic path's messages; a set input is read back."""
    slave, vr, log = _slave(fmus["tire_point"], tmp_path)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr["hub_z_fl"], vr["hub_z_rr"]], [0.61, 0.62])
        assert slave.getReal([vr["hub_z_fl"], vr["hub_z_rr"]]) == [0.61, 0.62]
        with pytest.raises(Exception):
            slave.setReal([vr["hub_z_fl"]], [float("nan")])
        assert "variable 'hub_z_fl': value is NaN" in log.last_error()
        slave.reset()
        with pytest.raises(Exception):
            slave.setReal([10_000], [1.0])
        assert "value reference 10000 is not a Real variable of this FMU" in log.last_error()
    finally:
        slave.freeInstance()


def test_a_call_in_the_wrong_state_names_the_function_and_the_state(fmus, tmp_path):
    """The state table (fmu_src/common/fmi2_states.h) refuses a call where it is not allowed, naming
    the function, the state the instance is in and the states it is allowed in, and leaves the
    instance in the error state; a Model Exchange function refuses a Co-Simulation instance."""
    import ctypes

    slave, vr, log = _slave(fmus["xt28_body"], tmp_path)
    try:
        with pytest.raises(Exception):
            slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        assert log.last_error() == ("fmi2DoStep is not allowed in state 'instantiated'; it is allowed in: "
                                    "stepping (entered by fmi2ExitInitializationMode of a Co-Simulation "
                                    "instance)")
        with pytest.raises(Exception):
            slave.setupExperiment(startTime=0.0)
        assert "fmi2SetupExperiment: called after an earlier error" in log.last_error()
        slave.reset()
        set_time = slave.dll.fmi2SetTime
        set_time.argtypes, set_time.restype = [ctypes.c_void_p, ctypes.c_double], ctypes.c_int
        assert set_time(slave.component, 1.0) == 3  # fmi2Error
        assert log.last_error() == "fmi2SetTime needs a Model Exchange instance; this one is Co-Simulation"
        slave.reset()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        with pytest.raises(Exception):
            slave.setReal([vr["chassis_mass"]], [1.0])
        assert log.last_error().startswith("variable 'chassis_mass' cannot be set now (state 'stepping'): "
                                           "a fixed parameter can be set in: instantiated")
    finally:
        slave.freeInstance()


def test_outputs_cannot_be_set(fmus, tmp_path):
    slave, vr, log = _slave(fmus["tire_point"], tmp_path)
    try:
        with pytest.raises(Exception):
            slave.setReal([vr["tire_fz_fl"]], [1.0])
        assert "variable 'tire_fz_fl' cannot be set now" in log.last_error()
    finally:
        slave.freeInstance()


def test_on_demand_outputs_follow_every_step_and_input_change(fmus, tmp_path):
    """The road's cam outputs are computed only when read (model.yaml `on_demand: true`). Read at
    every step, after an input change without a step, or only at the end, they equal what an eager
    computation gives: with no envelope and no row length the middle cam is road_z itself, and two
    instances read differently agree bit for bit."""
    every, vr, _ = _slave(fmus["road"], tmp_path / "every")
    last, _, _ = _slave(fmus["road"], tmp_path / "last")
    cams = [vr[f"cam_{what}_{k}_fl"] for k in range(5) for what in ("z", "dzdx")]
    try:
        for slave in (every, last):
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.exitInitializationMode()
        for step in range(50):
            x = 0.37 * step
            for slave in (every, last):
                slave.setReal([vr["hub_x_fl"], vr["cam_half_base_fl"]], [x, 0.0])
            front, road_z = every.getReal([vr["cam_z_2_fl"], vr["road_z_fl"]])
            assert front == road_z  # read after an input change, before the step
            for slave in (every, last):
                slave.doStep(currentCommunicationPoint=step * 1e-3, communicationStepSize=1e-3)
            front, road_z = every.getReal([vr["cam_z_2_fl"], vr["road_z_fl"]])
            assert front == road_z
            for slave in (every, last):
                slave.setReal([vr["cam_half_base_fl"]], [0.2])
        assert every.getReal(cams) == last.getReal(cams)
        assert len(set(every.getReal(cams))) > 1  # a real profile, not a flat default
    finally:
        every.freeInstance()
        last.freeInstance()

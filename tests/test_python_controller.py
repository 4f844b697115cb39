"""The active EGH / L-EGH controller written in Python (fmu_src/python/egh_active, pythonfmu).

Reference: the C controller susp_active (fmu_src/susp_active/model.c), which the Python model mirrors
operation for operation. Swapping one for the other is one line of a run config
(configs/runs/active_egh_python_iso_f.yaml); the time series must agree within 1e-6 relative to each
signal's scale (measured: bit for bit).
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestrator.errors import InputError
from orchestrator.fmu.build import python_model_folders
from orchestrator.fmu.callbacks import MessageLog
from orchestrator.fmu.python_build import build_python_model
from orchestrator.fmu.validate import validate
from orchestrator.master import Simulator
from orchestrator.paths import configs_dir, fmu_out_dir
from orchestrator.study.run import prepare

C_RUN = configs_dir() / "runs" / "active_egh_iso_f.yaml"
PY_RUN = configs_dir() / "runs" / "active_egh_python_iso_f.yaml"
SHORT = ["experiment.stop=3.0"]
RELATIVE = 1e-6


def test_builds_validates_and_skips_when_up_to_date(fmus):
    assert "egh_active" in fmus
    assert validate(fmus["egh_active"]) == []
    folder = {f.name: f for f in python_model_folders()}["egh_active"]
    again = build_python_model(folder, fmu_out_dir())
    assert not again.rebuilt and again.path == fmus["egh_active"]
    with zipfile.ZipFile(fmus["egh_active"]) as zf:
        names = zf.namelist()
    assert "resources/variables.json" in names and "binaries/linux64/egh_active.so" in names


def _structure(path):
    """name -> (vr, type, causality, variability, min, max, start, output dependencies by name)."""
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    variables = root.find("ModelVariables").findall("ScalarVariable")
    names = [v.get("name") for v in variables]
    deps = {}
    for unknown in root.find("ModelStructure").find("Outputs"):
        deps[names[int(unknown.get("index")) - 1]] = sorted(names[int(i) - 1] for i in unknown.get("dependencies", "").split())
    rows = {}
    for v in variables:
        typed = v[0]
        rows[v.get("name")] = (v.get("valueReference"), typed.tag, v.get("causality"), v.get("variability"),
                               typed.get("min"), typed.get("max"), typed.get("start"), deps.get(v.get("name")))
    return rows


def test_same_variables_as_the_c_controller(fmus):
    """One table (fmu_src/susp_active/model.yaml) describes both FMUs."""
    assert _structure(fmus["egh_active"]) == _structure(fmus["susp_active"])


BRANCHES = ["components.susp.parameters.control_law=L-EGH", "components.susp.parameters.force_limit=60000",
            "components.susp.parameters.k_g_front=-300000", "components.susp.parameters.b_p_rear=5000",
            "components.susp.parameters.ideal_feedback=true"]


@pytest.mark.parametrize("overrides", [[], BRANCHES], ids=["default", "legh-limit-kg-bp-ideal"])
def test_time_series_equal_the_c_controller(fmus, overrides):
    """active_egh_iso_f, 3 s (default gains; then L-EGH, a force limit that is reached, k_g, b_p and
    the measured deflection, so every branch of the law runs), every recorded signal: |python - C| <= 1e-6 max(|C| over the run) per
    signal (the floor for signals near zero is relative to the signal's own scale, 1e-300 if it is all
    zero). Prints the worst relative difference and the per-step cost of each controller."""
    results = {}
    for name, config in (("C", C_RUN), ("Python", PY_RUN)):
        with Simulator(prepare(config, SHORT + overrides).system) as simulator:
            result = simulator.run()
        assert result.ok, result.reason
        results[name] = result
    c, py = results["C"], results["Python"]
    assert np.array_equal(c.time, py.time)
    frame_c, frame_py = c.frame(), py.frame()
    assert list(frame_c.columns) == list(frame_py.columns)
    worst, worst_name = 0.0, ""
    for column in frame_c.columns:
        a, b = frame_c[column].to_numpy(), frame_py[column].to_numpy()
        scale = max(float(np.abs(a).max()), 1e-300)
        rel = float(np.abs(a - b).max()) / scale
        if rel > worst:
            worst, worst_name = rel, column
        assert rel <= RELATIVE, f"{column}: max |python - C| / scale = {rel:.3g}"
    steps = len(c.time) - 1
    print(f"{len(frame_c.columns)} signals, worst relative difference {worst:.3g} {worst_name}; "
          f"susp fmi2DoStep per step: C {1e6 * c.step_seconds['susp'] / steps:.2f} us, "
          f"Python {1e6 * py.step_seconds['susp'] / steps:.2f} us")


def _instance(path, name):
    description = read_model_description(str(path))
    log = MessageLog()
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(loggingOn=True, callbacks=log.callbacks)
    return slave, {v.name: v.valueReference for v in description.modelVariables}, log


def test_feedthrough_outputs_follow_inputs_without_a_step(fmus):
    """Initialization mode, then stepping mode: set inputs, read outputs without doStep. Reference:
    the C controller, same calls (its layer updates outputs lazily)."""
    read = ["act_force_fl", "force_z_fl", "stroke_z_fl", "deflection_est_fl", "act_force_rr"]
    seen = {}
    for key in ("susp_active", "egh_active"):
        slave, vr, _ = _instance(fmus[key], key)
        values = []
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        values.append(slave.getReal([vr[n] for n in read]))
        slave.setReal([vr["arm_angle_fl"], vr["act_force_static_fl"]], [-0.25, -90000.0])
        values.append(slave.getReal([vr[n] for n in read]))
        slave.exitInitializationMode()
        slave.doStep(0.0, 1e-3)
        slave.setReal([vr["arm_angle_fl"], vr["chassis_vz_fl"]], [-0.2, 0.3])
        values.append(slave.getReal([vr[n] for n in read]))
        slave.doStep(1e-3, 1e-3)
        values.append(slave.getReal([vr[n] for n in read + ["force_demand_fl"]]))
        slave.terminate()
        slave.freeInstance()
        seen[key] = values
    assert seen["egh_active"] == seen["susp_active"]
    assert seen["egh_active"][1][0] != seen["egh_active"][0][0]  # the set inputs did reach the outputs
    assert seen["egh_active"][2][0] != seen["egh_active"][1][0]


def test_out_of_range_gain_is_refused_naming_it(fmus):
    """b_s_front is declared in [0, 1e6]: the FMU refuses 2e6 at set time naming it (fmpy, debug
    logging on); through the master an InputError naming it; through the CLI exit code 2."""
    slave, vr, log = _instance(fmus["egh_active"], "range")
    with pytest.raises(Exception):
        slave.setReal([vr["b_s_front"]], [2e6])
    assert "variable 'b_s_front' = 2e+06 is outside its range [0, 1e+06]" in log.last_error()
    slave.terminate()
    slave.freeInstance()

    with Simulator(prepare(PY_RUN, ["experiment.stop=0.01"]).system) as simulator:
        with pytest.raises(InputError, match="b_s_front"):
            simulator.run(parameters={("susp", "b_s_front"): 2e6})
        assert simulator.run().ok  # a refused value does not poison the simulator
    cli = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(PY_RUN), "--set", "experiment.stop=0.01",
                          "--set", "components.susp.parameters.b_s_front=2e6", "--out", "/nonexistent/never"],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and "b_s_front" in cli.stderr


def test_a_raising_controller_ends_the_run_with_the_traceback_line(fmus, monkeypatch):
    """A Python exception inside the controller's doStep (the law made to divide by zero at t >= 0.5 s,
    patched into the FMU's module, which runs in this process's interpreter) ends the run: ok False
    at the step that reaches 0.5 s, the reason holds the traceback's last line. The master instantiates FMUs with debug
    logging off and pythonfmu 0.7.0 then drops every message, errors included, so the test switches
    debug logging on for the controller; without it the run still fails at once (exit code 1) but
    the reason only says the FMU logged no message."""
    prepared = prepare(PY_RUN, ["experiment.stop=1.0"])
    with Simulator(prepared.system) as simulator:
        module = sys.modules["egh_active"]
        law = module.egh_force

        def failing(*args):
            if module_time[0] >= 0.5:
                return 1.0 / 0.0
            return law(*args)

        module_time = [0.0]
        original_step = module.EghActive._do_step

        def step(self, h):
            module_time[0] += h
            return original_step(self, h)

        monkeypatch.setattr(module, "egh_force", failing)
        monkeypatch.setattr(module.EghActive, "_do_step", step)
        k = [c.name for c in prepared.system.components].index("susp")
        start = time.perf_counter()
        quiet = simulator.run()
        assert not quiet.ok and "susp" in quiet.reason
        simulator.loaded.slaves[k].setDebugLogging(True, [])
        module_time[0] = 0.0
        result = simulator.run()
        elapsed = time.perf_counter() - start
    print(quiet.reason)
    print(result.reason)
    assert not result.ok
    assert "ZeroDivisionError: float division by zero" in result.reason
    assert re.search(r"susp returned an error at t = 0\.(499|5) s", result.reason)
    assert result.time[-1] == pytest.approx(0.5, abs=2e-3)
    assert elapsed < 30.0


def test_a_failed_set_up_exits_2_without_crashing(fmus, tmp_path):
    """force_time_constant = -1 passes the declared range (none) and is refused by the set-up, as in
    the C controller: bad input, exit code 2, nothing written, and the process ends cleanly
    (pythonfmu 0.7.0 frees objects it still uses after an exception; the slave pins them, else this
    exits with a segfault)."""
    cli = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(PY_RUN), "--set", "experiment.stop=0.01",
                          "--set", "metrics.enabled=false", "--set", "components.susp.parameters.force_time_constant=-1", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2, cli.stderr + cli.stdout
    assert "susp" in cli.stdout + cli.stderr and "force_time_constant" in cli.stdout + cli.stderr
    assert not (tmp_path / "out").exists()


def test_build_errors_are_input_errors(tmp_path, monkeypatch):
    """No pythonfmu, a table that is not there, an unknown fmu.yaml key: InputError (exit code 2)."""
    import orchestrator.fmu.python_build as python_build

    folder = {f.name: f for f in python_model_folders()}["egh_active"]
    monkeypatch.setattr(python_build.util, "find_spec", lambda name: None)
    with pytest.raises(InputError, match="pythonfmu is not installed"):
        build_python_model(folder, tmp_path, force=True)
    monkeypatch.undo()

    bad = tmp_path / "egh_bad"
    bad.mkdir()
    (bad / "model.py").write_text("")
    (bad / "fmu.yaml").write_text("name: egh_bad\ntable: ../nowhere\nscript: model.py\n")
    with pytest.raises(InputError, match="table: '../nowhere' is not a folder with a model.yaml"):
        build_python_model(bad, tmp_path)
    (bad / "fmu.yaml").write_text("name: egh_bad\ntable: ../nowhere\nscript: model.py\nvariables: []\n")
    with pytest.raises(InputError, match="variables"):
        build_python_model(bad, tmp_path)

"""The linear XT28 body (fmu_src/xt28_body_linear): its variable table taken from xt28_body's, the
exactness of its zero-order hold, its matrix exponential, and the matrices files it refuses.

The matrices files are written here by hand (the format of docs/body-linear.md) for systems with
closed-form solutions embedded in the body's interface: one state pair driven by one input, every
other entry zero. References: the closed-form step responses of a double integrator and of a damped
mass-spring oscillator; scipy.linalg.expm and scipy.signal.cont2discrete(method='zoh') for a random
stable 24-state system; exp of a rotation generator and of a Jordan block in closed form.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
import yaml
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from scipy.linalg import expm
from scipy.signal import cont2discrete

from orchestrator.errors import InputError
from orchestrator.fmu.model_table import load_table
from orchestrator.paths import fmu_src_dir, project_root

ROOT = project_root()
LINEAR = "xt28_body_linear"
DEFAULT_RESOURCE = "xt28_body_linear.txt"
EXACT = 1e-12  # relative: round-off of a few thousand steps


def cosim(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, cwd=cwd)


# ---- the interface and the matrices file ----------------------------------------------------------

class Interface:
    """The linear body's Real inputs and outputs (FMU order) and its parameters' start values."""

    def __init__(self, fmu: Path):
        description = read_model_description(str(fmu))
        variables = description.modelVariables
        self.inputs = [v.name for v in variables if v.causality == "input"]
        self.outputs = [v.name for v in variables if v.causality == "output"]
        self.parameters = {v.name: _start(v) for v in variables if v.causality == "parameter" and v.type != "String"}
        self.types = {v.name: v.type for v in variables}

    def typed(self, parameters: dict[str, float]) -> dict:
        """The values as fmpy's start_values take them: int for an Integer, bool for a Boolean."""
        kinds = {"Integer": int, "Boolean": bool}
        return {name: kinds.get(self.types[name], float)(value) for name, value in parameters.items()}

    def input(self, name: str) -> int:
        return self.inputs.index(name)

    def output(self, name: str) -> int:
        return self.outputs.index(name)


def _start(variable) -> float:  # noqa: ANN001 (fmpy ScalarVariable)
    if variable.type == "Boolean":
        return 1.0 if str(variable.start).lower() in ("true", "1") else 0.0
    return float(variable.start)


def linear_model_text(interface: Interface, states: list[str], A, B, C, D, *, u0=None, y0=None,  # noqa: ANN001
                      y_rate=None, parameters: dict | None = None, inputs: list[str] | None = None,
                      outputs: list[str] | None = None, model: str = "xt28_body") -> str:
    """A matrices file; inputs/outputs in another order permute B, D and C, D's rows accordingly."""
    nx = len(states)
    inputs_order = inputs or interface.inputs
    outputs_order = outputs or interface.outputs
    in_perm = [interface.input(n) for n in inputs_order]
    out_perm = [interface.output(n) for n in outputs_order]
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    B, C, D = B[:, in_perm], C[out_perm, :], D[np.ix_(out_perm, in_perm)]

    def numbers(values) -> str:  # noqa: ANN001
        return " ".join(repr(float(v)) for v in values)

    vectors = {"x0": np.zeros(nx), "u0": np.zeros(len(interface.inputs)) if u0 is None else np.asarray(u0),
               "y0": np.zeros(len(interface.outputs)) if y0 is None else np.asarray(y0),
               "y_rate": np.zeros(len(interface.outputs)) if y_rate is None else np.asarray(y_rate),
               "x_rate": np.zeros(nx)}
    vectors["u0"], vectors["y0"], vectors["y_rate"] = (vectors["u0"][in_perm], vectors["y0"][out_perm],
                                                       vectors["y_rate"][out_perm])
    parameters = interface.parameters if parameters is None else parameters
    lines = ["# written by tests/test_body_linear.py", "cosim-linear-model 1", f"model {model}",
             f"states {nx}", " ".join(states), f"inputs {len(inputs_order)}", " ".join(inputs_order),
             f"outputs {len(outputs_order)}", " ".join(outputs_order), f"parameters {len(parameters)}",
             *(f"{name} {float(value)!r}" for name, value in parameters.items()), ""]
    lines += [f"{key} {numbers(values)}" for key, values in vectors.items()]
    for name, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        lines += [f"{name} {M.shape[0]} {M.shape[1]}", *(numbers(row) for row in M)]
    return "\n".join([*lines, "end"]) + "\n"


@pytest.fixture(scope="module")
def linear_fmu(fmus) -> Path:
    return fmus[LINEAR]


@pytest.fixture(scope="module")
def interface(linear_fmu) -> Interface:
    return Interface(linear_fmu)


def oscillator(interface: Interface, k: float, m: float = 1000.0, c: float = 2000.0, F0: float = 5.0e4,
               z0: float = 1.8, **kwargs) -> str:
    """Chassis heave as a mass-spring-damper (k = 0: a double integrator) driven by tire_fz_fl about
    its static load F0; z_cm and z_cm_rate are its position and velocity, seat_az sees the force
    directly (D = 1/m); hub_x_fl drifts at 1.5 m/s from 2 m."""
    nu, ny = len(interface.inputs), len(interface.outputs)
    A = [[0.0, 1.0], [-k / m, -c / m]]
    B = np.zeros((2, nu))
    B[1, interface.input("tire_fz_fl")] = 1.0 / m
    C = np.zeros((ny, 2))
    C[interface.output("z_cm"), 0] = C[interface.output("z_cm_rate"), 1] = 1.0
    C[interface.output("energy"), 1] = 7.0  # an on-demand output: computed when read
    D = np.zeros((ny, nu))
    D[interface.output("seat_az"), interface.input("tire_fz_fl")] = 1.0 / m
    u0 = np.zeros(nu)
    u0[interface.input("tire_fz_fl")] = F0
    y0, y_rate = np.zeros(ny), np.zeros(ny)
    y0[interface.output("z_cm")] = z0
    y0[interface.output("hub_x_fl")], y_rate[interface.output("hub_x_fl")] = 2.0, 1.5
    return linear_model_text(interface, ["q_z", "u_vz"], A, B, C, D, u0=u0, y0=y0, y_rate=y_rate, **kwargs)


def oscillator_step_response(t: np.ndarray, k: float, m: float = 1000.0, c: float = 2000.0,
                             F: float = -5.0e4) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of m x'' + c x' + k x = F from rest (underdamped, or k = 0)."""
    if k == 0.0:
        rate = c / m  # x' = F/c (1 - exp(-c t / m))
        return F / c * (t - (1.0 - np.exp(-rate * t)) / rate), F / c * (1.0 - np.exp(-rate * t))
    wn, zeta = math.sqrt(k / m), c / (2.0 * math.sqrt(k * m))
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    decay = np.exp(-zeta * wn * t)
    x = F / k * (1.0 - decay * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))
    return x, F / k * wn * wn / wd * decay * np.sin(wd * t)


def simulate(fmu: Path, matrices: Path | None, stop: float, h: float, outputs: list[str], **parameters):
    start = {"matrices": str(matrices)} if matrices else {}
    return fmpy.simulate_fmu(str(fmu), stop_time=stop, step_size=h, output_interval=h,
                             start_values={**start, **parameters}, output=outputs)


# ---- the variable table: taken from xt28_body's ---------------------------------------------------

def test_the_table_is_xt28_bodys_parameters_inputs_and_outputs_plus_matrices():
    body, linear = load_table(fmu_src_dir() / "xt28_body"), load_table(fmu_src_dir() / LINEAR)
    interface_rows = [(v.name, v.type, v.causality, v.variability, v.unit, v.start, v.min, v.max, v.on_demand)
                      for v in body.variables if v.causality in ("parameter", "input", "output")]
    linear_rows = [(v.name, v.type, v.causality, v.variability, v.unit, v.start, v.min, v.max, v.on_demand)
                   for v in linear.variables if v.name != "matrices"]
    assert linear_rows == interface_rows
    assert linear.by_name()["matrices"].type == "String" and not linear.states and not linear.model_exchange
    assert "ignored" in linear.by_name()["integrator_order"].description  # a key changed by the own row
    assert linear.variables_from == "xt28_body"
    assert linear.table_files == [fmu_src_dir() / LINEAR / "model.yaml", fmu_src_dir() / "xt28_body" / "model.yaml"]


def test_variables_from_a_table_that_takes_its_rows_itself_is_refused(tmp_path):
    for name, source in (("first", "../xt28_body_linear_copy"), ("xt28_body_linear_copy", None)):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "model.c").write_text("")
        table = {"name": name, "sources": ["model.c"], "variables": []}
        table["variables_from"] = {"table": source or str(fmu_src_dir() / "xt28_body"), "causalities": ["input"]}
        (folder / "model.yaml").write_text(yaml.safe_dump(table))
    assert load_table(tmp_path / "xt28_body_linear_copy").variables  # one level: fine
    with pytest.raises(InputError, match="takes its rows from another table itself"):
        load_table(tmp_path / "first")
    bad = yaml.safe_load((tmp_path / "first" / "model.yaml").read_text())
    bad["variables_from"] = {"table": "../xt28_body_linear_copy", "causalities": ["inptu"]}
    (tmp_path / "first" / "model.yaml").write_text(yaml.safe_dump(bad))
    with pytest.raises(InputError, match="causality 'inptu' is not one of .*did you mean 'input'"):
        load_table(tmp_path / "first")


# ---- exact integration --------------------------------------------------------------------------

@pytest.mark.parametrize("h", [1e-3, 1e-2, 0.0371, 0.25])
def test_zero_order_hold_is_exact_for_a_mass_spring_damper_at_any_step(linear_fmu, interface, tmp_path, h):
    """Reference: the closed-form step response (the input tire_fz_fl held at 0, du = -F0 = -50 kN);
    k = 40 kN/m, m = 1 t, c = 2 kN s/m (1.0 Hz, damping ratio 0.16). The file lists its inputs and
    outputs in reverse order: the FMU maps them by name."""
    k = 4.0e4
    path = tmp_path / "oscillator.txt"
    path.write_text(oscillator(interface, k, inputs=interface.inputs[::-1], outputs=interface.outputs[::-1]))
    result = simulate(linear_fmu, path, 3.0, h, ["z_cm", "z_cm_rate"])
    x, v = oscillator_step_response(result["time"], k)
    amplitude = 5.0e4 / k
    assert np.abs(result["z_cm"] - 1.8 - x).max() < EXACT * amplitude
    assert np.abs(result["z_cm_rate"] - v).max() < EXACT * amplitude * math.sqrt(k / 1000.0)


def test_a_double_integrator_its_feedthrough_drift_and_on_demand_output(linear_fmu, interface, tmp_path):
    """k = 0: a damped double integrator (closed form above); seat_az = D du = -F0/m from the first
    step (at t = 0 the inputs are those of the operating point: 0); hub_x_fl = y0 + y_rate t; the
    on-demand energy = its row of C times dx, when read."""
    path = tmp_path / "integrator.txt"
    path.write_text(oscillator(interface, 0.0))
    result = simulate(linear_fmu, path, 2.0, 0.01, ["z_cm", "z_cm_rate", "seat_az", "hub_x_fl", "energy"])
    t = result["time"]
    x, v = oscillator_step_response(t, 0.0)
    assert np.abs(result["z_cm"] - 1.8 - x).max() < EXACT * np.abs(x).max()
    assert np.abs(result["z_cm_rate"] - v).max() < EXACT * np.abs(v).max()
    assert result["seat_az"][0] == 0.0 and np.all(result["seat_az"][1:] == -5.0e4 / 1000.0)
    np.testing.assert_allclose(result["hub_x_fl"], 2.0 + 1.5 * t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(result["energy"], 7.0 * result["z_cm_rate"], rtol=1e-15, atol=0)


def test_a_random_stable_24_state_system_against_scipy_zoh(linear_fmu, interface, tmp_path):
    """Reference: scipy.signal.cont2discrete(method='zoh') (scipy.linalg.expm), iterated. A random
    stable 24 x 24 A (eigenvalues -0.5 .. -20 1/s in a random basis), B 24 x 42, the first 24 eager
    outputs reading the states, every input at 0 (du = -u0). h = 0.3 s needs the scaled Padé [13/13]."""
    rng = np.random.default_rng(14)
    nx, nu, ny = 24, len(interface.inputs), len(interface.outputs)
    basis = rng.normal(size=(nx, nx))
    A = basis @ np.diag(-rng.uniform(0.5, 20.0, nx)) @ np.linalg.inv(basis)
    B = rng.normal(size=(nx, nu))
    u0 = rng.normal(size=nu)
    eager = [n for n in interface.outputs if n not in ("energy", "angmom_x", "angmom_y", "angmom_z")][:nx]
    C = np.zeros((ny, nx))
    for j, name in enumerate(eager):
        C[interface.output(name), j] = 1.0
    path = tmp_path / "random.txt"
    path.write_text(linear_model_text(interface, [f"s{j}" for j in range(nx)], A, B, C, np.zeros((ny, nu)), u0=u0))
    for h, steps in ((0.01, 100), (0.3, 10)):
        assert np.linalg.norm(A * h, 1) > 5.371920351148152 or h < 0.1  # the scaled path is taken
        result = simulate(linear_fmu, path, h * steps, h, eager)
        Ad, Bd, *_ = cont2discrete((A, B, np.eye(nx), np.zeros((nx, nu))), h, method="zoh")
        x, expected = np.zeros(nx), [np.zeros(nx)]
        for _ in range(steps):
            x = Ad @ x + Bd @ -u0
            expected.append(x)
        got = np.column_stack([result[name] for name in eager])
        assert np.abs(got - np.array(expected)).max() < EXACT * np.abs(expected).max(), h


@pytest.fixture(scope="module")
def zoh_library(tmp_path_factory) -> ctypes.CDLL:
    """fmu_src/xt28_body_linear/zoh.c alone (FMI-free), as a shared library."""
    library = tmp_path_factory.mktemp("zoh") / "zoh.so"
    source = fmu_src_dir() / LINEAR / "zoh.c"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(library), str(source), "-lm"], check=True)
    lib = ctypes.CDLL(str(library))
    lib.matrix_exponential.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
    return lib


def c_expm(lib: ctypes.CDLL, M: np.ndarray) -> np.ndarray:
    M = np.ascontiguousarray(M, dtype=float)
    E = np.empty_like(M)
    assert lib.matrix_exponential(M.shape[0], M.ctypes.data, E.ctypes.data) == 0
    return E


@pytest.mark.parametrize("norm", [1e-3, 0.1, 0.5, 1.5, 4.0, 40.0])  # Padé 3, 5, 7, 9, 13, 13 scaled
def test_matrix_exponential_against_scipy(zoh_library, norm):
    rng = np.random.default_rng(int(norm * 1000))
    M = rng.normal(size=(30, 30)) - 2.0 * np.eye(30)
    M *= norm / np.linalg.norm(M, 1)
    reference = expm(M)
    assert np.linalg.norm(c_expm(zoh_library, M) - reference, 1) < EXACT * np.linalg.norm(reference, 1)


def test_matrix_exponential_of_closed_forms(zoh_library):
    """exp([[0, w], [-w, 0]] t) is a rotation by w t; exp of a Jordan block J = lambda I + N is
    e^lambda (I + N + N^2/2)."""
    for angle in (1e-4, 0.7, 3.0, 50.0):
        rotation = c_expm(zoh_library, np.array([[0.0, angle], [-angle, 0.0]]))
        expected = np.array([[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
        assert np.abs(rotation - expected).max() < 1e-14 * max(1.0, angle)
    jordan = -0.5 * np.eye(3) + np.diag([1.0, 1.0], 1)
    expected = math.exp(-0.5) * np.array([[1.0, 1.0, 0.5], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
    assert np.abs(c_expm(zoh_library, jordan) - expected).max() < 1e-15


# ---- the FMU as a product: validation, another importer, the XT28 run -----------------------------

def with_default_matrices(fmu: Path, text: str, out: Path) -> Path:
    """A copy of the FMU whose resources/ ship `text` as their one linear model."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as target:
        for member in source.infolist():
            if not (member.filename.startswith("resources/") and member.filename.endswith(".txt")):
                target.writestr(member, source.read(member))
        target.writestr(f"resources/{DEFAULT_RESOURCE}", text)
    return out


def test_with_a_file_in_its_resources_it_validates_and_runs_in_fmpy(linear_fmu, interface, tmp_path):
    fmu = with_default_matrices(linear_fmu, oscillator(interface, 4.0e4), tmp_path / f"{LINEAR}.fmu")
    assert validate_fmu(str(fmu)) == []
    result = cosim("validate", str(fmu))
    assert result.returncode == 0 and "ok" in result.stdout, result.stdout + result.stderr
    run = simulate(fmu, None, 1.0, 1e-3, ["z_cm"])  # no matrices parameter: the shipped file
    x, _ = oscillator_step_response(run["time"], 4.0e4)
    assert np.abs(run["z_cm"] - 1.8 - x).max() < EXACT


def test_swapping_the_body_of_an_xt28_run_is_one_line(fmus, interface, tmp_path):
    """configs/runs/passive_track.yaml with components.body.fmu set to the linear body and a file
    linearized (here: written) at that run's parameters; a frozen body (A = B = C = D = 0) at
    xt28_body's initial outputs, drifting at the run's speed: the run connects, binds and runs."""
    from orchestrator.config.schema import read_run_config
    from orchestrator.system.assembly import build_system

    swap = [f"components.body.fmu={fmus[LINEAR]}"]
    config, loaded = read_run_config(str(ROOT / "configs/runs/passive_track.yaml"), swap)
    body = next(c for c in build_system(config, loaded).components if c.name == "body")
    parameters = {name: float(body.parameters.get(name, value)) for name, value in interface.parameters.items()}
    initial = fmpy.simulate_fmu(str(fmus["xt28_body"]), stop_time=1e-3, step_size=1e-3,
                                start_values=interface.typed(parameters), output=interface.outputs)[0]
    y0 = np.array([initial[name] for name in interface.outputs])
    y_rate = np.array([parameters["speed"] if n == "x_cm" or n.startswith("hub_x_") else 0.0
                       for n in interface.outputs])
    u0 = np.zeros(len(interface.inputs))
    for name in interface.inputs:
        static = {"tire_fz": "tire_fz_static", "act_force": "act_force_static"}.get(name.rsplit("_", 1)[0])
        if static:
            u0[interface.input(name)] = initial[f"{static}_{name.rsplit('_', 1)[1]}"]
    ny, nu = len(interface.outputs), len(interface.inputs)
    path = tmp_path / "frozen.txt"
    path.write_text(linear_model_text(interface, ["s"], [[0.0]], np.zeros((1, nu)), np.zeros((ny, 1)),
                                      np.zeros((ny, nu)), u0=u0, y0=y0, y_rate=y_rate, parameters=parameters))
    out = tmp_path / "run"
    result = cosim("run", "configs/runs/passive_track.yaml", *("--set", swap[0]),
                   "--set", f"components.body.parameters.matrices={path}", "--set", "experiment.stop=0.5",
                   "--set", "metrics.enabled=false", "--out", str(out))
    assert result.returncode == 0, result.stderr
    import pandas as pd

    series = pd.read_parquet(out / "timeseries.parquet")
    np.testing.assert_allclose(series["body.x_cm"], y0[interface.output("x_cm")] + parameters["speed"] * series["time"],
                               rtol=0, atol=1e-12)


# ---- bad input: exit 2, nothing written, the file and the fault named ------------------------------

def _replace_line(text: str, starts: str, new: str) -> str:
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith(starts))
    return "\n".join([*lines[:k], new, *lines[k + 1:]]) + "\n"


def _without_gravity(interface: Interface) -> str:
    return oscillator(interface, 4.0e4, parameters={n: v for n, v in interface.parameters.items() if n != "gravity"})


# case -> (the file from the good one and the interface, or None for no file; what the message says)
BAD_FILES = {
    "missing file": (None, ["cannot be opened", "No such file"]),
    "wrong input name": (lambda t, i: t.replace(" tire_fz_fl ", " tire_fz_front ", 1),
                         ["input 'tire_fz_front' is not a Real input", "cosim linearize"]),
    "an output missing": (lambda t, i: oscillator(i, 4.0e4, outputs=i.outputs[1:]),
                          ["has no output 'seat_ax' (it lists 118 outputs, the FMU has 119)"]),
    "a parameter missing": (lambda t, i: _without_gravity(i), ["does not give parameter gravity"]),
    "malformed number": (lambda t, i: _replace_line(t, "0.0 1.0", "0.0 1.0.0"),
                         ["line", "expected A[0][1] (row 1, column 2) (a finite number), found '1.0.0'"]),
    "another model": (lambda t, i: t.replace("model xt28_body\n", "model quarter_body\n"),
                      ["a linear model of 'quarter_body', expected one of 'xt28_body'"]),
    "wrong matrix size": (lambda t, i: t.replace("\nA 2 2\n", "\nA 2 3\n"), ["A is 2 x 3, expected 2 x 2"]),
    "text after end": (lambda t, i: t + "A 1 1\n", ["'A' after 'end'"]),
}


@pytest.mark.parametrize("case", [*BAD_FILES, "a parameter that differs", "no shipped model matches"])
def test_a_file_that_does_not_match_is_refused_with_exit_2(linear_fmu, interface, tmp_path, case):
    path = tmp_path / "model.txt"
    good = oscillator(interface, 4.0e4)
    extra = []
    if case == "a parameter that differs":
        path.write_text(good)
        extra, expected = ["--set", "chassis_mass=25000"], [
            "parameter chassis_mass = 25000 in this run", "linearized at chassis_mass = 21989.999",
            "cosim linearize CONFIG --out FILE"]
    elif case == "no shipped model matches":
        extra, expected = ["--set", "speed=1.2"], [
            "the parameter matrices is empty and no linear model in the FMU's resources/ was linearized at this "
            "run's parameters", "speed_iso.txt: speed 1.6667 (this run: 1.2)", "speed_track.txt: speed 1 (this run: 1.2)",
            "cosim linearize CONFIG --out FILE"]
    else:
        edit, expected = BAD_FILES[case]
        if edit:
            bad = edit(good, interface)
            assert bad != good
            path.write_text(bad)
    if case != "no shipped model matches":
        extra += ["--set", f"matrices={path}"]
        expected = [*expected, f"matrices file '{path}'"] if case != "a parameter that differs" else expected
    out = tmp_path / "out"
    result = cosim("run", str(linear_fmu), *extra, "--set", "experiment.stop=0.1", "--out", str(out))
    assert result.returncode == 2, result.stderr
    assert not out.exists()
    message = result.stderr.strip().splitlines()
    assert len(message) == 1 and "Traceback" not in result.stderr
    for part in expected:
        assert part in message[0], (part, message[0])


def test_at_small_amplitude_the_linear_body_agrees_with_the_non_linear_one(fmus, tmp_path):
    """ISO 8608 class A at 0.5 m/s (the point tire, passive suspension), 30 s: the body linearized at
    0.5 m/s (cosim linearize) and the non-linear body give the same seat accelerations and tire
    forces within 2 % RMS of the non-linear signal (measured: about 0.1 %)."""
    import pandas as pd

    from orchestrator.cli import main

    settings = ["components.body.parameters.speed=0.5", "components.road.parameters.iso_class=A",
                "experiment.stop=30", "record.signals=[body.seat_a*, tire.tire_fz_*]"]
    model = tmp_path / "speed_0.5.txt"
    assert main(["linearize", str(ROOT / "configs" / "runs" / "static_flat.yaml"), "--set", settings[0],
                 "--out", str(model)]) == 0
    frames = {}
    for body, extra in (("non-linear", []), ("linear", [f"components.body.fmu={fmus[LINEAR]}",
                                                         f"components.body.parameters.matrices={model}"])):
        out = tmp_path / body
        args = [a for s in [*settings, *extra] for a in ("--set", s)]
        assert main(["run", str(ROOT / "configs" / "runs" / "passive_iso_f.yaml"), *args, "--out", str(out)]) == 0
        frames[body] = pd.read_parquet(out / "timeseries.parquet")
    reference, linear = frames["non-linear"], frames["linear"]
    signals = [c for c in reference.columns if c.startswith(("body.seat_a", "tire.tire_fz_"))]
    assert len(signals) == 9
    for name in signals:
        signal = reference[name] - (reference[name].mean() if name.startswith("tire.") else 0.0)
        error = np.sqrt(((linear[name] - reference[name]) ** 2).mean()) / np.sqrt((signal ** 2).mean())
        assert error < 0.02, (name, error)


def test_two_shipped_models_at_the_run_s_parameters_are_refused(linear_fmu, tmp_path):
    """Which of two would hold would be a matter of listing order: the run must name one."""
    copy = tmp_path / f"{LINEAR}.fmu"
    shutil.copy(linear_fmu, copy)
    with zipfile.ZipFile(copy) as zf:
        shipped = zf.read("resources/speed_iso.txt")
    with zipfile.ZipFile(copy, "a") as zf:
        zf.writestr("resources/speed_iso_again.txt", shipped)
    result = cosim("run", str(copy), "--set", "experiment.stop=0.1", "--out", str(tmp_path / "out"))
    assert result.returncode == 2 and "two linear models in the FMU's resources/ were linearized at this run's " \
                                      "parameters" in result.stderr, result.stderr
    assert not (tmp_path / "out").exists()

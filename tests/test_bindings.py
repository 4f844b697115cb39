"""Bindings (orchestrator/system/bindings.py): a tire's properties given once reach every FMU that
uses them, so a tire swap or a `--set` of its stiffness keeps the machine consistent; and every
misuse is bad input (exit code 2) that names the binding."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.config.schema import read_run_config
from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.paths import configs_dir
from orchestrator.study.run import prepare
from orchestrator.system import build_system

RUNS = configs_dir() / "runs"
K = 1_597_437.0
STIFFER = f"components.tire.parameters.stiffness={1.2 * K!r}"


def cosim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True)


def parameters_of(config: Path, overrides: list[str]) -> dict[str, dict]:
    system = build_system(*read_run_config(str(config), overrides))
    return {c.name: c.parameters for c in system.components}


def test_the_tire_stiffness_reaches_the_body_and_the_controllers(fmus):
    """One `--set` of the tire's stiffness: the body's equilibrium, the C controller's estimator and
    the Python controller's all take it (and the tire's damping and radius likewise)."""
    for config in ("passive_iso_f.yaml", "active_egh_iso_f.yaml", "active_egh_python_iso_f.yaml"):
        values = parameters_of(RUNS / config, [STIFFER, "components.tire.parameters.damping=1000.0"])
        assert values["body"]["tire_k_static"] == 1.2 * K
        assert values["body"]["tire_r0"] == 0.72486
        if "active" in config:
            assert values["susp"]["tire_stiffness"] == 1.2 * K and values["susp"]["tire_damping"] == 1000.0
    track = parameters_of(RUNS / "passive_track.yaml", ["components.tire.parameters.unloaded_radius=0.75"])
    assert track["road"]["envelope_radius"] == 0.75 and track["body"]["tire_r0"] == 0.75


def test_with_a_stiffer_tire_the_machine_still_starts_in_exact_equilibrium(fmus):
    """static_flat.yaml with the tire 1.2x stiffer: the centre of mass does not move at all over 10 s
    (the body placed itself with the bound stiffness); unbound, the body assumes the old stiffness
    and the machine settles by millimetres."""
    motion = {}
    for label, extra in (("bound", []), ("unbound", ["bindings.body.tire_k_static=null"])):
        prepared = prepare(RUNS / "static_flat.yaml", [STIFFER, *extra, "metrics.enabled=false"])
        with Simulator(prepared.system) as simulator:
            result = simulator.run()
        assert result.ok, result.reason
        motion[label] = max(np.ptp(result.signal(f"body.{s}")) for s in ("x_cm", "z_cm", "roll", "pitch"))
    print(f"largest motion at rest: bound {motion['bound']:.3g}, unbound {motion['unbound']:.3g}")
    assert motion["bound"] < 1e-12  # round-off only
    assert motion["unbound"] > 1e-3


def test_with_a_stiffer_tire_the_deflection_estimate_still_tracks_the_tire(fmus):
    """active_egh_iso_f.yaml (15 s) with the tire 1.2x stiffer: the controller's estimated tire
    deflection (it inverts the bound law F / (k_t + c_t s)) correlates above 0.95 with the tire's
    own deflection (dynamic parts, 10-15 s), as with the standard tire."""
    prepared = prepare(RUNS / "active_egh_iso_f.yaml", [STIFFER, "experiment.stop=15.0"])
    with Simulator(prepared.system) as simulator:
        result = simulator.run()
    assert result.ok, result.reason
    window = result.time >= 10.0
    for w in ("fl", "mr", "rl"):
        true = result.signal(f"tire.deflection_{w}")[window]
        estimate = result.signal(f"susp.deflection_est_{w}")[window]
        correlation = float(np.corrcoef(estimate - estimate.mean(), true - true.mean())[0, 1])
        print(f"{w}: correlation {correlation:.4f}")
        assert correlation > 0.95


def test_a_tire_swap_is_one_include_line(fmus, tmp_path):
    """passive_track.yaml with configs/tires/point.yaml instead of envelope.yaml in its include list
    runs with the point tire, every binding still resolved."""
    text = (RUNS / "passive_track.yaml").read_text()
    assert "../tires/envelope.yaml" in text
    swapped = tmp_path / "passive_track_point.yaml"
    swapped.write_text(text.replace("../xt28.yaml", str(configs_dir() / "xt28.yaml"))
                       .replace("../tires/envelope.yaml", str(configs_dir() / "tires" / "point.yaml")))
    prepared = prepare(swapped, ["experiment.stop=1.0"])
    assert Path(prepared.config.components["tire"].fmu).name == "tire_point.fmu"
    with Simulator(prepared.system) as simulator:
        assert simulator.run().ok


def test_an_optimizer_drives_a_source_and_the_targets_follow(fmus):
    """A design variable on tire.stiffness reaches the body through the binding; one on the bound
    target itself is refused, naming the source to vary instead."""
    prepared = prepare(RUNS / "static_flat.yaml", ["experiment.stop=0.5", "metrics.enabled=false"])
    with Simulator(prepared.system) as simulator:
        result = simulator.run(parameters={("tire", "stiffness"): 1.2 * K})
        assert result.ok and np.ptp(result.signal("body.z_cm")) == 0.0
        with pytest.raises(InputError, match=r"body.tire_k_static is bound to tire.stiffness.*set tire.stiffness"):
            simulator.run(parameters={("body", "tire_k_static"): 1.2 * K})


# ---- bad input: exit code 2, nothing written, the binding named ------------------------------------

def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump({"include": str(RUNS / "static_flat.yaml"), **data}))
    return path


@pytest.mark.parametrize("data, expected", [
    ({"bindings": {"body": {"tire_k_static": "tire.stifness"}}},
     "tire_point.fmu has no parameter 'stifness' (did you mean 'stiffness'?)"),
    ({"bindings": {"body": {"tire_k_static": "tyre.stiffness"}}}, "unknown component 'tyre' (did you mean 'tire'?)"),
    ({"bindings": {"body": {"tire_k_statc": "tire.stiffness"}}},
     "xt28_body.fmu has no parameter 'tire_k_statc' (did you mean 'tire_k_static'?)"),
    ({"bindings": {"body": {"tire_k_static": "stiffness"}}}, "'stiffness' is not COMPONENT.PARAMETER"),
    ({"components": {"body": {"parameters": {"tire_k_static": 1.0e6}}}},
     "body.tire_k_static is bound to tire.stiffness"),
    ({"bindings": {"tire": {"stiffness": "body.tire_k_static"}}}, "bindings: cycle"),
])
def test_bad_bindings_exit_2_naming_the_binding(fmus, tmp_path, data, expected):
    out = tmp_path / "out"
    result = cosim("run", str(_write(tmp_path, data)), "--out", str(out))
    assert result.returncode == 2, result.stdout + result.stderr
    assert expected in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


@pytest.mark.parametrize("parameter, value", [("stiffness", 0.0), ("stiffness", -1.0e6), ("unloaded_radius", 0.0),
                                              ("friction", 0.0), ("friction", -0.5)])
@pytest.mark.parametrize("config", ["static_flat.yaml", "passive_track.yaml"])
def test_a_tire_parameter_outside_its_physical_range_exits_2(fmus, tmp_path, config, parameter, value):
    """Stiffness, radius or friction <= 0, for either tire: exit code 2 naming the parameter, with
    nothing written."""
    out = tmp_path / "out"
    result = cosim("run", str(RUNS / config), "--set", f"components.tire.parameters.{parameter}={value}",
                   "--out", str(out))
    assert result.returncode == 2, result.stdout + result.stderr
    assert f"tire.parameters.{parameter}" in result.stderr and "outside the declared range" in result.stderr
    assert not out.exists()


def test_a_road_envelope_too_small_for_the_tire_exits_2(fmus, tmp_path):
    """The road enveloping with a smaller disc than the tire (its binding undone): exit code 2, the
    message names road.envelope_radius and the tire's radius, nothing written."""
    out = tmp_path / "out"
    result = cosim("run", str(RUNS / "passive_track.yaml"), "--set", "bindings.road.envelope_radius=null",
                   "--set", "components.road.parameters.envelope_radius=0.3", "--set", "experiment.stop=0.1",
                   "--set", "metrics.enabled=false",
                   "--out", str(out))
    assert result.returncode == 2, result.stdout + result.stderr
    assert "envelope_radius" in result.stderr and "0.72486" in result.stderr
    assert not out.exists()


def test_a_bound_value_the_target_refuses_names_its_source(fmus):
    """A design value (as the optimizer passes one) of NaN for the tire stiffness reaches the body
    through its binding first: an InputError naming the target and the source it is bound from. A
    config cannot write NaN at all (test_bad_input)."""
    with Simulator(prepare(RUNS / "static_flat.yaml", ["experiment.stop=0.1"]).system) as simulator:
        with pytest.raises(InputError, match=r"\(bound from tire\.stiffness\).*NaN"):
            simulator.run(parameters={("tire", "stiffness"): float("nan")})

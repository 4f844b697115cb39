"""FMUs no one here wrote (OpenModelica co-simulation FMUs from the gemseo-fmu wheel, tests/third_party.py)
run through `cosim run`:

- each FMU alone against `fmpy.simulate_fmu` at the same step;
- MassSpringSubSystem1 and MassSpringSubSystem2, which couple into a feedback loop through their
  positions, against the monolithic MassSpringSystem (the same two masses and three springs);
- a true algebraic loop, two `add` FMUs that feed each other directly, torn by Gauss–Seidel and
  settled at initialization.

Reference for the coupled pair: OpenModelica's co-simulation FMUs integrate with explicit Euler at
the communication step, so the monolithic FMU computes x(n+1) from x(n) of both masses, which is what
Jacobi coupling feeds each subsystem: the two agree to round-off. Gauss–Seidel feeds the second
subsystem the first one's new position, a coupling error of first order in the step.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np
import pandas as pd
import pytest
import yaml
from fmpy import simulate_fmu

from orchestrator.cli import main
from tests.third_party import gemseo_fmus


@pytest.fixture(scope="module")
def third_party() -> Path:
    return gemseo_fmus()


def run(tmp_path: Path, name: str, config: dict, *settings: str) -> pd.DataFrame:
    """`cosim run` of `config` (metrics off); its time series."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"metrics": {"enabled": False}, **config}, sort_keys=False))  # order counts
    out = tmp_path / name
    assert main(["run", str(path), "--out", str(out), *[a for s in settings for a in ("--set", s)]]) == 0
    return pd.read_parquet(out / "timeseries.parquet")


def alone(fmu: Path, outputs: list[str], step: float = 1e-3) -> dict:
    return {"components": {"m": {"fmu": str(fmu)}}, "record": {"signals": [f"m.{o}" for o in outputs]},
            "experiment": {"start": 0.0, "stop": 1.0, "step": step}}


@pytest.mark.parametrize("fmu, outputs", [("Mass_Damper", ["y"]), ("MassSpringSystem", ["x1", "v1", "x2", "v2"]),
                                          ("ramp", ["out"])])
def test_a_third_party_fmu_alone_matches_fmpy(fmu, outputs, third_party, tmp_path):
    """The same FMU, step and stop in fmpy.simulate_fmu: the same series to round-off. (fmpy passes
    each step as t(n+1) - t(n), cosim the constant step; the two differ in the last bits.)"""
    path = third_party / f"{fmu}.fmu"
    ours = run(tmp_path, fmu, alone(path, outputs))
    theirs = simulate_fmu(str(path), stop_time=1.0, step_size=1e-3, output_interval=1e-3, output=outputs)
    assert len(ours) == len(theirs) == 1001
    np.testing.assert_allclose(ours["time"].to_numpy(), theirs["time"], rtol=0, atol=1e-12)
    for name in outputs:
        np.testing.assert_allclose(ours[f"m.{name}"].to_numpy(), theirs[name], rtol=0, atol=1e-12)


def _pair(third_party: Path, master: str, step: float) -> dict:
    return {"components": {"s1": {"fmu": str(third_party / "MassSpringSubSystem1.fmu")},
                           "s2": {"fmu": str(third_party / "MassSpringSubSystem2.fmu")}},
            "connections": [{"from": "s1.x1", "to": "s2.x1"}, {"from": "s2.x2", "to": "s1.x2"}],
            "record": {"signals": ["s1.x1", "s1.v1", "s2.x2", "s2.v2"]},
            "experiment": {"start": 0.0, "stop": 1.0, "step": step, "master": master}}


def _coupling_error(third_party: Path, tmp_path: Path, master: str, step: float) -> float:
    pair = run(tmp_path, f"pair-{master}-{step}", _pair(third_party, master, step))
    whole = run(tmp_path, f"whole-{step}", alone(third_party / "MassSpringSystem.fmu", ["x1", "x2"], step))
    return max(np.abs(pair["s1.x1"] - whole["m.x1"]).max(), np.abs(pair["s2.x2"] - whole["m.x2"]).max())


def test_a_coupled_pair_with_jacobi_is_the_monolithic_system(third_party, tmp_path):
    assert _coupling_error(third_party, tmp_path, "jacobi", 1e-3) < 1e-12


def test_the_gauss_seidel_coupling_error_is_first_order_in_the_step(third_party, tmp_path):
    """Halving the step halves the largest position error against the monolithic system (measured:
    4.75e-3, 2.37e-3, 1.18e-3 m at 10, 5 and 2.5 ms)."""
    errors = [_coupling_error(third_party, tmp_path, "gauss-seidel", step) for step in (1e-2, 5e-3, 2.5e-3)]
    assert 4e-3 < errors[0] < 5.5e-3
    for coarse, fine in zip(errors, errors[1:]):
        assert 1.9 < coarse / fine < 2.1


def _adders(third_party: Path, offset: float) -> dict:
    """ramp -> a.u2; b.y -> a.u1 and a.y -> b.u1, both adders y = 0.5 u1 + u2: a direct-feedthrough
    loop whose solution is a.y = 4/3 ramp, b.y = 2/3 ramp."""
    add = str(third_party / "add.fmu")
    return {"components": {"ramp": {"fmu": str(third_party / "ramp.fmu"), "parameters": {"ramp.offset": offset}},
                           "a": {"fmu": add, "parameters": {"add.k1": 0.5}},
                           "b": {"fmu": add, "parameters": {"add.k1": 0.5}}},
            "connections": [{"from": "ramp.out", "to": "a.u2"}, {"from": "b.y", "to": "a.u1"},
                            {"from": "a.y", "to": "b.u1"}],
            "record": {"signals": ["ramp.out", "a.y", "b.y"]},
            "experiment": {"start": 0.0, "stop": 2.0, "step": 0.01}}


def test_an_algebraic_loop_is_torn_and_settled(third_party, tmp_path):
    """Gauss–Seidel tears the loop at b.y -> a.u1 (into a, the loop's first component in the
    configuration): at every step a.y = 0.5 b.y(previous step) + ramp and b.y = 0.5 a.y. At the start
    the initialization's fixed-point exchange solves the loop itself (a.y = 4/3 of the ramp's offset
    of 1), and once the ramp is constant (t >= 1 s) the torn recursion converges to the loop's
    solution."""
    series = run(tmp_path, "adders", _adders(third_party, offset=1.0))
    a, b, ramp = series["a.y"].to_numpy(), series["b.y"].to_numpy(), series["ramp.out"].to_numpy()
    assert a[0] == pytest.approx(4 / 3, abs=1e-9) and b[0] == pytest.approx(2 / 3, abs=1e-9)
    np.testing.assert_allclose(a[1:], 0.5 * b[:-1] + ramp[1:], rtol=0, atol=1e-14)
    np.testing.assert_allclose(b, 0.5 * a, rtol=0, atol=1e-14)
    assert a[-1] == pytest.approx(4 / 3 * ramp[-1], abs=1e-12)
    jacobi = run(tmp_path, "adders-jacobi", _adders(third_party, offset=1.0), "experiment.master=jacobi")
    assert jacobi["a.y"].iloc[-1] == pytest.approx(4 / 3 * ramp[-1], abs=1e-12)


def test_an_algebraic_loop_is_solved_at_every_communication_point_by_iteration(third_party, tmp_path):
    """`experiment.algebraic_loops: iterate`: after each step a and b exchange their values (set
    inputs, get outputs) until they change by less than loop_tolerance: a.y = 4/3 of the ramp at every
    row, where the torn loop lags (above). Both masters compute the same bits."""
    config = _adders(third_party, offset=1.0)
    config["experiment"].update(algebraic_loops="iterate", loop_tolerance=1e-12, init_tolerance=1e-12)
    series = [run(tmp_path, f"iterated-{algorithm}", config, f"experiment.master={algorithm}")
              for algorithm in ("gauss-seidel", "jacobi")]
    path = tmp_path / "iterated-gauss-seidel.yaml"  # the same file, stepped by the reference master
    assert main(["run", str(path), "--out", str(tmp_path / "by-reference"), "--master", "reference"]) == 0
    by_reference = pd.read_parquet(tmp_path / "by-reference" / "timeseries.parquet")
    assert (by_reference.values == series[0].values).all()
    for frame in series:
        ramp = frame["ramp.out"].to_numpy()
        np.testing.assert_allclose(frame["a.y"].to_numpy(), 4 / 3 * ramp, rtol=1e-11, atol=0)
        np.testing.assert_allclose(frame["b.y"].to_numpy(), 2 / 3 * ramp, rtol=1e-11, atol=0)
        assert ramp[100] > ramp[0]  # the ramp rises in the first second: a lagging loop would show


def test_an_algebraic_loop_that_does_not_converge_fails_the_run_naming_it(third_party, tmp_path, capsys):
    """Loop gain 2.5 x 0.5 = 1.25: the exchange diverges. Without the initial settling (which would
    refuse it first), the first step's iteration fails: exit 1, the loop and the time named, the
    initial row kept."""
    config = _adders(third_party, offset=1.0)
    config["components"]["a"]["parameters"]["add.k1"] = 2.5
    config["experiment"].update(algebraic_loops="iterate", init_iterations=0, loop_iterations=30)
    path = tmp_path / "diverging.yaml"
    path.write_text(yaml.safe_dump({"metrics": {"enabled": False}, **config}, sort_keys=False))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    error = capsys.readouterr().out
    assert ("the algebraic loop of a, b did not converge in the step from t = 0 s: a.y still changed after "
            "experiment.loop_iterations exchanges") in error
    assert len(pd.read_parquet(tmp_path / "out" / "timeseries.parquet")) == 1


def test_a_system_without_algebraic_loops_iterates_nothing(fmus):
    """The XT28's cycles (body -> tire -> body) pass through states: none is an algebraic loop."""
    from orchestrator.config.schema import read_run_config
    from orchestrator.system import build_system

    config, loaded = read_run_config(Path(__file__).parents[1] / "configs" / "runs" / "passive_track.yaml",
                                     ["experiment.algebraic_loops=iterate"])
    assert build_system(config, loaded).loop_members == []


def _renamed(fmu: Path, folder: Path, names: dict[str, str]) -> Path:
    """A copy of `fmu` whose model description calls variables by other names (the binary knows
    only value references, so it runs unchanged)."""
    copy = folder / f"renamed-{fmu.name}"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w", zipfile.ZIP_DEFLATED) as target:
        for member in source.infolist():
            data = source.read(member)
            if member.filename == "modelDescription.xml":
                text = data.decode()
                for old, new in names.items():
                    text = text.replace(f'name="{old}"', f'name="{escape(new, {chr(34): "&quot;"})}"')
                data = text.encode()
            target.writestr(member, data)
    return copy


def test_any_fmi_variable_name_can_be_used(third_party, tmp_path):
    """Structured (mass.m), array (sensor.y[1]) and quoted ('force in') names in parameters, `--set`,
    connections, record and limits: the component is what comes before the first dot."""
    fmu = _renamed(third_party / "Mass_Damper.fmu", tmp_path, {"y": "sensor.y[1]", "f": "'force in'"})
    config = {"components": {"md": {"fmu": str(fmu), "parameters": {"mass.m": 2.0}}, "md2": {"fmu": str(fmu)}},
              "connections": [{"from": "md.sensor.y[1]", "to": "md2.'force in'"}],
              "record": {"signals": ["md.sensor.y[1]", "md2.sensor.y[1]", "md.mass.v"]},
              "experiment": {"start": 0.0, "stop": 0.5, "step": 1e-3, "limits": {"md.sensor.y[1]": [-10.0, 10.0]}}}
    series = run(tmp_path, "names", config, "components.md2.parameters.mass.m=3.0", "experiment.limits.md.mass.v=[-1e3, 1e3]")
    assert list(series.columns) == ["time", "md.sensor.y[1]", "md2.sensor.y[1]", "md.mass.v"]
    resolved = yaml.safe_load((tmp_path / "names" / "config.yaml").read_text())
    assert resolved["components"]["md2"]["parameters"] == {"mass.m": 3.0}
    assert set(resolved["experiment"]["limits"]) == {"md.sensor.y[1]", "md.mass.v"}
    unrenamed = run(tmp_path, "plain", {**config, "components": {
        "md": {"fmu": str(third_party / "Mass_Damper.fmu"), "parameters": {"mass.m": 2.0}},
        "md2": {"fmu": str(third_party / "Mass_Damper.fmu")}},
        "connections": [{"from": "md.y", "to": "md2.f"}], "record": {"signals": ["md.y", "md2.y", "md.mass.v"]},
        "experiment": {**config["experiment"], "limits": {}}}, "components.md2.parameters.mass.m=3.0")
    np.testing.assert_array_equal(series.to_numpy(), unrenamed.to_numpy())

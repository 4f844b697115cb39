"""The linear body against the non-linear one beyond small amplitude (docs/linear-model.md, "Linear
against non-linear"), and `cosim validate-linear` (docs/optimization.md).

Reference throughout: the non-linear body `xt28_body`, in the same system, on the same terrain, with
the same metrics (orchestrator/metrics) and the optimizer's own slope test. The bounds are the
measured differences of docs/linear-model.md with a margin; they are properties of the linear model
(second-order terms it drops), so each is also asserted to be there, not only below a bound.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from orchestrator.cli import main
from orchestrator.metrics import weight
from orchestrator.optimize.evaluation import CosimEvaluator, design_parameters, evaluate_design
from orchestrator.optimize.spec import read_optimize_config
from orchestrator.paths import project_root

ROOT = project_root()
WHEELS = ("fl", "fr", "ml", "mr", "rl", "rr")
RECORD = "record.signals=[body.seat_a*, tire.tire_fz_*]"


def rms(signal: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(signal))))


def both_bodies(run: str, tmp_path) -> dict[str, tuple[pd.DataFrame, dict]]:  # noqa: ANN001
    """The time series and metrics of configs/runs/RUN.yaml and its linear twin configs/runs/linear/RUN.yaml."""
    found = {}
    for body, config in (("non-linear", ROOT / "configs" / "runs" / f"{run}.yaml"),
                         ("linear", ROOT / "configs" / "runs" / "linear" / f"{run}.yaml")):
        out = tmp_path / f"{run}-{body}"
        assert main(["run", str(config), "--set", RECORD, "--out", str(out)]) == 0
        found[body] = (pd.read_parquet(out / "timeseries.parquet"), json.loads((out / "metrics.json").read_text()))
    return found


# measured (docs/linear-model.md): RMS of the difference over RMS of the non-linear signal, the
# weighted seat accelerations x, y, z and the largest over the six dynamic tire forces; and the
# relative differences of a_v and of the sum of RMS dynamic tire forces
AGREEMENT = {"passive_iso_f": {"weighted": (0.048, 0.069, 0.029), "tire": 0.140, "a_v": 0.0012, "tires": 0.0013},
             "passive_track": {"weighted": (0.057, 0.084, 0.123), "tire": 0.073, "a_v": 0.022, "tires": 0.0024}}


@pytest.mark.parametrize("run", sorted(AGREEMENT))
def test_class_f_and_track_differences(fmus, tmp_path, run):
    """Class F (60 s) and the track (75 s): the signals differ by a few to 14 % RMS, the metrics
    computed from them by at most 2.2 %."""
    found = both_bodies(run, tmp_path)
    (reference, nonlinear_metrics), (linear, linear_metrics) = found["non-linear"], found["linear"]
    fs = 1.0 / float(np.median(np.diff(reference["time"])))
    measured = AGREEMENT[run]
    for axis, weighting, expected in zip("xyz", ("Wd", "Wd", "Wk"), measured["weighted"]):
        a = weight(reference[f"body.seat_a{axis}"].to_numpy(), fs, weighting)
        b = weight(linear[f"body.seat_a{axis}"].to_numpy(), fs, weighting)
        assert rms(a - b) / rms(a) == pytest.approx(expected, rel=0.15, abs=0.003), axis
    tire = []
    for wheel in WHEELS:
        a, b = (frame[f"tire.tire_fz_{wheel}"].to_numpy() for frame in (reference, linear))
        tire.append(rms(a - b) / rms(a - a[0]))
    assert max(tire) == pytest.approx(measured["tire"], rel=0.15)
    for name in ("a_v", "tires"):
        key = "tire_force_rms_sum" if name == "tires" else name
        difference = abs(linear_metrics[key] / nonlinear_metrics[key] - 1.0)
        assert difference < 1.5 * measured[name] + 1e-3, (name, difference)


def slope_test(config_file: str, k: float, c: float) -> dict[str, float]:
    """The optimizer's slope test (10 deg) of a passive design with spring k and damper c on every
    axle: roll (rad), left/right transfer (ΣN_left − ΣN_right)/ΣN and the axles' load shares."""
    config, _ = read_optimize_config(ROOT / "configs" / "optimize" / config_file)
    evaluator = CosimEvaluator(config)
    try:
        parameters = {**design_parameters(config, np.array([k] * 3 + [c] * 3)), **evaluator.slope_settings}
        result = evaluator.slope_simulator.run(parameters=parameters)
        assert result.ok, result.reason
        n = round(config.slope.average / config.slope.step)
        load = {w: result.signal(f"tire.normal_force_{w}")[-n:].mean() for w in WHEELS}
        total = sum(load.values())
        answer = {"roll": result.signal("body.roll")[-n:].mean(),
                  "transfer": sum(load[w] - load[w[0] + "r"] for w in WHEELS if w.endswith("l")) / total}
        answer.update({f"share_{axle}": (load[axle + "l"] + load[axle + "r"]) / total for axle in "fmr"})
        # the optimizer's own numbers are these
        record = evaluate_design(evaluator, np.array([k] * 3 + [c] * 3))
        assert record["slope"]["slope_load_transfer"] == pytest.approx(answer["transfer"], rel=1e-12)
        return answer
    finally:
        evaluator.close()


@pytest.mark.parametrize("k, c", [(200e3, 30e3), (350e3, 60e3)])
def test_slope_roll_agrees_but_the_linear_body_transfers_less_load(fmus, k, c):
    """Measured: roll within 1 % (13.5 and 12.0 deg), left/right transfer 0.024 lower on the linear
    body (0.253 against 0.276, 0.233 against 0.258), axle shares within 2e-5."""
    nonlinear = slope_test("passive_track.yaml", k, c)
    linear = slope_test("linear/passive_track.yaml", k, c)
    assert linear["roll"] == pytest.approx(nonlinear["roll"], rel=0.015)
    assert 0.018 < nonlinear["transfer"] - linear["transfer"] < 0.030
    for axle in "fmr":
        assert linear[f"share_{axle}"] == pytest.approx(nonlinear[f"share_{axle}"], abs=1e-4)


def test_soft_suspension_rolls_far_more_on_the_linear_body(fmus):
    """The softest passive design (50 kN/m, 2 kN s/m): 37.7 deg of roll on the linear body, 25.0 on the
    non-linear one; transfer 0.527 against 0.423."""
    nonlinear = slope_test("passive_track.yaml", 50e3, 2e3)
    linear = slope_test("linear/passive_track.yaml", 50e3, 2e3)
    assert linear["roll"] / nonlinear["roll"] == pytest.approx(1.51, abs=0.05)
    assert linear["transfer"] - nonlinear["transfer"] == pytest.approx(0.104, abs=0.015)


# ---- cosim validate-linear --------------------------------------------------------------------

# One variable, the spring rate of every axle, against two objectives it trades (a stiffer machine
# vibrates more and transfers less load on the slope): every design of the box is on the front.
TINY = ["--set", "variables=[{name: k_all, lower: 50000.0, upper: 350000.0, "
                 "drives: [susp.k_front, susp.k_middle, susp.k_rear]}]",
        "--set", "objectives=[a_v, slope_load_transfer]", "--set", "base_overrides=[experiment.stop=5.0]",
        "--set", "algorithm.pop_size=6", "--set", "algorithm.n_gen=2"]


@pytest.fixture(scope="module")
def linear_optimization(fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "optimization"
    assert main(["optimize", str(ROOT / "configs" / "optimize" / "linear" / "passive_iso_f.yaml"), *TINY,
                 "--workers", "1", "--out", str(out)]) == 0
    return out


def test_validate_linear_reports_the_designs_on_both_bodies(linear_optimization, capsys):
    assert main(["validate-linear", str(linear_optimization), "--designs", "3", "--workers", "1"]) == 0
    out = linear_optimization / "validate_linear"
    frame = pd.read_csv(out / "validation.csv")
    assert list(frame.columns) == [
        "design", "k_all", "a_v_linear", "a_v_nonlinear", "slope_load_transfer_linear",
        "slope_load_transfer_nonlinear", "constraint_slope_load_transfer_linear",
        "constraint_slope_load_transfer_nonlinear", "slope_roll_linear", "slope_roll_nonlinear",
        "status_nonlinear", "non_dominated_nonlinear", "reason_nonlinear"]
    assert frame["design"].tolist() == [1, 2, 3]
    pareto = pd.read_csv(linear_optimization / "pareto.csv").sort_values("a_v")
    # evenly spread: both ends of the front, and the linear values are the archive's
    assert frame["k_all"].iloc[0] == pytest.approx(pareto["k_all"].iloc[0], rel=1e-15)
    assert frame["k_all"].iloc[-1] == pytest.approx(pareto["k_all"].iloc[-1], rel=1e-15)
    row = pareto.set_index("k_all").loc[frame["k_all"].iloc[1]]
    assert frame["a_v_linear"].iloc[1] == pytest.approx(row["a_v"], rel=1e-15)
    # the non-linear objectives are a direct evaluation of the same design on the non-linear body
    config, _ = read_optimize_config(ROOT / "configs" / "optimize" / "passive_iso_f.yaml", TINY[1::2])
    evaluator = CosimEvaluator(config)
    try:
        for _, design in frame.iterrows():
            record = evaluate_design(evaluator, np.array([design["k_all"]]))
            assert design["status_nonlinear"] == record["status"] == "ok"
            assert [design["a_v_nonlinear"], design["slope_load_transfer_nonlinear"]] == pytest.approx(
                record["objectives"], rel=1e-12)
            assert design["slope_roll_nonlinear"] == pytest.approx(record["slope"]["slope_roll"], rel=1e-12)
    finally:
        evaluator.close()
    # a_v barely changes; the linear body transfers about 0.02 less load on the slope (as above)
    assert np.allclose(frame["a_v_nonlinear"], frame["a_v_linear"], rtol=0.01)
    assert ((frame["slope_load_transfer_nonlinear"] - frame["slope_load_transfer_linear"]).between(0.015, 0.03)).all()
    summary = json.loads((out / "validation.json").read_text())
    for name in ("a_v", "slope_load_transfer"):  # the ranks survive: both orderings follow the spring rate
        assert summary["spearman"][name]["rho"] == pytest.approx(1.0)
        assert summary["spearman"][name]["pairs"] == 3
    assert summary["non_dominated"] == [1, 2, 3] and frame["non_dominated_nonlinear"].all()
    assert summary["failed"] == [] and summary["infeasible"] == []
    assert (out / "validation.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "Spearman rank correlation" in printed and "non-dominated on the non-linear body: [1, 2, 3]" in printed
    # an existing result is replaced only with --force
    assert main(["validate-linear", str(linear_optimization), "--designs", "2", "--workers", "1"]) == 2
    assert "--force" in capsys.readouterr().err


def test_validate_linear_bad_input(linear_optimization, tmp_path, capsys):
    def refused(*args: str) -> str:
        out = tmp_path / "out"
        assert main(["validate-linear", *args, "--out", str(out)]) == 2
        assert not out.exists()
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in lines[0]
        return lines[0]

    assert "no such folder" in refused(str(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    assert "not a result folder of 'cosim optimize' (no config.yaml or evaluations.sqlite)" in refused(
        str(tmp_path / "empty"))
    front = len(pd.read_csv(linear_optimization / "pareto.csv"))
    assert f"its Pareto front holds {front} feasible design(s), fewer than the 50 asked for" in refused(
        str(linear_optimization), "--designs", "50")
    nonlinear = tmp_path / "nonlinear"
    assert main(["optimize", str(ROOT / "configs" / "optimize" / "passive_iso_f.yaml"), *TINY[:-4],
                 "--set", "algorithm.pop_size=2", "--set", "algorithm.n_gen=1", "--workers", "1",
                 "--out", str(nonlinear)]) == 0
    capsys.readouterr()
    message = refused(str(nonlinear), "--designs", "2")
    assert "has no component(s) of the linear body xt28_body_linear" in message
    assert "body (xt28_body)" in message

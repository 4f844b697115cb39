"""The real XT28 system (xt28_body + susp_passive + tire_point + road) run through configs/runs/*.yaml
with --set overrides, the run-config path and both masters."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.paths import configs_dir, fmu_src_dir
from orchestrator.config.vehicle import load_topology
from orchestrator.study.run import prepare

RUNS = configs_dir() / "runs"
WHEELS = load_topology().names  # the vehicle file's wheels, in the per-wheel variables' order


def run(config: Path | str, overrides: list[str] | None = None, master: str = "native"):  # noqa: ANN201
    prepared = prepare(config, overrides)
    with Simulator(prepared.system) as simulator:
        result = simulator.run(master=master)
    assert result.ok, result.reason
    return result


def drift(result, name: str) -> float:  # noqa: ANN001
    signal = result.signal(name)
    return float(np.abs(signal - signal[0]).max())


# ---- static equilibrium ---------------------------------------------------------------------------

def test_static_flat_holds_the_equilibrium_for_10_s(fmus):
    """configs/runs/static_flat.yaml (loaded machine, passive suspension, flat road, speed 0, 10 s).
    Reference: the body's own static equilibrium. Tolerance: CoM (x_cm, z_cm) drift < 1 mm, roll and
    pitch drift < 0.01 deg over 10 s. Measured: x_cm and z_cm drift 0.0 m, roll 5e-31 rad, pitch
    2.4e-16 rad (the settled start is an exact fixed point up to rounding)."""
    result = run(RUNS / "static_flat.yaml")
    assert result.time[-1] == pytest.approx(10.0)
    assert drift(result, "body.z_cm") < 1e-3
    assert drift(result, "body.x_cm") < 1e-3
    assert drift(result, "body.roll") < math.radians(0.01)
    assert drift(result, "body.pitch") < math.radians(0.01)


# ---- communication-step study ---------------------------------------------------------------------

STUDY_STOP = 20.0  # s of configs/runs/passive_iso_f.yaml (33 m of class F terrain after a 5 m fade-in)
STUDY_STEPS = (0.002, 0.001, 0.0005)  # s


def ride_metrics(result) -> dict[str, float]:  # noqa: ANN001
    """RMS of the seat accelerations and the sum over the wheels of the RMS dynamic tire load."""
    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x * x)))

    metrics = {axis: rms(result.signal(f"body.seat_{axis}")) for axis in ("ax", "ay", "az")}
    metrics["tire_load"] = sum(rms(result.signal(f"tire.tire_fz_{w}") - result.signal(f"body.tire_fz_static_{w}"))
                               for w in WHEELS)
    return metrics


def test_communication_step_study_converges(fmus):
    """configs/runs/passive_iso_f.yaml shortened to 20 s, h = 2, 1, 0.5 ms (gauss-seidel, hold).
    Reference: the next finer step. Tolerance: relative difference 1 ms vs 0.5 ms under 1 %, and the
    2-vs-1 ms difference larger than the 1-vs-0.5 ms one (monotone convergence).
    Measured (RMS over 0-20 s):

        h        seat_ax    seat_ay    seat_az    sum RMS(tire_fz - static)
        2 ms     0.281513   0.775697   1.07036    47148.2 N
        1 ms     0.280606   0.773204   1.06528    47085.1 N
        0.5 ms   0.280195   0.771952   1.06270    47055.2 N
        2 v 1    0.323 %    0.322 %    0.477 %    0.134 %
        1 v 0.5  0.147 %    0.162 %    0.243 %    0.064 %     (ratio about 2: first order in h)
    """
    metrics = {h: ride_metrics(run(RUNS / "passive_iso_f.yaml", [f"experiment.step={h}",
                                                                 f"experiment.stop={STUDY_STOP}"]))
               for h in STUDY_STEPS}
    coarse, middle, fine = (metrics[h] for h in STUDY_STEPS)
    for h in STUDY_STEPS:
        print(f"h = {1e3 * h:g} ms: " + ", ".join(f"{name} {value:.6g}" for name, value in metrics[h].items()))
    for name in fine:
        d_coarse = abs(coarse[name] / middle[name] - 1.0)
        d_fine = abs(middle[name] / fine[name] - 1.0)
        assert d_fine < 0.01, f"{name}: 1 ms vs 0.5 ms differ by {100 * d_fine:.3f} %"
        assert d_coarse > d_fine, (f"{name}: not monotone: 2 v 1 ms {100 * d_coarse:.3f} %, "
                                   f"1 v 0.5 ms {100 * d_fine:.3f} %")


# ---- native vs reference master -------------------------------------------------------------------

TRACK_SHIFT = 4.0  # m: the shipped track's first log (x = 5 m, left) moves to x = 1 m


@pytest.fixture(scope="module")
def shifted_track(tmp_path_factory) -> Path:
    """The shipped obstacle track moved TRACK_SHIFT towards the machine, so that at 1 m/s the front
    left wheel meets the first log after about 1 s of a 2 s run."""
    source = fmu_src_dir() / "road" / "resources" / "skogforsk_track_estimate.csv"
    lines = []
    for line in source.read_text().splitlines():
        fields = line.split(",")
        if line.startswith("#") or fields[0] == "position" or len(fields) != 5:
            lines.append(line)
        else:
            lines.append(",".join([f"{float(fields[0]) - TRACK_SHIFT:.3f}", *fields[1:]]))
    path = tmp_path_factory.mktemp("track") / "track_shifted.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def track_config(tmp_path: Path, extrapolation: int) -> Path:
    """configs/runs/passive_track.yaml, with experiment.extrapolation written by an including file:
    `--set experiment.extrapolation=1` is refused on the shipped run configs (see
    test_set_reaches_experiment_keys_the_config_did_not_write)."""
    if not extrapolation:
        return RUNS / "passive_track.yaml"
    path = tmp_path / "passive_track_extrapolated.yaml"
    path.write_text(yaml.safe_dump({"include": str(RUNS / "passive_track.yaml"),
                                    "experiment": {"extrapolation": extrapolation}}))
    return path


@pytest.mark.parametrize("algorithm, extrapolation",
                         [("gauss-seidel", 0), ("jacobi", 0), ("gauss-seidel", 1), ("jacobi", 1)])
def test_native_and_reference_masters_are_bit_identical_over_an_obstacle(fmus, tmp_path, shifted_track,
                                                                         algorithm, extrapolation):
    """configs/runs/passive_track.yaml, 2 s at 1 m/s, the track moved 4 m back so that the front left
    wheel rolls over the first 0.1 m log (x = 1.0-1.3 m) during the run. Reference: the Python master
    over fmpy. Tolerance: none, every recorded signal bit-identical (numpy array_equal)."""
    overrides = ["experiment.stop=2.0", f"experiment.master={algorithm}",
                 f"components.road.parameters.track_file={shifted_track}"]
    prepared = prepare(track_config(tmp_path, extrapolation), overrides)
    assert prepared.config.experiment.extrapolation == extrapolation
    with Simulator(prepared.system) as simulator:
        native = simulator.run()
        reference = simulator.run(master="reference")
    assert native.ok and reference.ok, (native.reason, reference.reason)
    assert native.values.shape == (2001, len(prepared.system.recorded))
    assert native.signal("road.road_z_fl").max() > 0.09, "the obstacle was not reached"
    assert np.array_equal(native.time, reference.time)
    assert np.array_equal(native.values, reference.values)


def test_the_master_options_change_the_result(fmus, tmp_path, shifted_track):
    """The bit-identity above is not vacuous: Jacobi and extrapolation do change the signals."""
    overrides = ["experiment.stop=2.0", f"components.road.parameters.track_file={shifted_track}"]
    gauss_seidel = run(track_config(tmp_path, 0), overrides)
    jacobi = run(track_config(tmp_path, 0), overrides + ["experiment.master=jacobi"])
    extrapolated = run(track_config(tmp_path, 1), overrides)
    assert not np.array_equal(gauss_seidel.values, jacobi.values)
    assert not np.array_equal(gauss_seidel.values, extrapolated.values)


# ---- unsuspended machine --------------------------------------------------------------------------

def test_arms_locked_keeps_the_arm_angles_exactly_constant(fmus):
    """configs/runs/unsuspended_iso_f.yaml (arms_locked) shortened to 8 s (the class F road is faded in
    over the first 5 m, so the machine is shaken for the last 5 s). Reference: the initial arm angle
    (arm_angle_init = the mean angle). Tolerance: none, every sample equal."""
    prepared = prepare(RUNS / "unsuspended_iso_f.yaml", ["experiment.stop=8.0"])
    body = prepared.system.components[prepared.system.index("body")]
    assert body.parameters["arms_locked"] is True
    with Simulator(prepared.system) as simulator:
        result = simulator.run()
    assert result.ok, result.reason
    mean_angle = float(body.variable("arm_angle_init").start)
    for w in WHEELS:
        angle = result.signal(f"body.arm_angle_{w}")
        assert np.all(angle == mean_angle), f"arm {w} moved by up to {np.abs(angle - mean_angle).max():.3g} rad"
    assert result.signal("body.seat_az").std() > 0.1, "the machine was not excited"


# ---- two defects found while writing these tests, fixed ----

def test_set_reaches_experiment_keys_the_config_did_not_write(fmus):
    prepared = prepare(RUNS / "passive_track.yaml", ["experiment.extrapolation=1"])
    assert prepared.config.experiment.extrapolation == 1


def test_simulator_is_reusable_after_a_refused_parameter(fmus):
    prepared = prepare(RUNS / "static_flat.yaml", ["experiment.stop=0.01"])
    with Simulator(prepared.system) as simulator:
        with pytest.raises(InputError):
            simulator.run(parameters={("body", "chassis_mass"): -1.0})
        assert simulator.run().ok

"""The enveloping tire (fmu_src/tire_envelope: the tandem cam model of Schmeitz 2004 with circular
cams, fed by the road's disc envelope fmu_src/road/envelope.c) against these references:
the point tire where the road is smooth, the analytic rolling circle in the rigid limit, the point
tire's artefact on a log, and the track configs' independence of the road grid and the step size.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.metrics.run_metrics import evaluate
from orchestrator.paths import configs_dir
from orchestrator.config.vehicle import load_topology
from orchestrator.study.run import prepare
from tests.tire_rig import R0, press, profile_csv

WHEELS = load_topology().names  # the vehicle file's wheels, in the per-wheel variables' order
RUNS = configs_dir() / "runs"
K = 1_597_437.0
LOAD = 47_428.5  # N, the nominal load (the machine's weight over six wheels)
HALF_CONTACT = math.sqrt(2.0) * math.sqrt(R0 * LOAD / K)  # a = r0 q1 sqrt(rho / r0), q1 = sqrt 2


def machine(folder: Path, tire: str, road: dict, name: str = "run.yaml", stop: float = 15.0,
            speed: float = 1.0) -> Path:
    """The passive XT28 with `tire` ('point' or 'envelope') on `road` (road FMU parameters)."""
    path = folder / f"{tire}_{name}"
    path.write_text(yaml.safe_dump({
        "include": [str(configs_dir() / "xt28.yaml"), str(configs_dir() / "tires" / f"{tire}.yaml")],
        "seed": 1,
        "components": {"body": {"parameters": {"speed": speed}}, "road": {"parameters": road}},
        "experiment": {"start": 0.0, "stop": stop, "step": 0.001},
        "record": {"signals": ["tire.tire_fz_*", "tire.tire_fx_*"]},
    }))
    return path


def simulate(path: Path, overrides: list[str] | None = None):  # noqa: ANN201
    prepared = prepare(path, overrides or [])
    with Simulator(prepared.system) as simulator:
        result = simulator.run()
    assert result.ok, result.reason
    return result, prepared


def tire_loads(result) -> tuple[np.ndarray, np.ndarray, float]:  # noqa: ANN001
    """Static loads (first sample), peaks, and the sum of RMS dynamic loads, N."""
    forces = np.array([result.signal(f"tire.tire_fz_{w}") for w in WHEELS])
    static = forces[:, 0]
    rms = float(np.sqrt(np.mean((forces - static[:, None]) ** 2, axis=1)).sum())
    return static, forces.max(axis=1), rms


# ---- where the road is smooth ------------------------------------------------------------------

def test_on_a_flat_road_it_is_the_point_tire(fmus, tmp_path):
    """On a flat road (at 1 m/s, 5 s) the cams sit on the road: every force equals tire_point's."""
    flat = {"mode": "csv", "profile_file": str(configs_dir() / "roads" / "flat.csv")}
    point, _ = simulate(machine(tmp_path, "point", flat, stop=5.0))
    envelope, _ = simulate(machine(tmp_path, "envelope", flat, stop=5.0))
    for w in WHEELS:
        for axis in "zx":
            a, b = point.signal(f"tire.tire_f{axis}_{w}"), envelope.signal(f"tire.tire_f{axis}_{w}")
            assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max()


def test_on_a_long_sine_it_is_the_point_tire_within_half_a_percent(fmus, tmp_path):
    """A sine of 25 mm amplitude and 10 m wavelength on both tracks (slopes up to 0.016) at 6 km/h:
    every vertical tire force within 0.5 % of the static load of the point tire's, at every instant.
    What remains is geometry: a disc on a slope stands about r0 s^2 / 2 higher than a point."""
    x = np.arange(-10.0, 60.0, 0.01)
    z = np.where(x > 2.0, 0.025 * (1 - np.cos(2 * np.pi * (x - 2.0) / 10.0)), 0.0)
    road = {"mode": "csv", "profile_file": str(profile_csv(tmp_path, x, z)), "x_start": -10.0, "length": 70.0}
    point, _ = simulate(machine(tmp_path, "point", road, stop=20.0, speed=1.6667))
    envelope, _ = simulate(machine(tmp_path, "envelope", road, stop=20.0, speed=1.6667))
    worst = 0.0
    for w in WHEELS:
        a, b = point.signal(f"tire.tire_fz_{w}"), envelope.signal(f"tire.tire_fz_{w}")
        worst = max(worst, float(np.abs(a - b).max() / a[0]))
        assert np.ptp(a) > 0.02 * a[0]  # the sine does load the tires
    print(f"long sine: largest difference {100 * worst:.3f} % of the static load")
    assert worst < 5e-3


# ---- the rigid limit and the effective road ------------------------------------------------------

def rolling_circle_over_a_step(x: np.ndarray, step: float, height: float) -> np.ndarray:
    before = np.maximum(step - x, 0.0)
    corner = height + np.sqrt(np.maximum(R0 ** 2 - before ** 2, 0.0))
    return np.where(x >= step, height + R0, np.maximum(R0, corner))


def test_in_the_rigid_limit_the_wheel_centre_rolls_the_analytic_circle(fmus, tmp_path):
    """Stiffness 1e11 N/m, at the nominal load, on the quasi-static rig: the wheel centre over a
    0.1 m step and over a 0.1 m half-round log (a semicircle of radius 0.1 m, the road sampled every
    2.5 mm) follows the path of a rigid circle of the unloaded radius within 1 mm: the height of
    the step corner plus sqrt(r0^2 - d^2), the log's centre plus sqrt((r0 + R)^2 - d^2)."""
    stiff = {"stiffness": 1e11}
    xs = np.linspace(4.0, 6.0, 801)
    step = profile_csv(tmp_path, np.array([0.0, 4.9975, 5.0, 20.0]), np.array([0.0, 0.0, 0.1, 0.1]))
    result = press(fmus, "tire_envelope", step, xs, LOAD, stiff)
    exact = rolling_circle_over_a_step(xs, 5.0, 0.1)
    error_step = np.abs(result.hub_z + LOAD / 1e11 - exact).max()
    xl = np.linspace(0.0, 20.0, 200001)
    log = np.sqrt(np.maximum(0.1 ** 2 - (xl - 5.0) ** 2, 0.0))
    result = press(fmus, "tire_envelope", profile_csv(tmp_path, xl, log), xs, LOAD, stiff)
    exact = np.maximum(R0, np.sqrt(np.maximum((R0 + 0.1) ** 2 - (xs - 5.0) ** 2, 0.0)))
    error_log = np.abs(result.hub_z + LOAD / 1e11 - exact).max()
    print(f"rigid limit: wheel centre within {1e3 * error_step:.3f} mm of the circle over the step, "
          f"{1e3 * error_log:.3f} mm over the log")
    assert error_step < 1e-3 and error_log < 1e-3


@pytest.mark.parametrize("height", [0.05, 0.10])
def test_the_effective_height_over_a_step_is_a_smooth_s_ahead_of_it(fmus, tmp_path, height):
    """At the nominal load, the tire's effective height over a step of 5 or 10 cm (the quasi-static
    rig, the hub sampled every mm): it rises continuously and monotonically (an S, the 'basic
    function' of the enveloping literature, Zegelaar 1998 and Schmeitz 2004), half-way about half a
    contact length a ahead of the step (within 0.5 a .. 1.3 a), starting earlier for the taller step
    (where the undeformed contour meets the corner), and is complete within a after the step. The
    point tire's is the step itself (ramped over one 2.5 mm road cell)."""
    xs = np.linspace(4.0, 6.0, 2001)
    profile = profile_csv(tmp_path, np.array([0.0, 4.9975, 5.0, 20.0]), np.array([0.0, 0.0, height, height]))
    w = press(fmus, "tire_envelope", profile, xs, LOAD).effective_height
    point = press(fmus, "tire_point", profile, xs, LOAD).effective_height
    ahead = {f: (5.0 - xs[np.argmax(w >= f * height)]) / HALF_CONTACT for f in (0.01, 0.5, 0.99)}
    print(f"{100 * height:.0f} cm step: 1 % of it {ahead[0.01]:.2f} a ahead, half {ahead[0.5]:.2f} a ahead, "
          f"99 % {-ahead[0.99]:.2f} a after (a = {1e3 * HALF_CONTACT:.0f} mm)")
    assert np.all(np.diff(w) >= -1e-12)
    assert np.abs(np.diff(w)).max() < 0.01 * height  # continuous: no jump at 1 mm spacing
    assert 0.5 < ahead[0.5] < 1.3
    assert ahead[0.01] > 1.0
    assert -1.0 < ahead[0.99] < 0.0
    rise = xs[np.argmax(point >= 0.99 * height)] - xs[np.argmax(point >= 0.01 * height)]
    assert rise <= 0.003  # the point tire takes the step at once


# ---- obstacles: a log, and the shipped track ---------------------------------------------------------

def test_over_a_log_the_forces_stay_physical_and_do_not_move_with_the_road_grid(fmus, tmp_path):
    """A full-width half-round log, 0.1 m high (a semicircle), at 1 m/s: the peak vertical force stays
    under 3x the static load, and the peak and the sum of RMS dynamic forces change by less than 2 %
    between road grids of 0.02 and 0.0025 m. The point tire, for contrast, shows the artefact the
    enveloping tire removes: peaks of more than 10x the static load that grow as the grid refines.
    And the force rises smoothly while the cams meet the log: no step of 1 ms changes any wheel's
    force by 1 % of its static load (a cam that is a point of the envelope, not the mean over its
    strip, gives a damper jump of about 20 kN where it first touches the log's flank)."""
    track = tmp_path / "log.csv"
    track.write_text("position,side,height,length,shape\n5.0,both,0.10,0.20,halfround\n")
    runs = {}
    for tire in ("envelope", "point"):
        for dx in (0.02, 0.0025):
            road = {"mode": "track", "track_file": str(track), "dx": dx}
            result, _ = simulate(machine(tmp_path, tire, road, name=f"{dx}.yaml"))
            runs[(tire, dx)] = tire_loads(result)
            if tire == "envelope":
                for w in WHEELS:
                    force = result.signal(f"tire.tire_fz_{w}")
                    assert np.abs(np.diff(force)).max() < 0.01 * force[0], (dx, w)
    for (tire, dx), (static, peak, rms) in runs.items():
        print(f"{tire}, dx {dx}: peak {peak.max() / 1e3:.1f} kN = {(peak / static).max():.2f} x static, "
              f"sum of RMS {rms / 1e3:.2f} kN")
    static, peak, rms = runs[("envelope", 0.0025)]
    _, coarse_peak, coarse_rms = runs[("envelope", 0.02)]
    assert (peak / static).max() < 3.0
    assert abs(coarse_peak.max() / peak.max() - 1) < 0.02
    assert abs(coarse_rms / rms - 1) < 0.02
    assert (runs[("point", 0.0025)][1] / runs[("point", 0.0025)][0]).max() > 10.0


TRACK_CONFIGS = sorted(p.name for p in RUNS.glob("*track*.yaml"))


def test_every_shipped_track_config_uses_the_enveloping_tire(fmus):
    assert len(TRACK_CONFIGS) >= 7
    for name in TRACK_CONFIGS:
        config, _ = prepare(RUNS / name).config, None
        assert Path(config.components["tire"].fmu).name == "tire_envelope.fmu", name


@pytest.mark.parametrize("name", [n for n in TRACK_CONFIGS if "python" not in n])
def test_every_track_config_is_independent_of_the_road_grid(fmus, name):
    """Each shipped track config (the Python controller equals the C one, tested elsewhere) over the
    whole estimated track, road grid 0.02 against 0.0025 m: the peak and the sum of RMS dynamic tire
    forces within 2 %; over its 0.1 m half-round log (at 5 m, left track) the front tire's peak stays
    under 3x the static load. The 0.1 m full-width timber (a trapezoid, 15.5 m) and the taller
    obstacles are reported."""
    loads, log, timber = {}, {}, {}
    for dx in (0.02, 0.0025):
        result, _ = simulate(RUNS / name, [f"components.road.parameters.dx={dx}",
                                           "record.signals=[tire.tire_fz_*, body.hub_x_fl]"])
        loads[dx] = tire_loads(result)
        x, fl = result.signal("body.hub_x_fl"), result.signal("tire.tire_fz_fl")
        log[dx] = fl[(x > 4.0) & (x < 9.0)].max() / loads[dx][0][0]
        timber[dx] = fl[(x > 14.5) & (x < 18.0)].max() / loads[dx][0][0]
    (static, peak, rms), (_, coarse_peak, coarse_rms) = loads[0.0025], loads[0.02]
    print(f"{name}: peak {peak.max() / 1e3:.1f} kN ({(peak / static).max():.2f} x static); front left over the "
          f"0.1 m log {log[0.0025]:.2f} x, the 0.1 m timber {timber[0.0025]:.2f} x; sum of RMS {rms / 1e3:.2f} kN; "
          f"dx 0.02: {100 * (coarse_peak.max() / peak.max() - 1):+.2f} % peak, "
          f"{100 * (coarse_rms / rms - 1):+.2f} % RMS")
    assert abs(coarse_peak.max() / peak.max() - 1) < 0.02
    assert abs(coarse_rms / rms - 1) < 0.02
    assert log[0.0025] < 3.0 and abs(log[0.02] / log[0.0025] - 1) < 0.02


def test_the_track_converges_with_the_step(fmus):
    """passive_track.yaml (enveloping tire, Gauss-Seidel) at 1 ms against 0.25 ms: a_v and the sum of
    RMS dynamic tire forces within 1 %."""
    values = {}
    for step in (1e-3, 2.5e-4):
        result, prepared = simulate(RUNS / "passive_track.yaml", [f"experiment.step={step}"])
        metrics = evaluate(result.frame(), prepared.config.metrics)
        values[step] = (metrics["a_v"], metrics["tire_force_rms_sum"])
    (av, rms), (av_fine, rms_fine) = values[1e-3], values[2.5e-4]
    print(f"a_v {av:.4f} vs {av_fine:.4f} m/s2, sum of RMS {rms:.0f} vs {rms_fine:.0f} N")
    assert abs(av / av_fine - 1) < 0.01 and abs(rms / rms_fine - 1) < 0.01


# ---- bad input -------------------------------------------------------------------------------------

def test_a_road_that_envelopes_with_another_radius_is_refused(fmus):
    """The road's envelope is the tire's cam: a road set to envelope with 0.5 m (the binding undone)
    is refused before the first step, naming both parameters (exit code 2)."""
    prepared = prepare(RUNS / "passive_track.yaml", ["bindings.road.envelope_radius=null",
                                                    "components.road.parameters.envelope_radius=0.5",
                                                    "experiment.stop=0.1"])
    with Simulator(prepared.system) as simulator:
        with pytest.raises(InputError, match=r"radius 0\.5 m \(road parameter envelope_radius\).*unloaded_radius is 0\.72486"):
            simulator.run()

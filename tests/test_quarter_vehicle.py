"""The coupled quarter vehicle (the quarter_body fixture + the real susp_passive, tire_point and road
FMUs, through tests/fixtures/configs/quarter_car.yaml, the run-config path and the native master)
against the analytic two-mass quarter car.

Reference: the linear 2-DOF quarter car with the same m_s, m_u, k, c (susp k_front, c_front) and
k_t, c_t (tire), read from the FMUs' parameters as the run uses them:

    [[-w^2 m_s + jw c + k,  -(jw c + k)                        ],   [Z_s]   [0                 ]
     [-(jw c + k),          -w^2 m_u + jw (c + c_t) + k + k_t  ]] . [Z_u] = [(jw c_t + k_t) Z_r]

quarter_body turns the arm angle into wheel travel and the actuator force into the vertical force
with the same relations the suspension uses, so the coupled system is exactly this linear one while
the tire stays on the ground (the tire only pushes; the amplitudes below keep its dynamic load under
half the static one, and the test checks the force never reaches 0).

Tolerance: |z_s / z_r| within 2 % of the analytic value at every frequency, 0.5-15 Hz (issue
requirement). The co-simulation error is first order in the communication step h (the body holds
the tire and actuator forces over a step). Measured relative errors (sim / analytic - 1, v = 6 m/s,
single sines of 5 mm, 4.2 mm at 12 Hz, 2.8 mm at 15 Hz):

    f [Hz]         0.5     1      2      3      5      8      10     12     15
    h = 1 ms     -0.00  +0.42  +0.27  +0.20  +0.36  +0.84  +1.25  +1.69  +2.37 %   (fails at 15 Hz)
    h = 0.5 ms   -0.00  +0.21  +0.13  +0.10  +0.18  +0.42  +0.62  +0.84  +1.18 %
    h = 0.2 ms   -0.00  +0.08  +0.05  +0.04  +0.07  +0.17  +0.25  +0.34  +0.47 %   (used here)

so this test runs at h = 0.2 ms (10 s per frequency, about 0.3 s of wall time each).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.config.vehicle import resolve_reference
from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.study.run import prepare
from tests.fixture_paths import FIXTURE_CONFIGS

CONFIG = FIXTURE_CONFIGS / "quarter_car.yaml"
STEP = 2e-4  # s, communication step (see the module docstring for 1 and 0.5 ms)
STOP = 10.0  # s per frequency: the slowest mode (body, 1.2 Hz, zeta 0.3) decays as exp(-2.2 t)
SPEED = 6.0  # m/s: lambda = v / f >= 0.4 m, i.e. >= 40 points of the road's 0.01 m grid
DX = 0.01  # m, road grid
AMPLITUDE = 0.005  # m, largest road amplitude
FREQUENCIES = [0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0, 12.0, 15.0]  # Hz
TOLERANCE = 0.02  # relative, on |z_s / z_r|
FIT_SECONDS = 4.0  # fit over the whole periods of the last 4 s (2 periods at 0.5 Hz)


def parameter(system, component: str, name: str) -> float:  # noqa: ANN001
    """The value a run gives `component.name`: the configured one, else the FMU's start value."""
    c = system.components[system.index(component)]
    if name in c.parameters:
        return float(c.parameters[name])
    return float(c.variable(name).start)


@pytest.fixture(scope="module")
def prepared(fmus):
    return prepare(CONFIG, [f"experiment.step={STEP}", f"experiment.stop={STOP}",
                            f"components.body.parameters.speed={SPEED}", f"components.road.parameters.dx={DX}"])


@pytest.fixture(scope="module")
def simulator(prepared):
    with Simulator(prepared.system) as simulator:
        yield simulator


@pytest.fixture(scope="module")
def quarter_car(prepared) -> dict[str, float]:
    system = prepared.system
    return {
        "m_s": parameter(system, "body", "sprung_mass"),
        "m_u": parameter(system, "body", "arm_mass") + parameter(system, "body", "wheel_mass"),
        "k": parameter(system, "susp", "k_front"),
        "c": parameter(system, "susp", "c_front"),
        "k_t": parameter(system, "tire", "stiffness"),
        "c_t": parameter(system, "tire", "damping"),
        "g": parameter(system, "body", "gravity"),
        "L": parameter(system, "body", "arm_length"),
        "alpha0": parameter(system, "body", "arm_mean_angle"),
    }


def analytic(q: dict[str, float], f: float) -> tuple[complex, complex]:
    """Z_s / Z_r and Z_u / Z_r of the linear 2-DOF quarter car at f [Hz]."""
    w = 2 * math.pi * f
    k, c = q["k"], q["c"]
    matrix = np.array([[-w * w * q["m_s"] + 1j * w * c + k, -(1j * w * c + k)],
                       [-(1j * w * c + k), -w * w * q["m_u"] + 1j * w * (c + q["c_t"]) + k + q["k_t"]]])
    zs, zu = np.linalg.solve(matrix, np.array([0.0, 1j * w * q["c_t"] + q["k_t"]]))
    return complex(zs), complex(zu)


def sine_amplitude(t: np.ndarray, y: np.ndarray, f: float) -> float:
    """Least-squares fit y ~ a sin(wt) + b cos(wt) + d; the amplitude hypot(a, b)."""
    w = 2 * math.pi * f
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    a, b, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
    return float(math.hypot(a, b))


def write_sine_road(path: Path, f: float, amplitude: float) -> Path:
    """x,z profile: flat before x = 0, then amplitude sin(2 pi x / lambda), lambda = SPEED / f."""
    x = np.arange(-1.0, SPEED * STOP + 2.0, DX)
    z = np.where(x > 0.0, amplitude * np.sin(2 * math.pi * f * x / SPEED), 0.0)
    np.savetxt(path, np.column_stack([x, z]), delimiter=",", header="x,z", comments="", fmt="%.12g")
    return path


def test_default_masses_are_the_xt28_per_wheel_shares(quarter_car):
    """Reference: configs/xt28.yaml. m_s = chassis.mass / 6 (an estimate of the per-wheel share),
    m_u = arm.mass + wheel.mass = 1169.71 kg."""
    assert quarter_car["m_s"] == pytest.approx(resolve_reference("vehicle:chassis.mass", "test") / 6, abs=0.01)
    assert quarter_car["m_u"] == pytest.approx(452.0 + 717.71, abs=1e-9)


def test_starts_and_stays_in_static_equilibrium_on_a_flat_road(simulator, quarter_car):
    """Reference: the static equilibrium (tire load (m_s + m_u) g, sprung mass at rest). Tolerance:
    rounding only (1e-9 m, 1e-6 N)."""
    result = simulator.run()  # the config's flat road
    assert result.ok, result.reason
    weight = (quarter_car["m_s"] + quarter_car["m_u"]) * quarter_car["g"]
    assert np.abs(result.signal("body.z_s")).max() < 1e-9
    assert np.abs(result.signal("body.z_u")).max() < 1e-9
    assert np.abs(result.signal("tire.tire_fz_fl") - weight).max() < 1e-6
    assert result.signal("body.arm_angle_fl")[-1] == pytest.approx(quarter_car["alpha0"], abs=1e-12)


@pytest.mark.parametrize("f", FREQUENCIES)
def test_sprung_mass_transmissibility_matches_the_analytic_quarter_car(simulator, quarter_car, tmp_path, f):
    """|z_s / z_r| of the co-simulation (sine fits over the last whole periods, road height taken at the
    contact, i.e. road.road_z_fl) within 2 % of the analytic 2-DOF value; see the module docstring."""
    zs, zu = analytic(quarter_car, f)
    w = 2 * math.pi * f
    dynamic_tire_load = abs((quarter_car["k_t"] + 1j * w * quarter_car["c_t"]) * (1.0 - zu))  # per m of road
    static_tire_load = (quarter_car["m_s"] + quarter_car["m_u"]) * quarter_car["g"]
    amplitude = min(AMPLITUDE, 0.5 * static_tire_load / dynamic_tire_load)
    assert SPEED / f / DX >= 30, "fewer than 30 grid points per wavelength"
    road = write_sine_road(tmp_path / f"sine_{f:g}Hz.csv", f, amplitude)

    result = simulator.run(parameters={("road", "profile_file"): str(road)})
    assert result.ok, result.reason

    periods = max(1, int(FIT_SECONDS * f + 1e-9))
    t = result.time
    fit = t >= t[-1] - periods / f - 1e-9
    z_s = sine_amplitude(t[fit], result.signal("body.z_s")[fit], f)
    z_r = sine_amplitude(t[fit], result.signal("road.road_z_fl")[fit], f)
    error = (z_s / z_r) / abs(zs) - 1.0
    assert result.signal("tire.tire_fz_fl").min() > 0.0, "the tire left the ground: not the linear case"
    # The susp -> body composition is linear: the arm angle maps back to the wheel travel exactly.
    travel = quarter_car["L"] * (np.sin(result.signal("body.arm_angle_fl")) - math.sin(quarter_car["alpha0"]))
    assert np.abs(travel - (result.signal("body.z_u") - result.signal("body.z_s"))).max() < 1e-12
    assert abs(error) < TOLERANCE, (f"{f} Hz: |z_s/z_r| = {z_s / z_r:.5f}, analytic {abs(zs):.5f}, "
                                    f"error {100 * error:+.3f} %")


def test_bad_masses_are_refused_naming_the_parameter(prepared):
    """A mass <= 0 is refused at fmi2SetReal by the declared min (the layer names the variable); a
    value the range lets through (infinity) is refused by quarter_body's model_setup, which names it.
    Each case uses its own Simulator: see test_coupled_xt28 / the report on reuse after a refusal."""
    with Simulator(prepared.system) as simulator:
        with pytest.raises(InputError, match="sprung_mass"):
            simulator.run(parameters={("body", "sprung_mass"): -1.0})
    with Simulator(prepared.system) as simulator:
        with pytest.raises(InputError, match=r"wheel_mass = inf must be finite and > 0"):
            simulator.run(parameters={("body", "wheel_mass"): math.inf})

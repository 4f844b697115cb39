"""Tire forces in the ground plane (tire_contact.h, shared by tire_point and tire_envelope): each tire
alone through fmpy against the closed-form solutions of its law, then the coupled XT28.

References: the single-contact-point transient tire model (Pacejka, Tire and Vehicle Dynamics,
ch. 7: a lateral deflection that relaxes over the relaxation length sigma = C / c_y) in the
first-order form of Rill ("First order tire dynamics", ECCM 2006, TMeasy), which stays valid at
standstill; Coulomb's friction limit; statics of a machine on a side slope.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.master import Simulator
from orchestrator.paths import configs_dir
from orchestrator.config.vehicle import load_topology
from orchestrator.study.run import prepare
from tests.fmu_io import simulate

K, C_N, R0 = 1_597_437.0, 159_743.7, 0.72486     # thesis Appendix B and §4.1.4
C_Y, D_Y, C_ALPHA, MU, F_R = 400_000.0, 6_000.0, 4.0, 0.6, 0.05  # configs/xt28.yaml estimates
DEFLECTION = 0.03                                  # m: a static load of k x 3 cm
LOAD = K * DEFLECTION
TIRES = ["tire_point", "tire_envelope"]
WHEELS = load_topology().names  # the vehicle file's wheels, in the per-wheel variables' order
STATIC_FLAT = configs_dir() / "runs" / "static_flat.yaml"


def lateral_response(t: np.ndarray, speed: float, slip: float) -> np.ndarray:
    """F_y(t) of the law's exact solution from y = 0: y' = -(a y + b), F_y = c_y y + d_y y'."""
    cornering = C_ALPHA * LOAD
    a = speed * C_Y / (speed * D_Y + cornering)
    b = cornering * slip / (speed * D_Y + cornering)
    y = -b / a * (1.0 - np.exp(-a * t))
    return C_Y * y - D_Y * (a * y + b)


@pytest.mark.parametrize("tire", TIRES)
def test_cornering_force_builds_over_the_relaxation_length(fmus, tire):
    """Rolling at 1 m/s with a slip angle of 0.02 rad (from t = 0): F_y rises as the closed-form
    first-order solution (to 1e-9 of the load: the FMU integrates it exactly over each step), to the
    steady cornering force -C alpha = -4 F_n alpha; the deflection reaches 63 % of its steady value
    after sigma + V d_y / c_y = 0.49 m, sigma = C / c_y the relaxation length."""
    speed, angle = 1.0, 0.02
    result = simulate(fmus[tire], 6.0, inputs={"hub_z_fl": R0 - DEFLECTION, "hub_vx_fl": speed,
                                               "hub_vy_fl": speed * math.tan(angle)},
                      outputs=["lateral_force_fl", "normal_force_fl", "tire_fy_fl", "lateral_deflection_fl"])
    t = result["time"]
    assert result["normal_force_fl"][-1] == pytest.approx(LOAD, rel=1e-12)
    expected = lateral_response(t, speed, speed * math.tan(angle))
    assert np.abs(result["lateral_force_fl"][1:] - expected[1:]).max() < 1e-9 * LOAD
    assert result["lateral_force_fl"][-1] == pytest.approx(-C_ALPHA * LOAD * math.tan(angle), rel=2e-3)
    sigma = C_ALPHA * LOAD / C_Y
    deflection = result["lateral_deflection_fl"]
    reached = t[np.argmax(deflection <= (1 - math.exp(-1)) * deflection[-1])]
    assert speed * reached == pytest.approx(sigma + speed * D_Y / C_Y, abs=2e-3)  # (V d_y + C) / c_y
    assert result["tire_fy_fl"][-1] == pytest.approx(result["lateral_force_fl"][-1], rel=1e-12)


@pytest.mark.parametrize("tire", TIRES)
def test_at_standstill_the_contact_sticks_and_is_a_spring_damper(fmus, tire):
    """Standing, the hub pushed sideways at 1 cm/s: the contact point sticks, y = -v t, so
    F_y = -c_y v t - d_y v (the law at V = 0)."""
    v = 0.01
    result = simulate(fmus[tire], 0.5, inputs={"hub_z_fl": R0 - DEFLECTION, "hub_vy_fl": v},
                      outputs=["lateral_force_fl", "lateral_deflection_fl"])
    t = result["time"][1:]
    assert np.allclose(result["lateral_deflection_fl"][1:], -v * t, rtol=1e-9, atol=1e-15)
    assert np.allclose(result["lateral_force_fl"][1:], -C_Y * v * t - D_Y * v, rtol=1e-9)


@pytest.mark.parametrize("tire", TIRES)
def test_the_friction_limit_holds(fmus, tire):
    """A large slip (0.5 rad at 1 m/s): the lateral force saturates at mu F_n and never exceeds it;
    airborne, it is 0."""
    result = simulate(fmus[tire], 3.0, inputs={"hub_z_fl": R0 - DEFLECTION, "hub_vx_fl": 1.0, "hub_vy_fl": 0.55},
                      outputs=["lateral_force_fl", "normal_force_fl"])
    assert np.all(np.abs(result["lateral_force_fl"]) <= MU * result["normal_force_fl"] * (1 + 1e-12))
    assert result["lateral_force_fl"][-1] == pytest.approx(-MU * LOAD, rel=1e-12)
    airborne = simulate(fmus[tire], 0.1, inputs={"hub_z_fl": R0 + 0.01, "hub_vy_fl": 0.5},
                        outputs=["lateral_force_fl", "tire_fx_fl", "tire_fy_fl", "tire_fz_fl"])
    for name in ("lateral_force_fl", "tire_fx_fl", "tire_fy_fl", "tire_fz_fl"):
        assert np.all(airborne[name] == 0.0)


@pytest.mark.parametrize("tire", TIRES)
def test_rolling_resistance_and_the_moment_about_the_hub(fmus, tire):
    """Rolling at 1 m/s: F_x = -f_r F_n (tanh(1 / 0.05) = 1 in double precision); the ground's forces
    act at the contact point r0 - d below the hub, so M_x = (r0 - d) F_y and M_y = -(r0 - d) F_x."""
    result = simulate(fmus[tire], 0.5, inputs={"hub_z_fl": R0 - DEFLECTION, "hub_vx_fl": 1.0, "hub_vy_fl": 0.01},
                      outputs=["tire_fx_fl", "tire_fy_fl", "tire_mx_fl", "tire_my_fl", "tire_mz_fl",
                               "longitudinal_force_fl"])
    reach = R0 - DEFLECTION
    assert result["tire_fx_fl"][-1] == pytest.approx(-F_R * LOAD, rel=1e-12)
    assert result["longitudinal_force_fl"][-1] == pytest.approx(-F_R * LOAD, rel=1e-12)
    assert result["tire_mx_fl"][-1] == pytest.approx(reach * result["tire_fy_fl"][-1], rel=1e-12)
    assert result["tire_my_fl"][-1] == pytest.approx(-reach * result["tire_fx_fl"][-1], rel=1e-12)
    assert result["tire_mz_fl"][-1] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("tire", TIRES)
def test_the_contact_point_moves_with_the_wheel_carriers_roll(fmus, tire):
    """The hub at rest, the wheel carrier rolling at 0.1 rad/s about the heading axis: the contact
    point r0 - d below the hub slips sideways at 0.1 (r0 - d) and the contact sticks against it."""
    rate = 0.1
    result = simulate(fmus[tire], 0.2, inputs={"hub_z_fl": R0 - DEFLECTION, "wheel_roll_rate_fl": rate},
                      outputs=["lateral_deflection_fl"])
    t = result["time"][1:]
    assert np.allclose(result["lateral_deflection_fl"][1:], -rate * (R0 - DEFLECTION) * t, rtol=1e-9)


@pytest.mark.parametrize("tire", TIRES)
def test_on_a_cross_slope_the_normal_force_leans_with_the_ground(fmus, tire):
    """On a plane with cross slope s (dz/dy), the ground pushes along its normal (0, -s, 1)/N, and the
    compression is measured along it; with the contact point held (no lateral deflection) that is
    the whole force."""
    s = -math.tan(math.radians(10.0))
    n = np.array([0.0, -s, 1.0]) / math.sqrt(1 + s * s)
    result = simulate(fmus[tire], 0.01, inputs={"hub_z_fl": R0 - DEFLECTION, "road_dzdy_fl": s},
                      outputs=["tire_fx_fl", "tire_fy_fl", "tire_fz_fl", "normal_force_fl", "deflection_fl"])
    normal = result["normal_force_fl"][-1]
    assert result["deflection_fl"][-1] == pytest.approx(DEFLECTION * n[2], rel=1e-12)
    assert normal == pytest.approx(K * DEFLECTION * n[2], rel=1e-12)
    force = [result[f"tire_f{a}_fl"][-1] for a in "xyz"]
    assert np.allclose(force, normal * n, rtol=1e-12, atol=1e-9)


# ---- the coupled XT28 ------------------------------------------------------------------------------

def run(overrides: list[str], signals: str = "[body.*, tire.*]"):  # noqa: ANN201
    prepared = prepare(STATIC_FLAT, [*overrides, f"record.signals={signals}", "metrics.enabled=false"])
    with Simulator(prepared.system) as simulator:
        result = simulator.run()
    assert result.ok, result.reason
    return result


def test_in_straight_running_on_a_flat_road_the_lateral_forces_are_zero(fmus):
    """At 1 m/s on the flat for 10 s: every lateral force, the sway and the yaw stay exactly 0."""
    result = run(["components.body.parameters.speed=1.0"])
    for w in WHEELS:
        assert np.all(result.signal(f"tire.lateral_force_{w}") == 0.0)
        assert np.all(result.signal(f"tire.tire_fy_{w}") == 0.0)
    assert np.all(result.signal("body.y_cm") == 0.0) and np.all(result.signal("body.yaw") == 0.0)
    assert result.signal("body.x_cm")[-1] - result.signal("body.x_cm")[0] == pytest.approx(10.0, abs=1e-6)


@pytest.mark.parametrize("speed", [0.0, 1.0])
def test_a_roll_kick_leaves_no_lateral_drift(fmus, speed):
    """A roll-rate kick of 0.1 rad/s on the flat: the machine rolls about a centre near the ground and
    comes back; standing or at 1 m/s, the centre of mass ends within 5 mm of where it was (the
    acceptance bound; without lateral tire forces it drifted 0.16 m)."""
    result = run([f"components.body.parameters.speed={speed}", "components.body.parameters.init_roll_rate=0.1"])
    y = result.signal("body.y_cm")
    print(f"speed {speed}: sway within [{1e3 * y.min():.2f}, {1e3 * y.max():.2f}] mm, "
          f"end {1e3 * y[-1]:.3f} mm; roll at the end {result.signal('body.roll')[-1]:.2e} rad")
    assert abs(y[-1]) < 5e-3
    assert abs(result.signal("body.roll")[-1]) < 1e-4


def _side_slope(friction: float, angle_deg: float = 10.0):  # noqa: ANN202
    lift = 2.35 * math.tan(math.radians(angle_deg))
    return run(["experiment.stop=20.0", f"components.road.parameters.tilt_height={lift!r}",
                "components.road.parameters.tilt_time=2.0", f"components.tire.parameters.friction={friction}",
                "experiment.limits={}"])


def test_standing_across_a_side_slope_below_the_friction_angle_the_machine_does_not_slide(fmus):
    """The ground tilted to 10 deg over 2 s (mu = 0.6: the friction angle is 31 deg): the machine comes
    to rest and stays (its centre of mass moves less than 1 mm over the last 5 s), no tire at the
    friction limit; the lateral forces together hold the weight's downhill part (W sin 10 deg) and
    the wheel loads its normal part."""
    result = _side_slope(0.6)
    t, y = result.time, result.signal("body.y_cm")
    last = t >= 15.0
    assert np.ptp(y[last]) < 1e-3
    assert abs(result.signal("body.hub_vy_fl")[-1]) < 1e-4
    lateral = np.array([result.signal(f"tire.lateral_force_{w}")[-1] for w in WHEELS])
    normal = np.array([result.signal(f"tire.normal_force_{w}")[-1] for w in WHEELS])
    assert np.all(np.abs(lateral) < 0.9 * 0.6 * normal)
    weight = sum(result.signal(f"tire.tire_fz_{w}")[0] for w in WHEELS)
    angle = math.radians(10.0)
    assert abs(lateral.sum()) == pytest.approx(weight * math.sin(angle), rel=2e-3)
    assert normal.sum() == pytest.approx(weight * math.cos(angle), rel=2e-3)


def test_above_the_friction_angle_it_slides_at_the_friction_limit(fmus):
    """The same 10 deg slope with mu = 0.15 (friction angle 8.5 deg): the machine slides downhill
    (metres in 20 s), every tire at |F_y| = mu F_n."""
    result = _side_slope(0.15)
    assert result.signal("body.y_cm")[-1] - result.signal("body.y_cm")[0] > 1.0
    for w in WHEELS:
        lateral, normal = result.signal(f"tire.lateral_force_{w}")[-1], result.signal(f"tire.normal_force_{w}")[-1]
        assert abs(lateral) == pytest.approx(0.15 * normal, rel=1e-9)

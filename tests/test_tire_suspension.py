"""The point tire and the passive suspension, each alone, through fmpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.fmu_io import simulate

K_TIRE = 1_597_437.0  # N/m, thesis Appendix B
C_TIRE = 0.1 * K_TIRE  # N s/m, thesis §4.1.4
R0 = 0.72486  # m, thesis Appendix B


@pytest.mark.parametrize(
    "hub_z, hub_vz, expected",
    [
        (R0 - 0.03, 0.0, K_TIRE * 0.03),                  # static compression: k d
        (R0 - 0.03, -0.1, K_TIRE * 0.03 + C_TIRE * 0.1),  # compressing: + c d'
        (R0 - 0.01, 0.5, 0.0),                            # k d + c d' < 0: would pull, so 0
        (R0 + 0.05, -1.0, 0.0),                           # airborne
    ],
)
def test_point_tire_force_is_unilateral_spring_damper(fmus, hub_z, hub_vz, expected):
    result = simulate(fmus["tire_point"], 0.01, inputs={"hub_z_ml": hub_z, "hub_vz_ml": hub_vz},
                      outputs=["tire_fz_ml", "contact_ml", "deflection_ml"])
    assert result["tire_fz_ml"][-1] == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert result["deflection_ml"][-1] == pytest.approx(R0 - hub_z, abs=1e-12)
    assert bool(result["contact_ml"][-1]) == (expected > 0)


def test_point_tire_road_rate_from_slope_and_speed(fmus):
    # Hub level, road rising under a moving wheel: compression rate = slope * vx.
    inputs = {"hub_z_fl": R0 - 0.02, "hub_vx_fl": 2.0, "road_dzdx_fl": 0.05}
    result = simulate(fmus["tire_point"], 0.01, inputs=inputs, outputs=["tire_fz_fl"])
    assert result["tire_fz_fl"][-1] == pytest.approx(K_TIRE * 0.02 + C_TIRE * 0.1, rel=1e-12)


def test_point_tire_never_pulls_over_a_bouncing_hub(fmus):
    t = np.linspace(0, 1, 1001)
    dtype = [("time", float), ("hub_z_rr", float), ("hub_vz_rr", float)]
    signal = np.zeros(len(t), dtype=dtype)
    signal["time"] = t
    signal["hub_z_rr"] = R0 - 0.01 + 0.05 * np.sin(2 * np.pi * 5 * t)
    signal["hub_vz_rr"] = 0.05 * 2 * np.pi * 5 * np.cos(2 * np.pi * 5 * t)
    import fmpy

    result = fmpy.simulate_fmu(str(fmus["tire_point"]), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                               input=signal, output=["tire_fz_rr", "contact_rr"])
    assert result["tire_fz_rr"].min() >= 0.0
    assert not result["contact_rr"].all() and result["contact_rr"].any()


# ---- passive suspension ---------------------------------------------------------------------

L, A, B, GAMMA0 = 1.008, 1.2098, 0.4794, math.radians(53.12)  # docs/data-sources.md
ALPHA0 = math.radians(-6.13)  # thesis Table 2


def actuator_length(alpha: float) -> float:
    return math.sqrt(A * A + B * B - 2 * A * B * math.cos(GAMMA0 - alpha))


def actuator_force_for_vertical(alpha: float, fz: float, h: float = 1e-6) -> float:
    """Virtual work, by central differences (independent of the C formula): F dl = -Fz dz."""
    dl = (actuator_length(alpha + h) - actuator_length(alpha - h)) / (2 * h)
    dz = (L * math.sin(alpha + h) - L * math.sin(alpha - h)) / (2 * h)
    return -fz * dz / dl


def test_passive_suspension_holds_the_static_force_at_the_mean_angle(fmus):
    inputs = {f"arm_angle_{w}": ALPHA0 for w in ("fl", "fr", "ml", "mr", "rl", "rr")}
    inputs["act_force_static_fl"] = 150_000.0
    result = simulate(fmus["susp_passive"], 0.01, inputs=inputs, outputs=["act_force_fl", "act_force_fr"])
    assert result["act_force_fl"][-1] == pytest.approx(150_000.0, rel=1e-12)
    assert result["act_force_fr"][-1] == pytest.approx(0.0, abs=1e-9)


def test_passive_suspension_spring_and_damper_through_the_motion_ratio(fmus):
    alpha, rate = ALPHA0 + 0.05, 0.2
    k, c = 250_000.0, 20_000.0
    travel = L * (math.sin(alpha) - math.sin(ALPHA0))
    travel_rate = L * math.cos(alpha) * rate
    expected = actuator_force_for_vertical(alpha, k * travel + c * travel_rate)
    result = simulate(fmus["susp_passive"], 0.01, parameters={"k_rear": k, "c_rear": c},
                      inputs={"arm_angle_rl": alpha, "arm_rate_rl": rate}, outputs=["act_force_rl", "stroke_z_rl"])
    assert result["stroke_z_rl"][-1] == pytest.approx(travel, rel=1e-12)
    assert result["act_force_rl"][-1] == pytest.approx(expected, rel=1e-7)
    # Motion ratio at equilibrium (docs/data-sources.md): the actuator carries about 2.11x the wheel force.
    assert actuator_force_for_vertical(ALPHA0, 1.0) == pytest.approx(2.11, abs=0.01)

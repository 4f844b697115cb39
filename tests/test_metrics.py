"""ISO 2631-1 metrics (orchestrator.metrics) against tabulated, closed-form and hand-computed values.

References:
* TABLE: the exact-centre columns Wk(f_exact), Wd(f_exact), Wk phase (ISO 8041-1:2017
  Annex B Tables B.3/B.8 to 4 s.f.), n = -10 … 26, f = 10^(n/10) Hz.
* FORMULA: ISO 2631-1 Annex A with the AMD 1:2010 gain term, transcribed again
  below in `annex_a` independently of orchestrator.metrics.weighting.
* ISO 8041-1 Table 1: at 100 rad/s (15.915 Hz) Wd = 0.1261, Wk = 0.7718.
* Closed forms for sines; hand-computed exposure and Directive 2002/44/EC cases (ISO 2631-1 and Directive 2002/44/EC).

The digital filter is measured as applied: a sine through `weight`, the transient skipped, then a
least-squares fit of sin and cos gives its gain and phase. Measured max deviations from TABLE over
0.5-80 Hz (n = -3 … 19): fs = 1 kHz: Wk 0.14 %, 0.13°; Wd 0.13 %, 0.13° (Wd phase against the analog
filter); fs = 2 kHz: Wk 0.04 %, 0.07°; Wd 0.03 %, 0.08° — against the required 1 % and 2°. The analog
response is within 0.034 % and 0.005° of TABLE over all 37 bands.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.metrics import (
    MetricError,
    a8,
    crest_factor,
    directive_2002_44,
    mtvv,
    rms,
    running_rms,
    seat_metrics,
    settling_time,
    tire_load_rms,
    tire_load_rms_sum,
    total_value,
    vdv,
    vdv_8h,
    weight,
    weighting_response,
)
from orchestrator.metrics.weighting import upsampling_factor

# n, Wk(f_exact), Wd(f_exact), Wk phase(f_exact) [deg] — ISO 8041-1:2017 Annex B
TABLE = [
    (-10, 0.03121, 0.06242, 159.77), (-9, 0.04931, 0.09867, 154.25), (-8, 0.07756, 0.1553, 147.07),
    (-7, 0.1207, 0.242, 137.67), (-6, 0.1832, 0.3682, 125.39), (-5, 0.2644, 0.533, 109.95),
    (-4, 0.3504, 0.7097, 92.20), (-3, 0.4188, 0.854, 74.54), (-2, 0.4588, 0.9443, 59.44),
    (-1, 0.4767, 0.9914, 47.96), (0, 0.4825, 1.011, 40.06), (1, 0.4846, 1.007, 35.55),
    (2, 0.4935, 0.9707, 34.48), (3, 0.5308, 0.8913, 36.45), (4, 0.6335, 0.7733, 37.98),
    (5, 0.8071, 0.6398, 32.73), (6, 0.9648, 0.5143, 20.35), (7, 1.039, 0.4081, 6.31),
    (8, 1.054, 0.3226, -6.84), (9, 1.037, 0.255, -19.73), (10, 0.9884, 0.2017, -33.30),
    (11, 0.8989, 0.1597, -47.62), (12, 0.7743, 0.1266, -61.84), (13, 0.6373, 0.1004, -75.03),
    (14, 0.5103, 0.07958, -87.02), (15, 0.4031, 0.06299, -98.35), (16, 0.316, 0.04965, -109.90),
    (17, 0.2451, 0.03872, -122.66), (18, 0.1857, 0.02946, -137.59), (19, 0.1339, 0.0213, -155.20),
    (20, 0.08873, 0.01414, -174.79), (21, 0.05311, 0.008478, 165.94), (22, 0.02922, 0.004668, 149.26),
    (23, 0.01528, 0.002442, 136.02), (24, 0.007795, 0.001246, 125.84), (25, 0.003935, 0.0006293, 118.05),
    (26, 0.001978, 0.0003164, 112.06),
]
BAND = [row for row in TABLE if -3 <= row[0] <= 19]  # 0.5 … 80 Hz


def wrap(degrees: float) -> float:
    return (degrees + 180.0) % 360.0 - 180.0


def sine_response(f: float, fs: float, weighting: str, skip: float = 8.0, span: float = 8.0) -> tuple[float, float]:
    """Gain and phase [deg] of `weight` for a sine at f Hz: fit after `skip` s (3 settling times)."""
    t = np.arange(int(round((skip + span) * fs))) / fs
    y = weight(np.sin(2 * np.pi * f * t), fs, weighting)
    start = int(round(skip * fs))
    basis = np.column_stack([np.sin(2 * np.pi * f * t[start:]), np.cos(2 * np.pi * f * t[start:])])
    c_sin, c_cos = np.linalg.lstsq(basis, y[start:], rcond=None)[0]
    return math.hypot(c_sin, c_cos), math.degrees(math.atan2(c_cos, c_sin))


def annex_a(f: float, f1, f2, f3, f4, q4, f5, q5, f6, q6, k=1.0) -> complex:
    """ISO 2631-1 Annex A, written out term by term (None = term absent)."""
    s = 2j * math.pi * f
    w = lambda fi: 2 * math.pi * fi  # noqa: E731
    h = 1 / (1 + math.sqrt(2) * w(f1) / s + (w(f1) / s) ** 2)
    h *= 1 / (1 + math.sqrt(2) * s / w(f2) + (s / w(f2)) ** 2)
    if f4 is not None:
        zero = 0 if math.isinf(f3) else s / w(f3)
        h *= k * (1 + zero) / (1 + s / (q4 * w(f4)) + (s / w(f4)) ** 2)
    if f5 is not None:
        step = (1 + s / (q5 * w(f5)) + (s / w(f5)) ** 2) / (1 + s / (q6 * w(f6)) + (s / w(f6)) ** 2)
        h *= step * (w(f5) / w(f6)) ** 2
    return h


OTHERS = {  # ISO 2631-1 Annex A rows
    "Wc": (0.4, 100, 8.0, 8.0, 0.63, None, None, None, None),
    "We": (0.4, 100, 1.0, 1.0, 0.63, None, None, None, None),
    "Wj": (0.4, 100, None, None, None, 3.75, 0.91, 5.32, 0.91),
    "Wf": (0.08, 0.63, math.inf, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),
}


# --- analog response ----------------------------------------------------------------------------------


def test_analog_response_matches_table_within_0p2_percent_and_0p05_degrees():
    """TABLE, all 37 bands 0.1-400 Hz; the table has 4 significant figures (≤ 0.05 % rounding, 0.0213 has 3)."""
    f = np.array([10 ** (n / 10) for n, *_ in TABLE])
    wk, wk_phase = weighting_response(f, "Wk")
    wd, _ = weighting_response(f, "Wd")
    table = np.array([row[1:] for row in TABLE])
    assert np.max(np.abs(wk / table[:, 0] - 1)) < 0.002
    assert np.max(np.abs(wd / table[:, 1] - 1)) < 0.002
    assert max(abs(wrap(a - b)) for a, b in zip(wk_phase, table[:, 2])) < 0.05


def test_reference_frequency_values():
    """ISO 8041-1 Table 1 at 100 rad/s: Wd = 0.1261, Wk = 0.7718, within 0.05 %."""
    f_ref = 100 / (2 * math.pi)
    assert weighting_response(f_ref, "Wd")[0][0] == pytest.approx(0.1261, rel=5e-4)
    assert weighting_response(f_ref, "Wk")[0][0] == pytest.approx(0.7718, rel=5e-4)


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_other_weightings_follow_annex_a(name):
    """Wc, We, Wj, Wf: `weighting_response` equals FORMULA to 1e-12 on a 0.01-400 Hz grid."""
    f = np.logspace(-2, 2.6, 200)
    magnitude, phase = weighting_response(f, name)
    expected = np.array([annex_a(fi, *OTHERS[name]) for fi in f])
    np.testing.assert_allclose(magnitude, np.abs(expected), rtol=1e-12)
    np.testing.assert_allclose([wrap(d) for d in phase - np.degrees(np.angle(expected))], 0, atol=1e-9)


# --- the digital filter as applied ------------------------------------------------------------------


@pytest.mark.parametrize("fs", [1000.0, 2000.0])
@pytest.mark.parametrize("name, column", [("Wk", 1), ("Wd", 2)])
def test_digital_weighting_matches_table_0p5_to_80_hz(fs, name, column):
    """TABLE 0.5-80 Hz, sine tests through `weight`: magnitude within 1 %; Wk phase within 2°."""
    worst_magnitude = worst_phase = 0.0
    for row in BAND:
        gain, phase = sine_response(10 ** (row[0] / 10), fs, name)
        worst_magnitude = max(worst_magnitude, abs(gain / row[column] - 1))
        if name == "Wk":
            worst_phase = max(worst_phase, abs(wrap(phase - row[3])))
        else:  # no tabulated Wd phase: against the analog filter
            worst_phase = max(worst_phase, abs(wrap(phase - weighting_response(10 ** (row[0] / 10), "Wd")[1][0])))
    assert worst_magnitude < 0.01
    assert worst_phase < 2.0


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_other_weightings_digital_at_peak(name):
    """Wc, We, Wj, Wf at fs = 1 kHz: at the peak of |W| (and a decade below it), the applied filter
    matches FORMULA within 1 % and 2°."""
    grid = np.logspace(-2, 2, 400)
    peak = grid[np.argmax(np.abs([annex_a(f, *OTHERS[name]) for f in grid]))]
    skip = 3 * settling_time(name)
    for f in (peak, peak / 10):
        gain, phase = sine_response(f, 1000.0, name, skip=skip, span=max(8.0, 20 / f))
        expected = annex_a(f, *OTHERS[name])
        assert gain == pytest.approx(abs(expected), rel=0.01), f
        assert abs(wrap(phase - math.degrees(math.atan2(expected.imag, expected.real)))) < 2.0, f


# --- sines: a_w and VDV ------------------------------------------------------------------------------


def weighted_sine(amplitude: float, f: float, fs: float, name: str, whole: float = 10.0) -> np.ndarray:
    """a_w of a sine, with 5 s of transient dropped and `whole` s (an integer number of periods) kept."""
    t = np.arange(int(round((5.0 + whole) * fs))) / fs
    return weight(amplitude * np.sin(2 * np.pi * f * t), fs, name)[int(round(5.0 * fs)) :]


def test_sine_6p3_hz_wk_gives_0p745():
    """1 m/s² at 6.3 Hz, Wk, fs = 1 kHz: a_w = |Wk(6.3)|/√2 = 1.054/√2 = 0.7453 m/s² within 0.5 %."""
    assert rms(weighted_sine(1.0, 6.3, 1000.0, "Wk")) == pytest.approx(1.054 / math.sqrt(2), rel=0.005)


@pytest.mark.parametrize("name, f", [("Wk", 1.0), ("Wk", 16.0), ("Wk", 50.0), ("Wd", 1.0), ("Wd", 10.0), ("Wd", 2.0)])
def test_sine_a_w_is_amplitude_times_gain_over_root_two(name, f):
    """a_w = A·|W(f)|/√2 within 0.5 % (A = 2 m/s², fs = 1 kHz, 10 s of whole periods after the transient)."""
    expected = 2.0 * weighting_response(f, name)[0][0] / math.sqrt(2)
    assert rms(weighted_sine(2.0, f, 1000.0, name)) == pytest.approx(expected, rel=0.005)


def test_vdv_of_a_sine_closed_form():
    """B sin(ωt) over whole periods: ∫sin⁴ = 3T/8, so VDV = B·(3T/8)^¼ (B = 1.5, f = 6.25 Hz, T = 8 s)."""
    fs, T, B = 1000.0, 8.0, 1.5
    t = np.arange(int(T * fs)) / fs
    assert vdv(B * np.sin(2 * np.pi * 6.25 * t), fs) == pytest.approx(B * (3 * T / 8) ** 0.25, rel=1e-12)


def test_vdv_of_a_weighted_sine():
    """1 m/s² at 6.3 Hz through Wk: VDV over 10 s = 1.054·(3·10/8)^¼ = 1.4677 within 0.5 %."""
    assert vdv(weighted_sine(1.0, 6.3, 1000.0, "Wk"), 1000.0) == pytest.approx(1.054 * (30 / 8) ** 0.25, rel=0.005)


def test_rms_crest_factor_running_rms_and_mtvv():
    """Sine B = 2 at 6.25 Hz (160 samples per period, peak sampled): rms = √2, crest = √2; a 1 s burst
    (5 Hz) in 9 s of silence: running rms over τ = 1 s peaks at the burst's rms, √2 m/s²."""
    fs = 1000.0
    t = np.arange(8000) / fs
    sine = 2.0 * np.sin(2 * np.pi * 6.25 * t)
    assert rms(sine) == pytest.approx(math.sqrt(2), rel=1e-12)
    assert crest_factor(sine) == pytest.approx(math.sqrt(2), rel=1e-12)
    burst = np.zeros(10_000)
    burst[4000:5000] = 2.0 * np.sin(2 * np.pi * 5.0 * t[:1000])  # 5 whole periods
    running = running_rms(burst, fs)
    assert running.size == 10_000 - 1000 + 1
    assert running[4000] == pytest.approx(math.sqrt(2), rel=1e-12)
    assert mtvv(burst, fs) == pytest.approx(math.sqrt(2), rel=1e-12)
    assert mtvv(burst, fs) / rms(burst) == pytest.approx(math.sqrt(10), rel=1e-12)  # 1 s of 10 s


# --- causality, start and low sampling rates ---------------------------------------------------------


def test_weighting_is_causal_apart_from_the_interpolator():
    """An impulse at sample k: nothing before k at 5 kHz (no resampling); nothing before k − 10 at 1 kHz."""
    for fs, lookahead in ((5000.0, 0), (1000.0, 10)):
        impulse = np.zeros(4000)
        impulse[2000] = 1.0
        y = weight(impulse, fs, "Wk")
        assert np.all(y[: 2000 - lookahead] == 0.0)
        assert np.any(y[2000 - lookahead : 2001] != 0.0)


def test_constant_offset_causes_no_transient():
    """Gravity plus a sine weights like the sine alone: the filter starts in steady state (1e-9 m/s²)."""
    t = np.arange(20_000) / 1000.0
    sine = np.sin(2 * np.pi * 4.0 * t)
    np.testing.assert_allclose(weight(9.81 + sine, 1000.0, "Wk"), weight(sine, 1000.0, "Wk"), atol=1e-9)


def test_low_sampling_rate_is_resampled():
    """fs = 200 Hz (the 100 Hz band limit is at Nyquist): up-sampled ×13 to 2.6 kHz; 1 m/s² at 6.3 Hz
    still gives 1.054/√2 within 0.5 %, and the Wk gain at 40 Hz (0.2·fs) is within 1 % of TABLE."""
    assert upsampling_factor(200.0, "Wk") == 13
    assert upsampling_factor(1000.0, "Wk") == 3
    assert upsampling_factor(2500.0, "Wk") == 1
    assert rms(weighted_sine(1.0, 6.3, 200.0, "Wk")) == pytest.approx(1.054 / math.sqrt(2), rel=0.005)
    assert sine_response(10 ** 1.6, 200.0, "Wk")[0] == pytest.approx(0.316, rel=0.01)


# --- combining axes, daily exposure, Directive ----------------------------------------------------------


def test_total_value_hand_computed():
    """a_w = (0.3, 0.2, 0.5): a_v = √(0.42² + 0.28² + 0.5²) = √0.5048 = 0.710493 m/s²."""
    assert total_value(0.3, 0.2, 0.5) == pytest.approx(math.sqrt(0.5048), rel=1e-12)
    assert total_value(0.3, 0.2, 0.5, k=(1, 1, 1)) == pytest.approx(math.sqrt(0.38), rel=1e-12)


def test_a8_uses_the_highest_weighted_axis_not_a_v():
    """(0.4, 0.1, 0.5) m/s²: basis max(0.56, 0.14, 0.5) = 0.56; 4 h → A(8) = 0.56·√0.5 = 0.395980;
    8 h → 0.56 (a_v would be 0.7616)."""
    assert a8((0.4, 0.1, 0.5), 14_400) == pytest.approx(0.56 * math.sqrt(0.5), rel=1e-12)
    assert a8((0.4, 0.1, 0.5), 28_800) == pytest.approx(0.56, rel=1e-12)


def test_vdv_8h_hand_computed():
    """VDV (5, 1, 10) over 1800 s: (28800/1800)^¼ = 2; basis max(7, 1.4, 10) = 10 → 20 m/s^1.75;
    a 4-hour day instead: 10·8^¼ = 16.818."""
    assert vdv_8h((5.0, 1.0, 10.0), 1800.0) == pytest.approx(20.0, rel=1e-12)
    assert vdv_8h((5.0, 1.0, 10.0), 1800.0, exposure=14_400) == pytest.approx(10 * 8**0.25, rel=1e-12)


@pytest.mark.parametrize(
    "a8_value, action, limit",
    [(0.5, False, False), (0.4999, False, False), (0.5001, True, False),
     (1.15, True, False), (1.1499, True, False), (1.1501, True, True)],
)
def test_directive_a8_exactly_below_above(a8_value, action, limit):
    """Directive 2002/44/EC: A(8) action 0.5, limit 1.15 m/s²; exactly reaching a value is not exceeding it."""
    assert directive_2002_44(a8=a8_value) == {"a8_action": action, "a8_limit": limit}


@pytest.mark.parametrize(
    "vdv_value, action, limit",
    [(9.1, False, False), (9.0999, False, False), (9.1001, True, False), (21.0, True, False), (21.0001, True, True)],
)
def test_directive_vdv_exactly_below_above(vdv_value, action, limit):
    """Directive 2002/44/EC: VDV action 9.1, limit 21 m/s^1.75."""
    assert directive_2002_44(vdv8=vdv_value) == {"vdv_action": action, "vdv_limit": limit}


def test_directive_exact_value_reached_through_k_factor():
    """a_wx = 0.5/1.4 over 8 h: A(8) = 1.4·(0.5/1.4), 0.5 up to rounding: reached, not exceeded."""
    value = a8((0.5 / 1.4, 0.0, 0.0), 28_800)
    assert value == pytest.approx(0.5, rel=1e-15)
    assert directive_2002_44(a8=value, vdv8=9.1) == {
        "a8_action": False, "a8_limit": False, "vdv_action": False, "vdv_limit": False,
    }


# --- tyre loads -------------------------------------------------------------------------------------


def test_tire_load_rms_sum_known_rms():
    """Six wheels: F_i = S_i + A_i sin(2π·2t) over whole periods → RMS = A_i/√2, plus wheel 6 shifted by a
    constant 150 N → RMS 150 N. Sum = (100+200+300+400+500)/√2 + 150 = 1210.660 N."""
    t = np.arange(10_000) / 1000.0
    static = np.array([40e3, 41e3, 30e3, 31e3, 30e3, 31e3])
    amplitudes = np.array([100.0, 200.0, 300.0, 400.0, 500.0, 0.0])
    forces = static[:, None] + amplitudes[:, None] * np.sin(2 * np.pi * 2.0 * t)
    forces[5] += 150.0
    expected = 1500 / math.sqrt(2) + 150.0
    assert tire_load_rms_sum(forces, static) == pytest.approx(expected, rel=1e-12)
    named = {f"wheel{i}": forces[i] for i in range(6)}
    assert tire_load_rms_sum(named, {f"wheel{i}": static[i] for i in range(6)}) == pytest.approx(expected, rel=1e-12)
    np.testing.assert_allclose(tire_load_rms(forces, static), [*(amplitudes[:5] / math.sqrt(2)), 150.0], rtol=1e-12)


# --- the convenience call ----------------------------------------------------------------------------


def test_seat_metrics_of_three_sines():
    """60 s at 1 kHz: x 1 m/s² at 2 Hz, y 0.5 m/s² at 1 Hz, z 1 m/s² at 6.3 Hz. Whole record (transient
    included, < 0.3 %): a_w = A|W|/√2 within 0.5 %; the other entries equal the single functions on
    the weighted axes, and a_v, a8 (8-hour day: the highest k-weighted axis), vdv_8h ((28800/60)^¼)."""
    fs = 1000.0
    t = np.arange(60_000) / fs
    sines = {"x": (1.0, 2.0, "Wd"), "y": (0.5, 1.0, "Wd"), "z": (1.0, 6.3, "Wk")}
    signals = {axis: a * np.sin(2 * np.pi * f * t) for axis, (a, f, _) in sines.items()}
    result = seat_metrics(signals["x"], signals["y"], signals["z"], fs)
    expected_keys = {f"{m}{axis}" for m in ("a_w", "vdv_", "crest_", "mtvv_") for axis in "xyz"}
    assert expected_keys | {"a_v", "a8", "vdv_8h", "duration"} <= set(result)
    for axis, (a, f, name) in sines.items():
        expected = a * weighting_response(f, name)[0][0] / math.sqrt(2)
        assert result[f"a_w{axis}"] == pytest.approx(expected, rel=0.005), axis
        aw = weight(signals[axis], fs, name)
        assert result[f"crest_{axis}"] == pytest.approx(crest_factor(aw), rel=1e-12), axis
        assert result[f"mtvv_{axis}"] == pytest.approx(mtvv(aw, fs), rel=1e-12), axis
        assert result[f"vdv_{axis}"] == pytest.approx(vdv(aw, fs), rel=1e-12), axis
        # the sine is switched on at t = 0: the high-pass rings, MTVV (first seconds) is 1-6 % above a_w
        assert expected <= result[f"mtvv_{axis}"] <= 1.1 * expected, axis
    aw = [result[f"a_w{axis}"] for axis in "xyz"]
    assert result["a_v"] == pytest.approx(total_value(*aw), rel=1e-12)
    assert result["a8"] == pytest.approx(max(1.4 * aw[0], 1.4 * aw[1], aw[2]), rel=1e-12)
    vdvs = [result[f"vdv_{axis}"] for axis in "xyz"]
    assert result["vdv_8h"] == pytest.approx(max(1.4 * vdvs[0], 1.4 * vdvs[1], vdvs[2]) * 480**0.25, rel=1e-12)
    assert seat_metrics(signals["x"], signals["y"], signals["z"], fs, exposure=7200)["a8"] == pytest.approx(
        result["a8"] / 2, rel=1e-12
    )


# --- bad input --------------------------------------------------------------------------------------

SINE = np.sin(np.arange(5000) / 100.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: weight(SINE, 0.0, "Wk"), "fs: expected a sampling rate > 0 Hz"),
        (lambda: weight(SINE, -1000.0, "Wk"), "fs: expected a sampling rate > 0 Hz"),
        (lambda: weight(SINE, float("nan"), "Wk"), "fs: expected a finite number"),
        (lambda: vdv(SINE, 0), "fs: expected a sampling rate > 0 Hz"),
        (lambda: weight([], 1000.0, "Wk"), "a: empty signal"),
        (lambda: rms([]), "x: empty signal"),
        (lambda: weight(np.r_[SINE, np.nan], 1000.0, "Wk"), "a: expected finite values, found 1 NaN/inf (first at"),
        (lambda: crest_factor(np.zeros(100)), "aw: all samples are zero"),
        (lambda: weight(SINE, 1000.0, "Wkk"), "weighting: unknown 'Wkk' (did you mean 'Wk'?)"),
        (lambda: weight(SINE, 1000.0, "Wz"), "expected one of Wk, Wd, Wc, We, Wj, Wf"),
        (lambda: running_rms(SINE[:500], 1000.0), "aw: 0.5 s long (500 samples), shorter than tau = 1 s"),
        (lambda: seat_metrics(SINE, SINE, SINE[:-1], 1000.0), "ax, ay, az: mismatched lengths"),
        (lambda: seat_metrics(SINE[:2000], SINE[:2000], SINE[:2000], 1000.0), "too short; expected at least 2.59 s"),
        (lambda: seat_metrics(SINE, None, SINE, 1000.0), "ay: missing (None)"),
        (lambda: tire_load_rms_sum(np.ones((6, 10)), [1.0] * 5), "static: expected 6 loads"),
        (lambda: tire_load_rms_sum({"a": np.ones(10), "b": np.ones(9)}, {"a": 1, "b": 1}), "forces: mismatched"),
        (lambda: tire_load_rms_sum({"a": np.ones(10)}, {"b": 1}), "static: expected the wheels of forces"),
        (lambda: tire_load_rms_sum(np.ones(10), [1.0]), "forces: expected a 2-D array"),
        (lambda: total_value(0.1, -0.2, 0.3), "a_w[1]: expected a value >= 0"),
        (lambda: a8((0.1, 0.2, 0.3), 0), "T: expected a value > 0 s"),
        (lambda: directive_2002_44(), "expected at least one of A(8)"),
    ],
)
def test_bad_input_is_a_value_error_naming_the_argument(call, message):
    with pytest.raises(ValueError) as caught:
        call()
    assert isinstance(caught.value, MetricError)
    assert message in str(caught.value)


def test_weighting_names_are_case_insensitive():
    np.testing.assert_array_equal(weight(SINE, 1000.0, "wk"), weight(SINE, 1000.0, "Wk"))

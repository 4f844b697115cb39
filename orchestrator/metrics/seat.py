"""All seat-vibration metrics of one run (ISO 2631-1 health, seated: Wd on x and y, Wk on z; k = 1.4, 1.4, 1)."""

from __future__ import annotations

import numpy as np

from orchestrator.metrics import _checks
from orchestrator.metrics.directive import HEALTH_K, T0, a8, total_value, vdv_8h
from orchestrator.metrics.exposure import crest_factor, mtvv, rms, vdv
from orchestrator.metrics.weighting import settling_time, weight
from orchestrator.metrics._checks import MetricError

# The numbers `seat_metrics` returns (besides `duration` and the `undefined` reasons).
SEAT_METRIC_NAMES = ("a_wx", "a_wy", "a_wz", "a_v", "vdv_x", "vdv_y", "vdv_z", "vdv_8h", "a8",
                     "crest_x", "crest_y", "crest_z", "mtvv_x", "mtvv_y", "mtvv_z")

SEAT_AXES = (("x", "Wd"), ("y", "Wd"), ("z", "Wk"))


def seat_metrics(
    ax: np.ndarray, ay: np.ndarray, az: np.ndarray, fs: float, exposure: float | None = None, tau: float = 1.0
) -> dict[str, float]:
    """Seat accelerations ax, ay, az in m/s² sampled at `fs` Hz → a dict of floats:

    a_wx a_wy a_wz [m/s²], a_v [m/s²], vdv_x vdv_y vdv_z [m/s^1.75], crest_x crest_y crest_z [-] (None where
    the weighted signal is all zero, with the reason under "undefined"),
    mtvv_x mtvv_y mtvv_z [m/s², running rms over `tau` s], a8 [m/s²], vdv_8h [m/s^1.75], duration [s].

    `exposure`: daily exposure time in s; None means the run stands for a full 8-hour day, so
    a8 = max(1.4·a_wx, 1.4·a_wy, a_wz) and vdv_8h = max(k·VDV)·(28800/duration)^¼. The whole record is
    used (the filters start in steady state, see `weight`). The axes must have equal lengths and last at
    least τ and the weightings' settling time (2.6 s); otherwise, as for NaN or missing axes, MetricError.
    """
    fs = _checks.rate("fs", fs)
    tau = _checks.positive("tau", tau, unit="s")
    exposure = T0 if exposure is None else _checks.positive("exposure", exposure, unit="s")
    signals = {axis: _checks.signal(f"a{axis}", a) for axis, a in zip("xyz", (ax, ay, az))}
    lengths = {f"a{axis}": s.size for axis, s in signals.items()}
    if len(set(lengths.values())) > 1:
        raise MetricError(f"ax, ay, az: mismatched lengths; expected equal sample counts, got {lengths}")
    n = lengths["ax"]
    duration = n / fs
    needed = minimum_duration(tau)
    if duration < needed:
        raise MetricError(
            f"ax, ay, az: {duration:.6g} s long, too short; expected at least {needed:.3g} s "
            f"(tau = {tau:g} s and the filters' settling time)"
        )

    result: dict = {}
    undefined: dict[str, str] = {}
    for axis, name in SEAT_AXES:
        aw = weight(signals[axis], fs, name)
        result[f"a_w{axis}"] = rms(aw)
        result[f"vdv_{axis}"] = vdv(aw, fs)
        try:
            result[f"crest_{axis}"] = crest_factor(aw)
        except MetricError as e:  # a still seat: peak/rms is 0/0, a fact of the run, not a failure
            result[f"crest_{axis}"] = None
            undefined[f"crest_{axis}"] = str(e)
        result[f"mtvv_{axis}"] = mtvv(aw, fs, tau)
    aw_axes = [result[f"a_w{axis}"] for axis in "xyz"]
    result["a_v"] = total_value(*aw_axes, k=HEALTH_K)
    result["a8"] = a8(aw_axes, exposure)
    result["vdv_8h"] = vdv_8h([result[f"vdv_{axis}"] for axis in "xyz"], duration, exposure=exposure)
    result["duration"] = duration
    if undefined:
        result["undefined"] = undefined
    return result


def minimum_duration(tau: float = 1.0) -> float:
    """Shortest record, in s, the seat metrics can be computed from (τ and the weightings' settling)."""
    return max([tau] + [settling_time(w) for _, w in SEAT_AXES])

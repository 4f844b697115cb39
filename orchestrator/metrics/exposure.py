"""Metrics of one frequency-weighted acceleration a_w(t) (ISO 2631-1 clause 6, Eqs. 1, 2, 4, 5).

Inputs are weighted accelerations in m/s² sampled at fs Hz; integrals are sums times the sampling interval
(rectangle rule, exact for sines over whole periods with more than four samples per period).
"""

from __future__ import annotations

import numpy as np

from orchestrator.metrics import _checks
from orchestrator.metrics._checks import MetricError


def rms(x: np.ndarray) -> float:
    """Root mean square of `x` (Eq. 1: a_w = [(1/T)∫a_w² dt]^½), in the unit of `x`."""
    x = _checks.signal("x", x)
    return float(np.sqrt(np.mean(x * x)))


def running_rms(aw: np.ndarray, fs: float, tau: float = 1.0) -> np.ndarray:
    """Running rms a_w(t0) = [(1/τ)∫_{t0−τ}^{t0} a_w² dt]^½ in m/s² (Eq. 2, linear integration).

    One value per complete window of N = round(τ·fs) samples: element j covers samples j … j+N−1, i.e.
    t0 = (j + N − 1)/fs. τ = 1 s is the ISO choice for MTVV. A record shorter than τ is an error.
    """
    aw = _checks.signal("aw", aw)
    fs = _checks.rate("fs", fs)
    tau = _checks.positive("tau", tau, unit="s")
    window = max(1, int(round(tau * fs)))
    if window > aw.size:
        raise MetricError(
            f"aw: {aw.size / fs:.6g} s long ({aw.size} samples), shorter than tau = {tau:g} s ({window} samples)"
        )
    energy = np.concatenate(([0.0], np.cumsum(aw * aw)))
    windowed = energy[window:] - energy[:-window]
    return np.sqrt(np.maximum(windowed, 0.0) / window)  # rounding in the difference can dip below 0


def mtvv(aw: np.ndarray, fs: float, tau: float = 1.0) -> float:
    """Maximum transient vibration value in m/s²: the largest running rms over τ (Eq. 4)."""
    return float(running_rms(aw, fs, tau).max())


def vdv(aw: np.ndarray, fs: float) -> float:
    """Fourth-power vibration dose value VDV = (∫a_w⁴ dt)^¼ in m/s^1.75 (Eq. 5) over the whole record."""
    aw = _checks.signal("aw", aw)
    fs = _checks.rate("fs", fs)
    squared = aw * aw
    return float((np.dot(squared, squared) / fs) ** 0.25)


def crest_factor(aw: np.ndarray) -> float:
    """Crest factor max|a_w| / a_w (dimensionless); ISO 2631-1's basic method suffices up to 9.

    Undefined for an all-zero signal, which is an error.
    """
    aw = _checks.signal("aw", aw)
    value = float(np.sqrt(np.mean(aw * aw)))
    if value == 0.0:
        raise MetricError("aw: all samples are zero; the crest factor (peak/rms) is undefined")
    return float(np.abs(aw).max()) / value

"""ISO 2631-1 frequency weightings (Annex A; ISO 8041-1:2017 Table 3) as analog responses and digital filters.

The analog weighting is H(s) = Hh·Hl·Ht·Hs (ISO 2631-1:1997 Annex A, with Amendment 1:2010): band-limiting high-pass Hh and low-pass Hl
(Butterworth, Q = 1/√2, corners f1, f2), a–v transition Ht = K(1 + s/ω3)/(1 + s/(Q4ω4) + (s/ω4)²) and
upward step Hs = (1 + s/(Q5ω5) + (s/ω5)²)/(1 + s/(Q6ω6) + (s/ω6)²)·(ω5/ω6)² (gain term per AMD 1:2010,
so Hs → 1 at high frequency). Accelerations in m/s², frequencies in Hz, the weighting is dimensionless.

Digital filter (what `weight` applies), and why:
* Method: each analog second-order section is mapped by the bilinear transform pre-warped at its own
  corner (f1, f2, f4, √(f5·f6)), then the sections run in series with `scipy.signal.sosfilt`. An IIR filter
  is what a vibration meter does: causal, one pass, the same transient an instrument shows, and it needs
  no padding against circular wrap-around as an FFT-domain weighting would.
* Causality: the IIR filter is causal. It starts in the steady state of a signal that was constant at its
  first value a[0] before the record (the co-simulation starts at static equilibrium), so an offset such as
  gravity or a sensor bias causes no start-up transient; since every weighting blocks DC this is the same
  as filtering a − a[0] from rest. When resampling (below), the interpolator is a symmetric FIR filter
  applied zero-phase, which looks 10 input samples ahead; it adds no delay.
* Resampling rule: the bilinear transform compresses the frequency axis near Nyquist, so the filter runs at
  an internal rate of at least 25·f2 (2.5 kHz for the whole-body weightings whose band limit is 100 Hz;
  15.75 Hz for Wf). Below that, the input is up-sampled by the smallest integer factor m reaching it
  (`scipy.signal.resample_poly`, Kaiser-windowed FIR), filtered, and every m-th sample is kept (the
  up-sampled signal holds nothing above the input's Nyquist, so keeping every m-th sample does not alias).
  At 1 kHz, m = 3. Without it, the warping error at 80 Hz at fs = 1 kHz is 1.4 % (Wk) in magnitude; at
  an internal rate of 2.5 kHz or more it is below 0.25 % and 0.2° from 0.5 to 80 Hz.
  A signal sampled at fs carries nothing above fs/2; the weighting of what it does carry stays accurate
  up to about 0.4·fs (the interpolator's pass band).
"""

from __future__ import annotations

import difflib
import functools
import math
from dataclasses import dataclass

import numpy as np

from orchestrator.metrics import _checks


def _signal():  # noqa: ANN202 (the scipy.signal module)
    """scipy.signal, imported on first use: it costs about a second, which a run's set-up need not wait for."""
    from scipy import signal

    return signal
from orchestrator.metrics._checks import MetricError

OVERSAMPLING = 25.0  # internal rate >= OVERSAMPLING·f2 (the upper band limit), see the module docstring
SETTLING_DECAY = 0.01  # a filter has settled when its slowest mode has decayed to this fraction


@dataclass(frozen=True)
class Weighting:
    """Parameters of one weighting (ISO 2631-1:1997 Annex A, with Amendment 1:2010); frequencies in Hz, None where the table has '–'."""

    name: str
    f1: float
    f2: float
    f3: float | None  # math.inf: Ht without its zero (Wf)
    f4: float | None
    q4: float | None
    f5: float | None
    q5: float | None
    f6: float | None
    q6: float | None
    k: float = 1.0


WEIGHTINGS: dict[str, Weighting] = {
    w.name: w
    for w in (
        Weighting("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),  # vertical, seat
        Weighting("Wd", 0.4, 100.0, 2.0, 2.0, 0.63, None, None, None, None),  # horizontal x, y, seat
        Weighting("Wc", 0.4, 100.0, 8.0, 8.0, 0.63, None, None, None, None),  # seat-back x
        Weighting("We", 0.4, 100.0, 1.0, 1.0, 0.63, None, None, None, None),  # rotational
        Weighting("Wj", 0.4, 100.0, None, None, None, 3.75, 0.91, 5.32, 0.91),  # head, recumbent
        Weighting("Wf", 0.08, 0.63, math.inf, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),  # motion sickness
    )
}


def lookup(weighting: str) -> Weighting:
    """The parameters of `weighting` (case-insensitive), or a MetricError suggesting the nearest name."""
    if isinstance(weighting, Weighting):
        return weighting
    by_lower = {name.lower(): w for name, w in WEIGHTINGS.items()}
    key = str(weighting).strip().lower()
    if key in by_lower:
        return by_lower[key]
    close = difflib.get_close_matches(key, list(by_lower), n=1, cutoff=0.6)
    suggestion = f" (did you mean '{by_lower[close[0]].name}'?)" if close else ""
    raise MetricError(
        f"weighting: unknown {weighting!r}{suggestion}; expected one of {', '.join(WEIGHTINGS)}"
    )


def sections(w: Weighting) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The analog second-order sections (numerator, denominator in powers of s, pre-warp frequency in Hz)."""
    two_pi = 2.0 * math.pi
    w1, w2 = two_pi * w.f1, two_pi * w.f2
    result = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, math.sqrt(2.0) * w1, w1**2]), w.f1),  # Hh
        (np.array([w2**2]), np.array([1.0, math.sqrt(2.0) * w2, w2**2]), w.f2),  # Hl
    ]
    if w.f4 is not None:  # Ht = K·ω4²·(s/ω3 + 1)/(s² + ω4/Q4·s + ω4²)
        w4 = two_pi * w.f4
        zero = 0.0 if w.f3 is None or math.isinf(w.f3) else 1.0 / (two_pi * w.f3)
        numerator = w.k * w4**2 * (np.array([zero, 1.0]) if zero else np.array([1.0]))
        result.append((numerator, np.array([1.0, w4 / w.q4, w4**2]), w.f4))
    if w.f5 is not None:  # Hs·(ω5/ω6)² = (s² + ω5/Q5·s + ω5²)/(s² + ω6/Q6·s + ω6²)
        w5, w6 = two_pi * w.f5, two_pi * w.f6
        result.append(
            (np.array([1.0, w5 / w.q5, w5**2]), np.array([1.0, w6 / w.q6, w6**2]), math.sqrt(w.f5 * w.f6))
        )
    return result


def weighting_response(f: np.ndarray | float, weighting: str) -> tuple[np.ndarray, np.ndarray]:
    """The analog weighting at frequencies `f` in Hz: (magnitude [-], phase in degrees, wrapped to ±180°).

    Evaluated exactly from the transfer function (no discretization), for tests and plots.
    """
    w = lookup(weighting)
    freq = np.atleast_1d(np.asarray(f, dtype=float))
    if not np.all(np.isfinite(freq)) or np.any(freq < 0.0):
        raise MetricError(f"f: expected finite frequencies >= 0 Hz, got {f!r}")
    response = np.ones(freq.shape, dtype=complex)
    for numerator, denominator, _ in sections(w):
        response *= _signal().freqs(numerator, denominator, worN=2.0 * math.pi * freq)[1]
    return np.abs(response), np.degrees(np.angle(response))


@functools.lru_cache(maxsize=None)
def settling_time(weighting: str) -> float:
    """Time in s for the slowest mode of the weighting to decay to SETTLING_DECAY (1 %) of its start.

    Wk and Wd: 2.6 s (the 0.4 Hz band-limiting high-pass); Wf: 13 s. Shorter records are not measurable.
    """
    slowest = min(
        -np.roots(denominator).real.max() for _, denominator, _ in sections(lookup(weighting))
    )
    return math.log(1.0 / SETTLING_DECAY) / slowest


def upsampling_factor(fs: float, weighting: str) -> int:
    """The integer factor m by which a signal sampled at `fs` Hz is up-sampled before filtering (≥ 1)."""
    fs = _checks.rate("fs", fs)
    needed = OVERSAMPLING * lookup(weighting).f2 / fs
    return max(1, math.ceil(needed - 1e-9))


@functools.lru_cache(maxsize=64)
def _design(name: str, fs: float) -> tuple[np.ndarray, int]:
    """(second-order sections of the digital filter at the internal rate, up-sampling factor)."""
    w = WEIGHTINGS[name]
    up = upsampling_factor(fs, name)
    internal = fs * up
    rows = []
    for numerator, denominator, f_warp in sections(w):
        zeros, poles, gain = _signal().tf2zpk(numerator, denominator)
        # Pre-warp: s = c(z−1)/(z+1) with c = ω_p/tan(ω_p/(2·fs)) maps ω_p exactly; bilinear_zpk takes c/2.
        omega = 2.0 * math.pi * f_warp
        zd, pd, kd = _signal().bilinear_zpk(zeros, poles, gain, omega / (2.0 * math.tan(omega / (2.0 * internal))))
        rows.append(_signal().zpk2sos(zd, pd, kd))
    return np.vstack(rows), up  # cached: callers must not modify it (sosfilt needs it writeable)


@functools.lru_cache(maxsize=16)
def _interpolator(up: int) -> np.ndarray:
    """The anti-imaging FIR resample_poly designs for an up-sampling by `up` (its default Kaiser
    window, beta 5, 2 * 10 * up + 1 taps), designed once instead of on every call."""
    return _signal().firwin(2 * 10 * up + 1, 1.0 / up, window=("kaiser", 5.0))


def digital_filter(fs: float, weighting: str) -> tuple[np.ndarray, int]:
    """The filter `weight` applies for input rate `fs` Hz: (sos at the internal rate m·fs, m)."""
    sos, up = _design(lookup(weighting).name, _checks.rate("fs", fs))
    return sos.copy(), up


def weight(a: np.ndarray, fs: float, weighting: str) -> np.ndarray:
    """The frequency-weighted acceleration a_w(t) in m/s² at the input rate, for acceleration `a` in m/s².

    Causal IIR filter (bilinear, pre-warped per section), started in the steady state of a constant
    a[0]; up-sampled internally when fs < 25·f2 (see the module docstring). Same length as `a`.
    """
    fs = _checks.rate("fs", fs)
    w = lookup(weighting)
    x = _checks.signal("a", a)
    sos, up = _design(w.name, fs)
    x = x - x[0]
    if up == 1:
        return _signal().sosfilt(sos, x)
    fine = _signal().resample_poly(x, up, 1, padtype="edge", window=_interpolator(up))
    return _signal().sosfilt(sos, fine)[::up]

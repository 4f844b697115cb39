"""Argument checks shared by the metric functions: every failure names the argument and what was expected.

A metric that cannot be computed (missing, empty, NaN or too short a signal, a bad sampling rate) raises
`MetricError` with its reason; no metric ever falls back to zero.
"""

from __future__ import annotations

import math

import numpy as np

from orchestrator.errors import InputError


class MetricError(InputError, ValueError):
    """A metric cannot be computed from the given signals; the message names the argument and the reason.

    A `ValueError` for callers of the pure functions, and an `InputError` (exit code 2) for the command line.
    """


def signal(name: str, x: object, *, unit: str = "m/s²") -> np.ndarray:
    """`x` as a non-empty, finite, 1-D float64 array, or a MetricError naming `name`."""
    if x is None:
        raise MetricError(f"{name}: missing (None); expected a 1-D signal in {unit}")
    try:
        array = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as error:
        kind = type(x).__name__
        raise MetricError(f"{name}: expected a 1-D numeric signal in {unit}, got {kind} ({error})") from None
    if array.ndim != 1:
        raise MetricError(f"{name}: expected a 1-D signal in {unit}, got an array of shape {array.shape}")
    if array.size == 0:
        raise MetricError(f"{name}: empty signal; expected at least one sample in {unit}")
    finite = np.isfinite(array)
    if not finite.all():
        first = int(np.argmin(finite))
        raise MetricError(
            f"{name}: expected finite values, found {int(array.size - finite.sum())} NaN/inf "
            f"(first at sample {first})"
        )
    return array


def rate(name: str, fs: object) -> float:
    """A sampling rate in Hz: a finite number > 0."""
    value = number(name, fs, unit="Hz")
    if value <= 0.0:
        raise MetricError(f"{name}: expected a sampling rate > 0 Hz, got {value:g}")
    return value


def positive(name: str, value: object, *, unit: str) -> float:
    """A finite number > 0 (a duration, an averaging time)."""
    result = number(name, value, unit=unit)
    if result <= 0.0:
        raise MetricError(f"{name}: expected a value > 0 {unit}, got {result:g}")
    return result


def non_negative(name: str, value: object, *, unit: str) -> float:
    """A finite number >= 0 (an rms value, a VDV)."""
    result = number(name, value, unit=unit)
    if result < 0.0:
        raise MetricError(f"{name}: expected a value >= 0 {unit}, got {result:g}")
    return result


def number(name: str, value: object, *, unit: str) -> float:
    """A finite real number."""
    if isinstance(value, bool):
        raise MetricError(f"{name}: expected a number in {unit}, got {value!r}")
    try:
        result = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise MetricError(f"{name}: expected a number in {unit}, got {value!r}") from None
    if not math.isfinite(result):
        raise MetricError(f"{name}: expected a finite number in {unit}, got {result}")
    return result


def values(name: str, items: object, count: int, *, unit: str) -> tuple[float, ...]:
    """Exactly `count` finite, non-negative numbers (one per axis)."""
    try:
        sequence = list(items)  # type: ignore[call-overload]
    except TypeError:
        raise MetricError(f"{name}: expected {count} values in {unit} (x, y, z), got {items!r}") from None
    if len(sequence) != count:
        raise MetricError(f"{name}: expected {count} values in {unit} (x, y, z), got {len(sequence)}")
    return tuple(non_negative(f"{name}[{i}]", item, unit=unit) for i, item in enumerate(sequence))

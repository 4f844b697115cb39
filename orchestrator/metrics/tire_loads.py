"""Terrain friendliness: the dynamic tyre loads, Σ_i RMS(F_i(t) − F_i,static) over the wheels (docs/metrics.md).

Forces in N. F_i,static is the static equilibrium load of wheel i at the start of the run, given per
wheel by the caller; the deviation from it is not de-meaned, so a lasting load shift counts too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from orchestrator.metrics import _checks
from orchestrator.metrics._checks import MetricError

Forces = np.ndarray | Mapping[str, np.ndarray]
Static = Sequence[float] | np.ndarray | Mapping[str, float]


def tire_load_rms(forces: Forces, static: Static) -> dict[str, float] | np.ndarray:
    """Per wheel RMS(F_i − F_i,static) in N.

    `forces`: a 2-D array wheels × samples with `static` a sequence of one load per wheel (returns an
    array), or a mapping wheel → 1-D force with `static` a mapping with the same wheels (returns a dict).
    All wheels must have the same number of samples.
    """
    if isinstance(forces, Mapping):
        return _from_mapping(forces, static)
    try:
        array = np.asarray(forces, dtype=float)
    except (TypeError, ValueError):
        kind = type(forces).__name__
        raise MetricError(f"forces: expected a 2-D numeric array wheels × samples in N, got {kind}") from None
    if array.ndim != 2:
        raise MetricError(
            f"forces: expected a 2-D array wheels × samples in N or a mapping wheel → force, got shape {array.shape}"
        )
    if isinstance(static, Mapping):
        raise MetricError("static: expected one load per wheel (a sequence) for a 2-D forces array, got a mapping")
    loads = np.asarray(static, dtype=float).ravel()
    if loads.size != array.shape[0]:
        raise MetricError(f"static: expected {array.shape[0]} loads in N (one per wheel of forces), got {loads.size}")
    result = np.empty(array.shape[0])
    for i, row in enumerate(array):
        result[i] = _rms_deviation(f"forces[{i}]", row, f"static[{i}]", loads[i])
    return result


def tire_load_rms_sum(forces: Forces, static: Static) -> float:
    """Σ over the wheels of RMS(F_i − F_i,static) in N: the terrain-friendliness objective."""
    per_wheel = tire_load_rms(forces, static)
    return float(sum(per_wheel.values()) if isinstance(per_wheel, dict) else per_wheel.sum())


def _from_mapping(forces: Mapping[str, np.ndarray], static: Static) -> dict[str, float]:
    if not forces:
        raise MetricError("forces: empty mapping; expected at least one wheel")
    if not isinstance(static, Mapping):
        raise MetricError("static: expected a mapping wheel → static load in N, like forces")
    missing = [name for name in forces if name not in static]
    extra = [name for name in static if name not in forces]
    if missing or extra:
        raise MetricError(
            f"static: expected the wheels of forces; missing {missing or 'none'}, not in forces {extra or 'none'}"
        )
    lengths = {name: np.size(values) for name, values in forces.items()}
    if len(set(lengths.values())) > 1:
        raise MetricError(f"forces: mismatched lengths; expected equal sample counts per wheel, got {lengths}")
    return {
        name: _rms_deviation(f"forces[{name!r}]", values, f"static[{name!r}]", static[name])
        for name, values in forces.items()
    }


def _rms_deviation(name: str, force: object, static_name: str, static: object) -> float:
    values = _checks.signal(name, force, unit="N")
    load = _checks.number(static_name, static, unit="N")
    deviation = values - load
    return float(np.sqrt(np.dot(deviation, deviation) / deviation.size))

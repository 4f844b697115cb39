"""Evaluation metrics as pure functions of recorded signals (docs/metrics.md).

ISO 2631-1 whole-body vibration (frequency weighting, rms, running rms, MTVV, VDV, crest factor, total
value), daily exposure A(8) and VDV with the Directive 2002/44/EC flags, and the dynamic tyre-load sum.
A metric that cannot be computed raises MetricError (a ValueError) with its reason; none returns zero
in its place.
"""

from orchestrator.metrics._checks import MetricError
from orchestrator.metrics.directive import (
    A8_ACTION,
    A8_LIMIT,
    HEALTH_K,
    VDV_ACTION,
    VDV_LIMIT,
    a8,
    directive_2002_44,
    total_value,
    vdv_8h,
)
from orchestrator.metrics.exposure import crest_factor, mtvv, rms, running_rms, vdv
from orchestrator.metrics.seat import seat_metrics
from orchestrator.metrics.tire_loads import tire_load_rms, tire_load_rms_sum
from orchestrator.metrics.weighting import WEIGHTINGS, settling_time, weight, weighting_response

__all__ = [
    "A8_ACTION",
    "A8_LIMIT",
    "HEALTH_K",
    "VDV_ACTION",
    "VDV_LIMIT",
    "WEIGHTINGS",
    "MetricError",
    "a8",
    "crest_factor",
    "directive_2002_44",
    "mtvv",
    "rms",
    "running_rms",
    "seat_metrics",
    "settling_time",
    "tire_load_rms",
    "tire_load_rms_sum",
    "total_value",
    "vdv",
    "vdv_8h",
    "weight",
    "weighting_response",
]

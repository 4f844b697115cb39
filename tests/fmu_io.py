"""Helpers for driving an FMU through fmpy (an importer this project did not write)."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np


def constant_input(names_values: dict[str, float], stop_time: float) -> np.ndarray:
    """An fmpy input signal holding each named input at a constant value."""
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names_values]
    signal = np.zeros(2, dtype=dtype)
    signal["time"] = [0.0, stop_time]
    for name, value in names_values.items():
        signal[name] = value
    return signal


def simulate(fmu: Path, stop_time: float, inputs: dict[str, float] | None = None,
             parameters: dict | None = None, outputs: list[str] | None = None,
             step: float = 1e-3) -> np.ndarray:
    """fmpy.simulate_fmu (fmpy's own co-simulation master) with constant inputs."""
    return fmpy.simulate_fmu(
        str(fmu),
        stop_time=stop_time,
        step_size=step,
        output_interval=step,
        start_values=parameters or {},
        input=constant_input(inputs, stop_time) if inputs else None,
        output=outputs,
    )

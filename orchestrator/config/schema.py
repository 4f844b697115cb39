"""The schema of a run configuration (pydantic), checked before any FMU is touched.

Errors name the file the offending key came from, its YAML path, the bad value and what was expected,
with the nearest valid key suggested for a misspelt one.
"""

from __future__ import annotations

import math
import re
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from orchestrator.config.loader import LoadedConfig, load_config
from orchestrator.config.validation import Strict, error_origin, validated
from orchestrator.errors import InputError

ParameterValue = float | int | bool | str
WHEELS = ("fl", "fr", "ml", "mr", "rl", "rr")
_SIGNAL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*\.[A-Za-z0-9_*?\[\]()]+$")


class Component(Strict):
    """One FMU instance of the system."""

    fmu: str = Field(description="path of the .fmu file (relative to the YAML file that names it)")
    parameters: dict[str, ParameterValue] = Field(default_factory=dict)


class Connection(Strict):
    """`from: body.hub_x_*` `to: road.hub_x_*`: a `*` expands to the six wheel suffixes."""

    source: str = Field(alias="from")
    target: str = Field(alias="to")

    @field_validator("source", "target")
    @classmethod
    def _component_dot_variable(cls, v: str) -> str:
        if not _SIGNAL.match(v):
            raise ValueError(f"'{v}' is not COMPONENT.VARIABLE (a '*' stands for the wheel suffix)")
        return v


class Experiment(Strict):
    start: float = 0.0
    stop: float
    step: float = Field(gt=0.0, description="communication step, s")
    master: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"
    extrapolation: Literal[0, 1] = Field(0, description="input extrapolation order: 0 hold, 1 linear")
    init_iterations: int = Field(100, ge=0, description="output exchanges before the first step")
    init_tolerance: float = Field(1e-10, gt=0.0, description="relative settle tolerance of initialization")
    cross_check: bool = Field(False, description="fmpy-SSP-compatible start: connections at zero, no settling")
    limits: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="signal -> [low, high]: the run fails when a signal leaves its range")

    @model_validator(mode="after")
    def _step_fits(self) -> "Experiment":
        if self.stop <= self.start:
            raise ValueError(f"stop {self.stop} must be after start {self.start}")
        span = self.stop - self.start
        if self.step > span:
            raise ValueError(f"step {self.step} is larger than the simulated time {span}")
        latest = max(abs(self.start), abs(self.stop))
        if self.step < 2.0**-40 * latest:  # fewer than 4096 representable times per step
            raise ValueError(f"step {self.step:g} s is too fine for times near {latest:g} s: a double resolves "
                             f"{latest * 2.0**-52:.3g} s there; expected a step of at least "
                             f"{2.0**-40 * latest:.3g} s, or a start nearer 0")
        steps = span / self.step
        if not self.cross_check and abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            whole = max(1, math.floor(steps))
            raise ValueError(f"stop - start = {span:g} s is {steps:.6g} steps of {self.step:g} s, not a whole "
                             f"number; expected e.g. stop {self.start + whole * self.step:.15g} or "
                             f"{self.start + (whole + 1) * self.step:.15g}, or a step that divides {span:g} s")
        for signal, (low, high) in self.limits.items():
            if not low < high:
                raise ValueError(f"limits.{signal}: [{low:g}, {high:g}]; expected [low, high] with low < high")
        return self


class Record(Strict):
    signals: list[str] = Field(default_factory=lambda: ["*.*"])
    decimation: int = Field(1, ge=1)


class SeatSignals(Strict):
    x: str = "body.seat_ax"
    y: str = "body.seat_ay"
    z: str = "body.seat_az"


class MetricsConfig(Strict):
    """Which recorded signals feed the evaluation criteria (ISO 2631-1, dynamic tire loads)."""

    enabled: bool = Field(True, description="false: a system without a seat or tires (a test fixture), or a "
                                            "smoke test too short for the weighting filters")
    seat: SeatSignals = Field(default_factory=SeatSignals, description="seat accelerations, m/s2, chassis axes")
    tire_forces: str = Field("tire.tire_fz_*", description="pattern of the vertical tire forces, N")
    tire_static: str | None = Field(
        None, description="pattern of the static loads (same wheel order); default: each force's first "
                          "sample, the settled static equilibrium at the start of the run")
    exposure: float | None = Field(None, gt=0.0, description="daily exposure, s; default: the run stands for 8 h")
    skip: float = Field(0.0, ge=0.0, description="seconds at the start left out of every metric")


class RunConfig(Strict):
    description: str = ""
    seed: int | None = Field(None, description="given to every component with a 'seed' parameter unless set there")
    vehicle: dict[str, Any] = Field(default_factory=dict, description="vehicle data (configs/xt28.yaml)")
    components: dict[str, Component]
    bindings: dict[str, dict[str, str | None]] = Field(
        default_factory=dict, description="target component -> {target parameter: source COMPONENT.PARAMETER}: "
                                          "the target takes the source's value when the system is built; "
                                          "null unbinds a target an included file bound")
    connections: list[Connection] = Field(default_factory=list)
    experiment: Experiment
    record: Record = Field(default_factory=Record)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)

    @field_validator("components")
    @classmethod
    def _names(cls, v: dict[str, Component]) -> dict[str, Component]:
        for name in v:
            if not name.isidentifier():
                raise ValueError(f"component name '{name}' must be an identifier")
        return v


def expand_wheels(connection: Connection) -> list[tuple[str, str]]:
    """One connection, or six when its ends carry `*` (the wheel suffix)."""
    if "*" not in connection.source and "*" not in connection.target:
        return [(connection.source, connection.target)]
    if connection.source.count("*") != 1 or connection.target.count("*") != 1:
        raise ValueError(f"'{connection.source}' -> '{connection.target}': use one '*' on each side")
    return [(connection.source.replace("*", w), connection.target.replace("*", w)) for w in WHEELS]


def parse_run_config(loaded: LoadedConfig) -> RunConfig:
    """Validate the merged data; one clear InputError (exit 2) for the first problem."""
    config = validated(RunConfig, loaded.data, lambda error: error_origin(loaded, error))
    for k, connection in enumerate(config.connections):
        try:
            expand_wheels(connection)
        except ValueError as e:
            raise InputError(f"{loaded.origin(('connections', str(k)))}: connections.{k}: {e}") from None
    return config


def read_run_config(path: str, overrides: list[str] | None = None) -> tuple[RunConfig, LoadedConfig]:
    """Load, merge, override and validate a run configuration file."""
    loaded = load_config(path, overrides)
    return parse_run_config(loaded), loaded

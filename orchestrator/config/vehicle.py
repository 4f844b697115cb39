"""The vehicle file (`configs/xt28.yaml`): the machine's data (`vehicle:`), its wheels (`topology:`),
and references into the data.

FMU variable tables take their default values from the vehicle data with references such as
``"vehicle:tire.stiffness"``, so a number such as the tire stiffness is written once; a table row
with `per_wheel: true` becomes one variable per wheel of the topology, named `NAME_<wheel>`.
The orchestrator itself knows no wheel: what it needs of a machine is read from this file.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator

from orchestrator.config.loader import read_yaml_mapping
from orchestrator.config.validation import Strict, validated
from orchestrator.errors import InputError, did_you_mean
from orchestrator.paths import configs_dir

REFERENCE_PREFIX = "vehicle:"


class Wheel(Strict):
    axle: str = Field(description="the axle the wheel belongs to (e.g. front), as parameters name it")
    side: Literal["left", "right"]


class Topology(Strict):
    """The wheels, in the order of every per-wheel variable (the suffix of `NAME_<wheel>`)."""

    wheels: dict[str, Wheel] = Field(min_length=1)

    @field_validator("wheels")
    @classmethod
    def _identifiers(cls, v: dict[str, Wheel]) -> dict[str, Wheel]:
        for name in v:
            if not name.isidentifier():
                raise ValueError(f"wheel name '{name}' must be an identifier (it ends variable names)")
        return v

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.wheels)

    def on_side(self, side: str) -> tuple[str, ...]:
        return tuple(name for name, wheel in self.wheels.items() if wheel.side == side)


@lru_cache(maxsize=8)
def _load(path: Path) -> dict[str, Any]:
    return read_yaml_mapping(path, "vehicle data file")


def vehicle_file() -> Path:
    return configs_dir() / "xt28.yaml"


def load_vehicle(path: Path | None = None) -> dict[str, Any]:
    """The `vehicle:` section of the vehicle file (each leaf a mapping with value, unit and source)."""
    path = (path or vehicle_file()).resolve()
    data = _load(path)
    if not isinstance(data.get("vehicle"), dict):
        raise InputError(f"{path}: expected a 'vehicle:' mapping holding the vehicle data")
    return data["vehicle"]


@lru_cache(maxsize=8)
def load_topology(path: Path | None = None) -> Topology:
    """The `topology:` section of the vehicle file."""
    path = (path or vehicle_file()).resolve()
    data = _load(path)
    if "topology" not in data:
        raise InputError(f"{path}: expected a 'topology:' mapping naming the wheels")
    return validated(Topology, data["topology"], f"{path}: topology")


def is_reference(value: object) -> bool:
    return isinstance(value, str) and value.startswith(REFERENCE_PREFIX)


def resolve_reference(reference: str, where: str, path: Path | None = None) -> float:
    """The numeric value that ``"vehicle:a.b"`` names; `where` says who asked (for the message)."""
    data = load_vehicle(path)
    keys = reference[len(REFERENCE_PREFIX):].split(".")
    node: Any = data
    walked = []
    for key in keys:
        if not isinstance(node, dict) or key not in node:
            options = list(node) if isinstance(node, dict) else []
            raise InputError(
                f"{where}: reference '{reference}' names no entry "
                f"'{'.'.join(walked + [key])}' in {path or vehicle_file()}{did_you_mean(key, options)}"
            )
        node = node[key]
        walked.append(key)
    if isinstance(node, dict) and "value" in node:
        node = node["value"]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise InputError(f"{where}: reference '{reference}' is not a number (found {node!r})")
    return float(node)

"""The vehicle data (`vehicle:` in `configs/xt28.yaml`) and references into it.

FMU variable tables take their default values from the vehicle file with references such as
``"xt28:tire.stiffness"``, so a number such as the tire stiffness is written once.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

from orchestrator.config.loader import read_yaml_mapping
from orchestrator.errors import InputError, did_you_mean
from orchestrator.paths import configs_dir

REFERENCE_PREFIX = "xt28:"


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


def is_reference(value: object) -> bool:
    return isinstance(value, str) and value.startswith(REFERENCE_PREFIX)


def resolve_reference(reference: str, where: str, path: Path | None = None) -> float:
    """The numeric value that ``"xt28:a.b"`` names; `where` says who asked (for the message)."""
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

"""Export a run configuration as an SSP, and read an SSP (archive, folder or .ssd) as one."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, TextIO

from orchestrator.config.loader import LoadedConfig, apply_override
from orchestrator.config.schema import RunConfig, parse_run_config, read_run_config
from orchestrator.errors import InputError, reading
from orchestrator.fmu.archive import refuse_unless_regular_file
from orchestrator.ssp import SSD_SUFFIX
from orchestrator.ssp.convert import description_of, run_config_data
from orchestrator.ssp.fmu_check import check_against_fmus
from orchestrator.ssp.model import SSC_NS, SSD_MEMBER, SSD_NS, SSV_NS
from orchestrator.ssp.read import read_package
from orchestrator.ssp.write import check_target, write_package
from orchestrator.system import build_system

__all__ = ["SSC_NS", "SSD_NS", "SSV_NS", "export_ssp", "read_ssp"]


def export_ssp(config_path: str | Path, out_path: str | Path, overrides: list[str] | None = None,
               force: bool = False) -> Path:
    """Write the run configuration `config_path` (with `--set` overrides) as an SSP 1.0 package."""
    config, loaded = read_run_config(str(config_path), overrides)
    if config.inputs is not None:
        raise InputError(f"{loaded.where(('inputs', 'file'))}: an input file cannot be carried in an SSP; "
                         "export the configuration without it (--set inputs=null)")
    system = build_system(config, loaded)  # every FMU, parameter, connection and signal checked
    out = Path(out_path)
    check_target(out, force)
    ssd, resources = description_of(config, system, Path(config_path).stem)
    return write_package(out, ssd, resources)


def _origins(data: dict[str, Any], origin: str) -> dict[tuple[str, ...], str]:
    origins: dict[tuple[str, ...], str] = {}

    def walk(value: Any, key_path: tuple[str, ...]) -> None:
        origins[key_path] = origin
        if isinstance(value, dict):
            for key, child in value.items():
                walk(child, key_path + (str(key),))

    walk(data, ())
    return origins


def read_ssp(path: str | Path, overrides: list[str] | None = None,
             warnings: TextIO | None = None) -> tuple[RunConfig, LoadedConfig]:
    """Read an SSP (an .ssp archive, an unpacked SSD folder or a bare .ssd) as a run configuration;
    `overrides` are `--set KEY=VALUE` as for a YAML file. What the reader ignored or read leniently
    is written to `warnings` (default stderr), one line per kind."""
    if not Path(path).is_dir():
        refuse_unless_regular_file(Path(path), "SSP file")
    path = Path(path).resolve()
    try:
        with reading(str(path)):
            package = read_package(path)
            data = run_config_data(package)
    except (ValueError, TypeError, KeyError, AttributeError) as e:  # a structure no check foresaw
        raise InputError(f"{path}: malformed System Structure Package ({type(e).__name__}: {e})") from None
    loaded = LoadedConfig(data, path, _origins(data, str(path)))
    for override in overrides or []:
        apply_override(loaded, override)
    if loaded.data["experiment"].get("stop") is None:
        raise InputError(f"{path}{': ' + SSD_MEMBER if path.suffix.lower() != SSD_SUFFIX else ''}: "
                         "DefaultExperiment has no stopTime; "
                         "give one with --set experiment.stop=T")
    config = parse_run_config(loaded)
    check_against_fmus(package, {name: Path(spec.fmu) for name, spec in config.components.items()})
    for line in package.notices.lines():
        print(f"warning: {line}", file=warnings or sys.stderr)
    return config, loaded

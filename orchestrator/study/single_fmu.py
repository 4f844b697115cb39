"""`cosim run X.fmu`: one FMU alone, as a run configuration of one component.

The component is named after the FMU's model identifier; the experiment is the FMU's
DefaultExperiment (startTime, default 0; stopTime and stepSize, which must be given there or with
`--set experiment.stop=T` / `--set experiment.step=H`); every output is recorded (of every type); the metrics,
which need a machine's seat and tires, are off. `--set` takes the keys of a run configuration
(`experiment.stop=2`, `record.csv=true`, ...) and, for any other key, a parameter of the FMU by its
own name (`--set end_at=0.5`, also a structured name such as `body.m=3`).
"""

from __future__ import annotations

from pathlib import Path

from orchestrator.config.loader import LoadedConfig, apply_override, parse_override
from orchestrator.config.schema import RunConfig, parse_run_config
from orchestrator.errors import InputError
from orchestrator.fmu.archive import unpack
from orchestrator.fmu.description import MEMBER

CONFIG_KEYS = frozenset(RunConfig.model_fields)


def _default(fmu: Path, experiment: object, attribute: str) -> float | None:
    """A DefaultExperiment attribute (s) as a number, None when the FMU does not give it."""
    raw = getattr(experiment, attribute, None) if experiment is not None else None
    if raw is None or str(raw).strip() == "":
        return None
    try:
        return float(raw)
    except ValueError:
        raise InputError(f"{fmu}: {MEMBER}: DefaultExperiment {attribute}='{raw}' is not a number") from None


def single_fmu_config(path: str | Path, overrides: list[str] | None = None) -> tuple[RunConfig, LoadedConfig]:
    """The run configuration of the FMU at `path` alone (see the module docstring); `overrides`
    are `--set KEY=VALUE`."""
    fmu = unpack(Path(path))  # a missing file, a foreign archive or platform: one clear InputError
    description = fmu.description
    name = fmu.model_identifier  # a C identifier, so a valid component name
    default = description.defaultExperiment
    start, stop, step = (_default(fmu.path, default, a) for a in ("startTime", "stopTime", "stepSize"))
    experiment = {"start": 0.0 if start is None else start, "stop": stop, "step": step}
    data = {
        "description": f"{fmu.path.name} alone (cosim run X.fmu)",
        "components": {name: {"fmu": str(fmu.path), "parameters": {}}},
        "experiment": experiment,
        "metrics": {"enabled": False},
    }
    loaded = LoadedConfig(data, fmu.path, {})
    for override in overrides or []:
        keys, value = parse_override(override)
        if keys[0] in CONFIG_KEYS:
            apply_override(loaded, override)
        else:  # a parameter of the FMU, by its own (possibly structured) name
            parameter = override.split("=", 1)[0].strip()
            data["components"][name]["parameters"][parameter] = value
            loaded.origins[("components", name, "parameters", parameter)] = "--set"
    for key, attribute, example in (("stop", "stopTime", "T"), ("step", "stepSize", "H")):
        if experiment.get(key) is None:
            raise InputError(f"{fmu.path}: {MEMBER}: DefaultExperiment has no {attribute}; give one with "
                             f"--set experiment.{key}={example}")
    return parse_run_config(loaded), loaded

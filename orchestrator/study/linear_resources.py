"""The project build: every FMU, and the linear body's resources, which are `cosim linearize` of the
built non-linear body at the operating points `fmu_src/xt28_body_linear/operating_points.yaml` names.

The linear body holds only at its linearization point, so it ships one linear model per operating
point and picks, at set-up, the one linearized at the run's parameters (docs/body-linear.md). The
models are made again only when what they are made from changes: the FMUs, the configurations,
the vehicle data or the linearization's code.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Any

from orchestrator.config.loader import read_yaml_mapping
from orchestrator.config.vehicle import is_reference, resolve_reference, vehicle_file
from orchestrator.errors import InputError
from orchestrator.fmu.binaries import find_compiler
from orchestrator.fmu.build import BuildResult, build_all, build_model
from orchestrator.paths import fmu_out_dir, fmu_src_dir, project_root
from orchestrator.study import coupled_modes, linear_model, linearize, linearize_run

LINEAR_BODY = "xt28_body_linear"
POINTS_FILE = "operating_points.yaml"
HASH_FILE = "inputs.sha256"


def _points(path: Path) -> tuple[Path, dict[str, list[str]]]:
    """The configuration and, per operating point, its `--set` settings (vehicle references resolved)."""
    raw = read_yaml_mapping(path, "operating points")
    config, points = raw.get("config"), raw.get("points")
    if not isinstance(config, str) or not isinstance(points, dict) or not points:
        raise InputError(f"{path}: expected 'config: FILE' and 'points: {{NAME: {{KEY: VALUE, ...}}, ...}}'")
    settings = {}
    for name, values in points.items():
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_]+", name):
            raise InputError(f"{path}: points: {name!r} is not a name of letters, digits and _ (it names the linear "
                             "model's file in the FMU's resources/)")
        if not isinstance(values, dict):
            raise InputError(f"{path}: points.{name}: expected a mapping of configuration keys to values")
        settings[str(name)] = [f"{key}={_value(value, f'{path}: points.{name}.{key}')}" for key, value in values.items()]
    return (path.parent / config).resolve(), settings


def _value(value: Any, where: str) -> Any:  # noqa: ANN401 (a YAML value)
    return repr(resolve_reference(value, where)) if is_reference(value) else value


def _inputs_hash(points_file: Path, settings: dict[str, list[str]]) -> str:
    """What the linear models are made from: the product's FMUs, the configurations and road files,
    the vehicle data, the operating points and the linearization's code."""
    digest = hashlib.sha256()
    code = [Path(m.__file__) for m in (linearize, linearize_run, linear_model, coupled_modes)] + [Path(__file__)]
    fmus = sorted(p for p in fmu_out_dir().glob("*.fmu") if p.stem != LINEAR_BODY)
    configs = sorted(p for p in (project_root() / "configs").rglob("*") if p.is_file())
    for path in [points_file, vehicle_file(), *code, *fmus, *configs]:
        digest.update(str(path.name).encode() + b"\0" + path.read_bytes())
    digest.update(repr(sorted(settings.items())).encode())
    return digest.hexdigest()


def linear_body_resources(folder: Path, work_dir: Path | None = None, force: bool = False) -> list[Path]:
    """The linear models of the operating points of `folder/operating_points.yaml`, made in
    `work_dir/xt28_body_linear-resources` (default under the project's build/) unless up to date."""
    points_file = folder / POINTS_FILE
    config, settings = _points(points_file)
    out = (work_dir or project_root() / "build") / f"{folder.name}-resources"
    files = [out / f"{name}.txt" for name in settings]
    stamp = out / HASH_FILE
    inputs = _inputs_hash(points_file, settings)
    if not force and stamp.is_file() and stamp.read_text() == inputs and all(f.is_file() for f in files):
        return files
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob("*.txt"):
        stale.unlink()
    for (name, overrides), path in zip(settings.items(), files):
        result, *_ = linearize_run.linearize_config(config, overrides)
        result.model.comments += [f"operating point '{name}' of {points_file.name}: {config.name} with "
                                  + (", ".join(overrides) or "its own settings")]
        linear_model.write_linear_model(result.model, path)
    stamp.write_text(inputs)
    return files


def build_project(names: list[str] | None = None, force: bool = False) -> list[BuildResult]:
    """`cosim build`: the named models (default all); the linear body after the FMUs its linear
    models are made from."""
    wanted_linear = names is None or LINEAR_BODY in names
    others = None if names is None else [n for n in names if n != LINEAR_BODY]
    results = build_all(others, force=force, exclude=(LINEAR_BODY,)) if others is None or others else []
    if wanted_linear:
        if names is not None:  # the FMUs the linear models are made from must be up to date too
            build_all(force=False, exclude=(LINEAR_BODY,))
        folder = fmu_src_dir() / LINEAR_BODY
        results.append(build_model(folder, fmu_out_dir(), find_compiler(), force,
                                   generated=linear_body_resources(folder, force=force)))
    return results

"""What an evaluation needs, shipped as data: the problem, its base run's merged configuration, and
the content of every file that configuration names (the FMUs, the road and track files).

A worker of a cluster does not see the driver's folders. The driver packs the base run once
(`pack`); each file it names becomes a reference to its content's SHA-256, and the content travels
with the bundle. A worker writes each file once into its cache, `COSIM_CACHE` or
`~/.cache/cosim/files/<sha256>/<name>` (content-addressed, so files of the same content are
shared across problems and kept between runs), and rewrites the references to those paths
(`unpack`). Files named by a String parameter are recognised as absolute paths of regular files: a
config writes them as `./x` or `../x` (made absolute relative to the file that wrote them) or as
absolute paths.
"""

from __future__ import annotations

import copy
import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.config.loader import LoadedConfig, Origins, apply_override, load_config
from orchestrator.config.schema import RunConfig, parse_run_config
from orchestrator.config.vehicle import refuse_changed_vehicle_data
from orchestrator.errors import InputError
from orchestrator.optimize.spec import OptimizeConfig

FILE_REFERENCE = "cosim-file:"


@dataclass
class BaseRun:
    """The base run of an optimization as data: the merged configuration (its includes and the
    optimization's base_overrides applied), the origin of every key, and its file for messages."""

    data: dict[str, Any]
    origins: Origins
    path: str

    @classmethod
    def load(cls, config: OptimizeConfig) -> "BaseRun":
        loaded = load_config(config.base, config.base_overrides)
        refuse_changed_vehicle_data(loaded, parse_run_config(loaded).vehicle)  # here, where the files are
        return cls(loaded.data, loaded.origins, str(loaded.path))

    def run_config(self, overrides: list[str] | None = None) -> tuple[RunConfig, LoadedConfig]:
        """The base run with `overrides` (`--set` texts) on top, validated."""
        loaded = LoadedConfig(copy.deepcopy(self.data), Path(self.path), dict(self.origins))
        for override in overrides or []:
            apply_override(loaded, override)
        return parse_run_config(loaded), loaded


@dataclass
class Bundle:
    """The problem, its base run with file references, and the referenced files' content."""

    config_json: str
    base: BaseRun | None
    files: dict[str, bytes] = field(default_factory=dict)  # SHA-256 hex -> content
    key: str = ""  # identifies the bundle (its problem and every file's content)


def _file_values(data: dict[str, Any]) -> list[tuple[dict, str]]:
    """(mapping, key) of every value of a run config that may name a file: each component's `fmu`,
    its String parameters, and the slope test's `standing` settings."""
    places: list[tuple[dict, str]] = []
    for component in (data.get("components") or {}).values():
        if isinstance(component, dict):
            if "fmu" in component:
                places.append((component, "fmu"))
            parameters = component.get("parameters")
            if isinstance(parameters, dict):
                places += [(parameters, name) for name in parameters]
    standing = (data.get("slope_test") or {}).get("standing")
    if isinstance(standing, dict):
        places += [(standing, name) for name in standing]
    return places


def pack(config: OptimizeConfig, base: BaseRun | None = None) -> Bundle:
    """The bundle of `config` (whose base run may be given, loaded already); InputError naming a file
    that cannot be read."""
    if base is not None:
        base = BaseRun(copy.deepcopy(base.data), dict(base.origins), base.path)
    elif config.base:
        base = BaseRun.load(config)
    files: dict[str, bytes] = {}
    if base is not None:
        for mapping, key in _file_values(base.data):
            value = mapping[key]
            if not isinstance(value, str) or not os.path.isabs(value) or not os.path.isfile(value):
                continue
            try:
                content = Path(value).read_bytes()
            except OSError as e:
                raise InputError(f"{value}: cannot read ({e.strerror}), named by {base.path}") from None
            digest = hashlib.sha256(content).hexdigest()
            files[digest] = content
            mapping[key] = f"{FILE_REFERENCE}{digest}/{Path(value).name}"
    config_json = config.model_dump_json()
    identity = hashlib.sha256((config_json + repr(base.data if base else None)).encode())  # files by their digests
    return Bundle(config_json, base, files, identity.hexdigest())


def cache_dir() -> Path:
    """Where a worker keeps the files of the bundles it unpacked."""
    if os.environ.get("COSIM_CACHE"):
        return Path(os.environ["COSIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cosim" / "files"


def _stored(cache: Path, digest: str, name: str, content: bytes) -> Path:
    """The cached file of `content`, written (atomically) unless a file of that content is there."""
    target = cache / digest / name
    if target.is_file() and hashlib.sha256(target.read_bytes()).hexdigest() == digest:
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=target.parent)
    with os.fdopen(fd, "wb") as stream:
        stream.write(content)
    os.replace(tmp, target)
    return target


def unpack(bundle: Bundle, cache: Path | None = None) -> tuple[OptimizeConfig, BaseRun | None]:
    """The problem and its base run with every file reference turned into a path in the cache."""
    config = OptimizeConfig.model_validate_json(bundle.config_json)
    if bundle.base is None:
        return config, None
    cache = cache or cache_dir()
    base = BaseRun(copy.deepcopy(bundle.base.data), dict(bundle.base.origins), bundle.base.path)
    for mapping, key in _file_values(base.data):
        value = mapping[key]
        if isinstance(value, str) and value.startswith(FILE_REFERENCE):
            digest, _, name = value[len(FILE_REFERENCE):].partition("/")
            mapping[key] = str(_stored(cache, digest, name, bundle.files[digest]))
    return config, base

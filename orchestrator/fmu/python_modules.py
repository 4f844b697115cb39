"""The Python modules a pythonfmu FMU carries in its `resources/` folder.

pythonfmu runs an FMU's Python code in the interpreter of the process that loads it, importing the
FMU's modules by name; Python imports a name once per process. Two FMUs that carry different
versions of one module therefore cannot run in one process: the second would run the first's code.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from orchestrator.fmu.archive import UnpackedFmu

PYTHONFMU_MARKER = "slavemodule.txt"  # resources/slavemodule.txt names the module pythonfmu starts


def python_modules(fmu: UnpackedFmu) -> dict[str, str]:
    """Top-level module or package name -> SHA-256 of its files, for an FMU that pythonfmu hosts;
    {} for any other."""
    resources = fmu.directory / "resources"
    if not (resources / PYTHONFMU_MARKER).is_file():
        return {}
    modules = {}
    for entry in sorted(resources.iterdir()):
        if entry.is_symlink():
            continue
        if entry.is_file() and entry.suffix == ".py":
            modules[entry.stem] = _digest([entry], resources)
        elif entry.is_dir() and (entry / "__init__.py").is_file():
            modules[entry.name] = _digest(sorted(p for p in entry.rglob("*.py") if p.is_file()), resources)
    return modules


def _digest(files: list[Path], root: Path) -> str:
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()

"""Compile a small C helper of this package once (keyed by a hash of its source) and load it."""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

from orchestrator.errors import BuildError
from orchestrator.fmu.binaries import find_compiler, shared_library_suffix
from orchestrator.paths import fmu_src_dir, project_root

_loaded: dict[Path, ctypes.CDLL] = {}


def helper_path(source: Path) -> Path:
    digest = hashlib.sha256(source.read_bytes()).hexdigest()[:12]
    return project_root() / "build" / "native" / f"{source.stem}_{digest}{shared_library_suffix()}"


def compile_helper(source: Path) -> Path:
    """The compiled library of `source` (built now unless this exact source was built before)."""
    target = helper_path(source)
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{source.stem}.", suffix=shared_library_suffix(), dir=target.parent)
    os.close(fd)
    command = [find_compiler(), "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-shared", "-fvisibility=hidden",
               f"-I{fmu_src_dir() / 'common' / 'fmi2'}", "-o", tmp, str(source), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        Path(tmp).unlink(missing_ok=True)
        raise BuildError(f"compiling {source.name} failed:\n{result.stderr.strip()}")
    os.replace(tmp, target)
    return target


def load_helper(source: Path) -> ctypes.CDLL:
    """Compile if needed and load (once per process)."""
    path = compile_helper(source)
    if path not in _loaded:
        _loaded[path] = ctypes.CDLL(str(path))
    return _loaded[path]

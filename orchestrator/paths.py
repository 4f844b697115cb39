"""Where the project's folders are: the source checkout the package was installed from (editable
install), else the current directory."""

from __future__ import annotations

import errno
import os
from pathlib import Path


def absolute(path: Path) -> Path:
    """`path` made absolute with its links resolved, or, where they cannot be (a loop of symbolic
    links), made absolute as written: the check of the file then names what is wrong with it."""
    try:
        return path.resolve()
    except (RuntimeError, OSError):
        return Path(os.path.abspath(path))


def why_missing(path: Path) -> str:
    """Why `path` names no file: 'not found', 'a symbolic link to nothing' or 'a loop of symbolic
    links' (in it or on the way to it)."""
    try:
        os.stat(path)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "a loop of symbolic links"
        if path.is_symlink():
            return "a symbolic link to nothing"
    return "not found"


def project_root() -> Path:
    """The folder holding `fmu_src/` and `configs/`."""
    here = Path(__file__).resolve().parents[1]
    if (here / "fmu_src").is_dir():
        return here
    return Path.cwd()


def fmu_src_dir() -> Path:
    return project_root() / "fmu_src"


def fmu_out_dir() -> Path:
    return project_root() / "fmus"


def configs_dir() -> Path:
    return project_root() / "configs"

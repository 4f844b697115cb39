"""Where the project's folders are: the source checkout the package was installed from (editable
install), else the current directory."""

from __future__ import annotations

from pathlib import Path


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

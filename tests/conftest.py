"""Shared fixtures: the FMUs are built once per test session (an up-to-date build is a no-op)."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.fmu.build import build_all


@pytest.fixture(scope="session")
def fmus() -> dict[str, Path]:
    """name -> path of every FMU built from fmu_src/."""
    return {result.name: result.path for result in build_all()}

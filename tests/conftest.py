"""Shared fixtures: the FMUs are built once per test session (an up-to-date build is a no-op)."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.fmu.build import build_all
from orchestrator.study.linear_resources import build_project
from tests.fixture_paths import FIXTURE_FMU_SRC, FIXTURE_FMUS, TEST_BUILD


@pytest.fixture(scope="session")
def fmus() -> dict[str, Path]:
    """name -> path of every FMU: the product's, built from fmu_src/ into fmus/, and the test
    fixtures', built from tests/fixtures/fmu_src/ into build/tests/fmus/."""
    product = build_project()
    fixtures = build_all(src_dir=FIXTURE_FMU_SRC, out_dir=FIXTURE_FMUS, work_dir=TEST_BUILD)
    return {result.name: result.path for result in [*product, *fixtures]}

"""Where the tests' fixtures are: FMU sources and run configs under tests/fixtures/ (not part of the
product: a user's `cosim build` does not build them), and the folder the test session builds the
fixture FMUs into (the fixture configs name them there)."""

from __future__ import annotations

from pathlib import Path

from orchestrator.paths import project_root

FIXTURES = Path(__file__).resolve().parent / "fixtures"
FIXTURE_FMU_SRC = FIXTURES / "fmu_src"
FIXTURE_CONFIGS = FIXTURES / "configs"
TEST_BUILD = project_root() / "build" / "tests"
FIXTURE_FMUS = TEST_BUILD / "fmus"

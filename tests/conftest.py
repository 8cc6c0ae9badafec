"""Shared fixtures: the built FMUs (built on demand, so tests run on a fresh clone)."""

import pytest

from harness import build


@pytest.fixture(scope="session")
def fmu_dir():
    """fmus/ with every FMU of the project built and current."""
    build.build_all(out=lambda *_: None)
    return build.FMU_DIR

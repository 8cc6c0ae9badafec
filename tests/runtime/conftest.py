"""Fixtures of the FMU runtime tests that run one test on the built FMUs of both FMI versions."""

import pytest


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def version(request):
    """The FMI major version of the FMUs under test: 2, 3."""
    return request.param


@pytest.fixture
def dirs(fmu_dir, fmu3_dir):
    """The folders of the built FMUs by FMI major version."""
    return {2: fmu_dir, 3: fmu3_dir}

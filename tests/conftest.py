"""Shared fixtures: the built FMUs (built on demand, so tests run on a fresh clone)."""

import pytest

from harness.fmus import build


@pytest.fixture(scope="session")
def fmu_dir():
    """fmus/ with every FMU of the project built and current, and the test arms' (support.chain_tables)."""
    from support import chain_tables

    build.build_all(out=lambda *_: None)
    chain_tables.build_arms(("2.0",))
    return build.fmu_dir()


@pytest.fixture(scope="session")
def fmu3_dir():
    """fmus/fmi3/ with every FMU of the project built as an FMI 3.0 FMU and current, and the test arms'."""
    from support import chain_tables

    build.build_all(out=lambda *_: None, versions=("3.0",))
    chain_tables.build_arms(("3.0",))
    return build.fmu_dir("3.0")


@pytest.fixture(scope="session")
def dirs(fmu_dir, fmu3_dir):
    """The folders of the built FMUs by FMI major version: {2: fmus/, 3: fmus/fmi3/}."""
    return {2: fmu_dir, 3: fmu3_dir}


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def version(request):
    """The FMI major version of the FMUs under test, for a test run on both: 2, 3."""
    return request.param


_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    # Where the FMUs keep pythonfmu's own libraries (a build without a C compiler), leave past
    # their exit-time double free, which can abort a finished session with exit code 134
    # (harness.fmus.process.pythonfmu_binaries_loaded says why); otherwise end as any session.
    from harness.fmus.process import exit_process, pythonfmu_binaries_loaded

    if "status" in _EXIT and pythonfmu_binaries_loaded():
        exit_process(_EXIT["status"])

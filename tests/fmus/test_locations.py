"""Where the build writes: the FMU folder (build --out > $ARMCOSIM_FMUS > a checkout's fmus/ > ./fmus/),
the native loop's folder, and the one-line refusals. The package installed from a wheel:
test_build_install.py."""

from pathlib import Path

import pytest

from harness.fmus import build, fmu_binary, locations
from harness.cosim import native


def _other_project(path):
    path.mkdir()
    (path / "pyproject.toml").write_text('[project]\nname = "something-else"\n')
    return path


def test_the_order_is_out_then_the_variable_then_a_checkout_then_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    checkout, installed = locations.ROOT, tmp_path / "site-packages"
    installed.mkdir()
    env = {locations.ENV: "from-env"}
    assert locations.resolve("given", env, checkout) == tmp_path / "given"          # --out first, made absolute
    assert locations.resolve(None, env, checkout) == tmp_path / "from-env"          # then the variable
    assert locations.resolve(None, {}, checkout) == checkout / "fmus"               # then a checkout's own fmus/
    assert locations.resolve(None, {}, installed) == tmp_path / "fmus"              # else here, not site-packages
    assert locations.resolve(None, {locations.ENV: ""}, installed) == tmp_path / "fmus"
    assert locations.resolve("~/x", {}, installed) == Path.home() / "x"


def test_a_checkout_is_this_projects_pyproject_beside_the_packages(tmp_path):
    assert locations.is_checkout() and locations.is_checkout(build.ROOT)
    assert not locations.is_checkout(tmp_path)
    assert not locations.is_checkout(_other_project(tmp_path / "other"))


@pytest.fixture
def unresolved(monkeypatch):
    """This process's FMU folder resolved afresh, without $ARMCOSIM_FMUS."""
    monkeypatch.setattr(locations, "_output", None)
    monkeypatch.delenv(locations.ENV, raising=False)


def test_this_checkout_builds_into_its_fmus_and_build_native(unresolved):
    assert build.fmu_dir() == locations.ROOT / "fmus" and build.fmu_dir("3.0") == locations.ROOT / "fmus" / "fmi3"
    assert locations.native_dir() == locations.ROOT / "build" / "native"
    assert fmu_binary.cache_dir() == locations.ROOT / "build" / "fmu-binary"
    assert native.library_path(locations.native_dir()).parent == locations.native_dir()


def test_a_chosen_folder_holds_every_fmu_and_the_native_loop(tmp_path, monkeypatch, unresolved):
    monkeypatch.setenv(locations.ENV, str(tmp_path / "env"))
    assert locations.output_root() == tmp_path / "env"
    monkeypatch.delenv(locations.ENV)
    assert locations.output_root() == tmp_path / "env"          # resolved once per process
    assert locations.use_output(tmp_path / "chosen") == tmp_path / "chosen"
    spec = build.SPECS[0]
    assert spec.path_for("2.0") == tmp_path / "chosen" / (spec.identifier + ".fmu")
    assert spec.path_for("3.0") == tmp_path / "chosen" / "fmi3" / (spec.identifier + ".fmu")
    assert native.library_path(locations.native_dir()).parent == tmp_path / "chosen" / "build" / "native"
    assert fmu_binary.cache_dir() == tmp_path / "chosen" / "build" / "fmu-binary"
    assert locations.child_env()[locations.ENV] == str(tmp_path / "chosen")
    assert locations.missing("no FMUs in X") == (
        "no FMUs in X: run `python -m harness build --out %s`, or set ARMCOSIM_FMUS to the folder the FMUs were "
        "built into" % (tmp_path / "chosen"))


def test_a_checkout_is_told_to_build(unresolved):
    assert locations.missing("Pid.fmu is missing") == "Pid.fmu is missing: run `python -m harness build`"


def test_a_folder_that_cannot_be_written_is_one_line_naming_it(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    monkeypatch.setattr(locations, "_output", tmp_path / "file" / "fmus")
    with pytest.raises(locations.LocationError, match=r"^cannot write the FMUs to %s \(Not a directory\): give a "
                                                      r"folder you can write, `python -m harness build --out DIR`"
                                                      % (tmp_path / "file" / "fmus")):
        locations.writable()
    monkeypatch.setattr(locations, "_output", tmp_path / "new" / "fmus")
    assert locations.writable() == tmp_path / "new" / "fmus" and not list((tmp_path / "new" / "fmus").iterdir())


def test_paths_are_shown_from_here_else_from_the_sources(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert locations.shown(tmp_path / "fmus" / "Pid.fmu") == "fmus/Pid.fmu"
    assert locations.shown(locations.ROOT / "fmus" / "Pid.fmu") == "fmus/Pid.fmu"
    assert locations.shown("/elsewhere/Pid.fmu") == "/elsewhere/Pid.fmu"

"""The FMUs' binaries (harness.fmus.fmu_binary): the loader's exports and its independence of libpython, the
FMI 3.0 patch, the build without a compiler, and an FMU that is current only with today's binaries."""

import shutil
import subprocess
import sys
import zipfile

import pytest

from harness.fmus import build, fmu_binary
from harness.fmus.fmu_binary import fmi3_patch

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the loader is built on Linux only")
NM = shutil.which("nm")


def _symbols(path, *flags):
    done = subprocess.run([NM, "-D", *flags, str(path)], capture_output=True, text=True, check=True)
    return {line.split()[-1] for line in done.stdout.splitlines() if line.strip()}


@pytest.fixture(scope="module")
def binaries():
    out = {fmi: fmu_binary.prepare(fmi) for fmi in build.FMI_VERSIONS}
    if not all(b.usable and b.wrapper for b in out.values()):
        pytest.skip("no C/C++ compiler here: %s" % "; ".join(b.problem for b in out.values()))
    return out


@pytest.mark.skipif(NM is None, reason="binutils' nm is not installed")
@pytest.mark.parametrize("fmi", build.FMI_VERSIONS)
def test_the_loader_exports_what_pythonfmus_library_exports_and_needs_no_python(binaries, fmi):
    from harness.bench.loader import _pythonfmu_library

    theirs = {s for s in _symbols(_pythonfmu_library(fmi), "--defined-only") if s.startswith("fmi")}
    ours = _symbols(binaries[fmi].loader, "--defined-only")
    assert {s for s in ours if s.startswith("fmi")} == theirs
    assert not [s for s in ours if not s.startswith("fmi") and not s.startswith("_")], ours
    undefined = _symbols(binaries[fmi].loader, "--undefined-only")
    assert not [s for s in undefined if s.startswith(("Py", "_Py"))], undefined
    wrapper = _symbols(binaries[fmi].wrapper, "--defined-only")
    assert theirs <= wrapper


def test_the_forwarders_cover_every_function_of_the_standard():
    assert len(fmu_binary.function_types("2.0")) == 34 - 3      # less what the loader answers itself
    assert len(fmu_binary.function_types("3.0")) == 75 - 4


@pytest.mark.parametrize("declaration, named", [
    ("fmi2Component c", "fmi2Component a0"),
    ("const fmi2ValueReference vr[]", "const fmi2ValueReference a0[]"),
    ("fmi2Byte[]", "fmi2Byte a0[]"),
    ("fmi3Boolean* terminateSimulation", "fmi3Boolean* a0"),
    ("const fmi2CallbackFunctions* functions", "const fmi2CallbackFunctions* a0"),
    ("size_t", "size_t a0"),
])
def test_a_parameter_gets_the_forwarders_name(declaration, named):
    assert fmu_binary._named(declaration, 0) == named


def test_every_change_of_the_fmi3_patch_fits_the_shipped_sources_once(tmp_path):
    src = fmi3_patch.source_dir()
    if src is None:
        pytest.skip("pythonfmu3 ships no sources here")
    tree = fmi3_patch.patched_copy(src, tmp_path / "src")
    for rel, old, new in fmi3_patch.CHANGES:
        assert new in (tree / rel).read_text() and (old not in (tree / rel).read_text() or old in new)
    altered = tmp_path / "altered"
    shutil.copytree(src, altered)
    cpp = altered / "pythonfmu" / "PySlaveInstance.cpp"
    cpp.write_text(cpp.read_text().replace("std::shared_ptr<pythonfmu::PyState> pyState{};", "/* another */"))
    with pytest.raises(ValueError, match="not the one this build mends"):
        fmi3_patch.patched_copy(altered, tmp_path / "again")


def test_without_a_compiler_the_build_says_so_and_keeps_pythonfmus_binary(monkeypatch, tmp_path):
    from harness.bench.loader import _pythonfmu_library

    monkeypatch.setattr(fmu_binary, "c_compiler", lambda: None)
    for fmi in build.FMI_VERSIONS:
        b = fmu_binary.prepare(fmi, tmp_path / "cache")
        assert not b.usable and "no C compiler" in b.problem and "\n" not in b.problem
        spec = next(s for s in build.SPECS if s.identifier == "Sfc")
        path = build.build_one(spec, tmp_path / fmi, fmi=fmi, binaries=b)
        with zipfile.ZipFile(path) as z:
            binary = fmu_binary.binary_names(z.namelist(), "Sfc")
            assert len(binary) == 1 and z.read(binary[0]) == _pythonfmu_library(fmi).read_bytes()
            assert not [n for n in z.namelist() if n.endswith(fmu_binary.WRAPPER_SUFFIX)]
    out = []
    monkeypatch.setattr(build, "available_specs", lambda: [])
    build.build_all(out=out.append, versions=build.FMI_VERSIONS)
    assert [line for line in out if line.startswith("FMI ")] == [
        "FMI %s binaries: %s" % (fmi, fmu_binary.prepare(fmi, tmp_path / "cache").problem)
        for fmi in build.FMI_VERSIONS]


def test_an_fmu_is_current_only_with_todays_loader_and_wrapper(binaries, fmu_dir, tmp_path):
    spec = next(s for s in build.SPECS if s.identifier == "Manipulator")
    for fmi in build.FMI_VERSIONS:
        path = spec.path_for(fmi)
        assert fmu_binary.installed(path, spec.identifier, binaries[fmi])
        stale = tmp_path / ("%s.fmu" % fmi)
        with zipfile.ZipFile(path) as z, zipfile.ZipFile(stale, "w") as out:
            target = fmu_binary.binary_names(z.namelist(), spec.identifier)[0]
            for info in z.infolist():
                out.writestr(info, b"an older loader" if info.filename == target else z.read(info))
        assert not fmu_binary.installed(stale, spec.identifier, binaries[fmi])

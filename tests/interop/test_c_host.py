"""The FMUs in a plain C host (harness/fmus/fmu_binary/fmi_host.c): nothing preloaded, no PYTHONHOME, no
python3 on PATH, nothing in the environment at all.

Every FMU of both versions steps in a closed loop equal to the harness's Gauss-Seidel run bit for bit; the
plant equals the physics module; rerun, dlclose and dlopen, two copies from two extractions and both FMI
versions side by side give the same results; a model that cannot be imported, and a loader that finds no
libpython, give NULL from the instantiate call and a logged line; and under valgrind a run, a rerun, an
unload and a reload and a normal exit make no invalid memory access.
"""

import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from harness.fmus import fmu_binary
from harness.interop import c_host
from plant_fmu import physics

START = dict(theta1_0=0.3, theta2_0=0.5, omega1_0=0.2, omega2_0=-0.4, max_step=2.5e-4)
TORQUE = dict(tau1=0.5, tau2=-0.2)
OUTPUTS = ("x", "y", "theta1", "theta2", "omega1", "omega2")


@pytest.fixture(scope="module")
def host():
    if not sys.platform.startswith("linux"):
        pytest.skip("the loader is built on Linux only")
    path = c_host.host()
    if path is None:
        pytest.skip("no C compiler: the C host cannot be built")
    return path


def run_host(host, args, tmp_path, wrap=()):
    return subprocess.run([*wrap, str(host), *args], capture_output=True, text=True, timeout=600,
                          env=c_host.bare_environment(tmp_path), cwd=tmp_path)


def lines_of(stdout):
    """{run number: [rows of floats]} of the host's output."""
    runs, current = {}, None
    for line in stdout.splitlines():
        if line.startswith("run "):
            current = runs.setdefault(int(line.split()[1]), [])
        else:
            current.append([float(v) for v in line.split()])
    return runs


def plant_args(fmu, tmp_path, name, n=1000, h=1e-3, index=0):
    f = c_host.Extracted(fmu, tmp_path / name)
    args = []
    for var, value in START.items():
        args += f.setting(index, var, value)
    for var, value in TORQUE.items():
        args += ["-I", "%d:%d=%r" % (index, f.variables[var].valueReference, value)]
    for var in OUTPUTS:
        args += ["-O", "%d:%d" % (index, f.variables[var].valueReference)]
    return args, [str(f.library), f.resources, f.token], f


def physics_rows(n=1000, h=1e-3):
    p = physics.ArmParams()
    state = tuple(START[k] for k in ("theta1_0", "theta2_0", "omega1_0", "omega2_0"))
    rows = []
    for k in range(n + 1):
        if k:
            state, failure = physics.integrate(p, state, TORQUE["tau1"], TORQUE["tau2"], 0.0, 0.0, h,
                                               START["max_step"])
            assert failure is None
        rows.append((*physics.tcp_xy(p, state[0], state[1]), *state))
    return rows


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("name, sets", c_host.LOOPS, ids=[" ".join((n,) + s) for n, s in c_host.LOOPS])
def test_every_fmu_in_a_loop_in_the_c_host_equals_the_harness(host, fmu_dir, fmi, name, sets):
    diagram = c_host.loop_diagram(name, sets, fmi)
    fmus, worst, exact = c_host.compare(diagram, host)
    assert exact, "%s: |C host - harness| up to %.3g" % (diagram.name, worst)


def test_the_loops_hold_every_fmu(fmu_dir):
    from harness.fmus import build

    held = {c.path.name for n, s in c_host.LOOPS for c in c_host.loop_diagram(n, s, 2).components
            if build.ARMS_SUBDIR not in c.path.parts}   # an arm's own FMUs: c_host.arm_diagrams' loops
    assert held == {spec.identifier + ".fmu" for spec in build.available_specs()}


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_plant_steps_like_the_physics_module(host, fmu_dir, fmi, tmp_path):
    fmu = fmu_dir / "Manipulator.fmu" if fmi == 2 else fmu_dir / "fmi3" / "Manipulator.fmu"
    args, spec, _ = plant_args(fmu, tmp_path, "plant")
    done = run_host(host, [*args, "1000", "1e-3", *spec], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "[fmu]" not in done.stderr, done.stderr
    rows = lines_of(done.stdout)[0]
    got = np.array([r[3:] for r in rows])
    want = np.array(physics_rows())
    assert np.array_equal(got, want), np.max(np.abs(got - want))
    assert abs(want[-1, 2] - want[0, 2]) > 0.5     # the arm swung a long way in the 1 s


def test_rerun_unload_reload_copies_and_both_versions_side_by_side(host, fmu_dir, tmp_path):
    """Plant FMI 2.0 from two extractions (two copies of the library, each its own static state) and the plant
    FMI 3.0, three runs in one process with dlclose and dlopen between: every run, every copy the same."""
    a, spec_a, _ = plant_args(fmu_dir / "Manipulator.fmu", tmp_path, "a", index=0)
    b, spec_b, _ = plant_args(fmu_dir / "Manipulator.fmu", tmp_path, "b", index=1)
    c, spec_c, _ = plant_args(fmu_dir / "fmi3" / "Manipulator.fmu", tmp_path, "c", index=2)
    done = run_host(host, [*a, *b, *c, "-r", "3", "-u", "200", "1e-3", *spec_a, *spec_b, *spec_c], tmp_path)
    assert done.returncode == 0, done.stderr
    runs = lines_of(done.stdout)
    assert sorted(runs) == [0, 1, 2]
    want = np.array(physics_rows(200))
    for r in runs.values():
        got = np.array(r)[:, 3:]
        for copy in range(3):
            assert np.array_equal(got[:, 6 * copy:6 * copy + 6], want)


def test_a_loop_reruns_after_unloading(host, fmu_dir, tmp_path):
    diagram = c_host.loop_diagram("thesis/tracking/ideal/cv_smc", (), 2)
    once, _ = c_host.run(diagram, host)
    again, _ = c_host.run(diagram, host, extra=("-r", "3", "-u"))
    n = len(once["time"])
    for key, column in once.items():
        if key != "status":
            assert np.array_equal(np.tile(column, 3), again[key]), key
    assert len(again["time"]) == 3 * n


def broken_copy(fmu, folder, module_text):
    """The FMU with its slave module replaced by `module_text`: a model that cannot be imported."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
        name = z.read("resources/slavemodule.txt").decode().strip()
    (folder / "resources" / (name + ".py")).write_text(module_text)
    return folder


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_model_that_cannot_be_imported_gives_null_and_the_python_error(host, fmu_dir, fmi, tmp_path):
    fmu = fmu_dir / "Manipulator.fmu" if fmi == 2 else fmu_dir / "fmi3" / "Manipulator.fmu"
    f = c_host.Extracted(fmu, tmp_path / "ok")
    broken_copy(fmu, tmp_path / "ok", "import a_module_that_is_not_there\n")
    done = run_host(host, ["10", "1e-3", str(f.library), f.resources, f.token], tmp_path)
    assert done.returncode == 1, (done.returncode, done.stderr)
    assert "did not instantiate" in done.stderr, done.stderr
    logged = [line for line in done.stderr.splitlines() if line.startswith("[fmu]")]
    assert len(logged) == 1, done.stderr
    assert "status 4" in logged[0] and "ModuleNotFoundError" in logged[0], logged
    assert "a_module_that_is_not_there" in logged[0], logged
    print("FMI %d.0: fmi%sInstantiate%s returned NULL; logged: %s" % (fmi, fmi, "" if fmi == 2 else "CoSimulation",
                                                                     logged[0]))


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_without_a_shared_libpython_the_instantiate_call_says_so(host, fmu_dir, fmi, tmp_path):
    """A loader built for a Python without a shared library, in a process that has none: NULL, one line."""
    facts = fmu_binary.PythonFacts.of_this_python()
    facts = fmu_binary.PythonFacts(library="", soname="", home=facts.home, version=facts.version,
                                   include=facts.include)
    loader, problem = fmu_binary._compile_loader(fmi, facts, fmu_binary.c_compiler(), tmp_path / "cache")
    assert loader is not None, problem
    fmu = fmu_dir / ("Manipulator.fmu" if fmi == "2.0" else "fmi3/Manipulator.fmu")
    f = c_host.Extracted(fmu, tmp_path / "x")
    shutil.copyfile(loader, f.library)
    done = run_host(host, ["10", "1e-3", str(f.library), f.resources, f.token], tmp_path)
    assert done.returncode == 1, done.stderr
    logged = [line for line in done.stderr.splitlines() if line.startswith("[fmu]")]
    assert len(logged) == 1 and "no shared libpython could be loaded" in logged[0], done.stderr
    assert fmu_binary.ENV_LIBPYTHON in logged[0], logged


def test_valgrind_finds_no_invalid_access_through_run_rerun_unload_and_exit(host, fmu_dir, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed")
    a, spec_a, _ = plant_args(fmu_dir / "Manipulator.fmu", tmp_path, "a", index=0)
    b, spec_b, _ = plant_args(fmu_dir / "fmi3" / "Manipulator.fmu", tmp_path, "b", index=1)
    env = dict(c_host.bare_environment(tmp_path), PYTHONMALLOC="malloc")
    done = subprocess.run([valgrind, "--error-exitcode=0", str(host), *a, *b, "-r", "2", "-u", "-e", "20", "1e-3",
                           *spec_a, *spec_b], capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    kinds = re.findall(r"^==\d+== (Invalid (?:read|write|free)[^\n]*|Mismatched free[^\n]*)", done.stderr, re.M)
    assert kinds == [], "\n".join(kinds[:10])
    assert len(lines_of(done.stdout)) == 2


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_arm_fmus_in_a_loop_in_the_c_host_equal_the_harness(host, fmu_dir, fmi):
    from harness.fmus import build
    from support import chain_tables

    folders = set()
    for table in (chain_tables.ur5(), chain_tables.seven()):
        build.build_arm(table, out=lambda *_: None)
        folders.add(build.arm_folder(table))
    diagrams = [d for d in c_host.arm_diagrams(fmi) if d.name.split(" ")[0].rsplit("/", 1)[0] in folders]
    assert len(diagrams) == 4       # each table's two controllers, each with its plant
    for diagram in diagrams:
        fmus, worst, exact = c_host.compare(diagram, host)
        assert exact, "%s: |C host - harness| up to %.3g" % (diagram.name, worst)

"""The plant FMU in a non-Python host: a minimal C program, compiled here with gcc.

tests/c_host/fmi2_host.c dlopens the FMU's binaries/linux64 library, instantiates
it, sets parameters by value reference, holds constant torques and makes 1000
fmi2DoStep calls of 1 ms, printing the outputs after each. Every step must match
an independent integration by plant_fmu.physics in this process.

A pythonfmu binary embeds CPython but has no DT_NEEDED entry for libpython (its
Py* symbols are undefined), and CPython's extension modules (math, ...) expect the
interpreter's symbols in the global scope: a non-Python host must load libpython
RTLD_GLOBAL first. The host does that itself (-l); LD_PRELOAD is the alternative.
The libpython is the running interpreter's (sysconfig), and PYTHONHOME is set to
its prefix: an embedded CPython otherwise finds its stdlib from the first
`python3` on PATH, which need not be the interpreter the library belongs to.
"""

import math
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from plant_fmu import physics

SOURCE = Path(__file__).parent / "c_host" / "fmi2_host.c"
OUTPUTS = ("x", "y", "theta1", "theta2", "omega1", "omega2")
START = dict(theta1_0=0.3, theta2_0=0.5, omega1_0=0.2, omega2_0=-0.4, max_step=2.5e-4)
TORQUE = dict(tau1=0.5, tau2=-0.2)
H, N = 1e-3, 1000
TOL = 1e-12


def shared_libpython():
    """The running interpreter's shared libpython (a venv's is its base's), or skip."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python (%s) is built without a shared libpython (Py_ENABLE_SHARED = 0): "
                    "a non-Python host has no libpython to load" % sys.executable)
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    names = [sysconfig.get_config_var(k) for k in ("INSTSONAME", "LDLIBRARY")]
    for name in filter(None, names):
        path = Path(libdir) / name
        if path.is_file() and ".so" in name:
            return path
    pytest.skip("no shared libpython found for %s (looked for %s in %s)"
                % (sys.executable, " / ".join(filter(None, names)), libdir))


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """The compiled C host."""
    if not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")):
        pytest.skip("the FMUs ship binaries/linux64 only for Linux x86_64 here")
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found on PATH: cannot compile the C host")
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    cmd = [gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-o", str(exe), str(SOURCE), "-ldl"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, "%s\n%s" % (" ".join(cmd), done.stderr)
    assert "warning" not in done.stderr, done.stderr
    return exe


@pytest.fixture(scope="module")
def plant(fmu_dir, tmp_path_factory):
    """The extracted plant FMU: library path, resource URI, GUID and value references."""
    root = tmp_path_factory.mktemp("Manipulator")
    with zipfile.ZipFile(fmu_dir / "Manipulator.fmu") as z:
        z.extractall(root)
    md = ET.parse(root / "modelDescription.xml").getroot()
    ident = md.find("CoSimulation").get("modelIdentifier")
    vr = {v.get("name"): int(v.get("valueReference")) for v in md.iter("ScalarVariable")}
    lib = root / "binaries" / "linux64" / (ident + ".so")
    assert lib.is_file(), sorted(p.name for p in (root / "binaries").rglob("*"))
    return dict(lib=lib, resources=(root / "resources").as_uri(), guid=md.get("guid"), vr=vr)


def host_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "FMI2_HOST_LIBPYTHON")}
    # the stdlib of the interpreter whose libpython is loaded, whatever python3 PATH finds
    env["PYTHONHOME"] = (sys.base_prefix if sys.base_prefix == sys.base_exec_prefix
                         else sys.base_prefix + os.pathsep + sys.base_exec_prefix)
    env.update(extra)
    return env


def run_host(host, plant, options, env):
    vr = plant["vr"]
    args = [str(host), *options]
    for name, value in START.items():
        args += ["-P", "%d=%r" % (vr[name], value)]
    for name, value in TORQUE.items():
        args += ["-I", "%d=%r" % (vr[name], value)]
    for name in OUTPUTS:
        args += ["-O", str(vr[name])]
    args += [str(plant["lib"]), plant["resources"], plant["guid"], str(N), repr(H)]
    return subprocess.run(args, capture_output=True, text=True, timeout=60, env=env)


def reference():
    """States and TCP after initialization and after each step, by the physics module."""
    p = physics.ArmParams()
    state = tuple(START[k] for k in ("theta1_0", "theta2_0", "omega1_0", "omega2_0"))
    rows = []
    for k in range(N + 1):
        if k:
            state, failure = physics.integrate(p, state, TORQUE["tau1"], TORQUE["tau2"], 0.0, 0.0,
                                               H, START["max_step"])
            assert failure is None
        rows.append((*physics.tcp_xy(p, state[0], state[1]), *state))
    return rows


@pytest.mark.parametrize("preload, path", [
    ("dlopen", None),            # the host loads libpython itself, RTLD_NOW | RTLD_GLOBAL
    ("LD_PRELOAD", None),        # the dynamic loader does, for an unmodified host
    # with PYTHONHOME the python3 on PATH does not matter (without it, a same-version
    # python3 elsewhere, e.g. Debian's /usr/bin/python3, lends its stdlib: see docs_c_host.md)
    ("dlopen", "/usr/bin:/bin"),
], ids=["dlopen", "LD_PRELOAD", "dlopen-system-PATH"])
def test_c_host_steps_the_plant_like_the_physics_module(host, plant, preload, path):
    libpython = shared_libpython()
    env = host_env(**({"PATH": path} if path else {}))
    if preload == "dlopen":
        done = run_host(host, plant, ["-l", str(libpython)], env)
    else:
        done = run_host(host, plant, [], dict(env, LD_PRELOAD=str(libpython)))
    report = "exit %d\nstderr:\n%s" % (done.returncode, done.stderr)
    assert done.returncode == 0, report
    assert "[fmu]" not in done.stderr, report          # the FMU logged nothing: no error
    lines = done.stdout.splitlines()
    assert len(lines) == N + 1, report
    ref = reference()
    max_diff, exact = 0.0, True
    for k, (line, want) in enumerate(zip(lines, ref)):
        fields = line.split()
        assert int(fields[0]) == k and float(fields[1]) == k * H, line
        assert int(fields[2]) == 0, "fmi2DoStep %d returned %s\n%s" % (k, fields[2], report)
        got = [float(v) for v in fields[3:]]
        assert len(got) == len(OUTPUTS), line
        assert all(math.isfinite(v) for v in got), line
        max_diff = max(max_diff, *(abs(a - b) for a, b in zip(got, want)))
        exact = exact and got == list(want)
    print("C host (%s of %s, PATH %s), %d steps of %g s: max |C host - physics| = %.3g over %s%s"
          % (preload, libpython, path or "inherited", N, H, max_diff, ", ".join(OUTPUTS),
             " (bit for bit)" if exact else ""))
    assert max_diff <= TOL, max_diff
    # the trajectory is not trivial: the arm swung a long way in the 1 s
    first, last = ref[0], ref[-1]
    assert abs(last[2] - first[2]) > 0.5 and abs(last[3] - first[3]) > 0.1, (first, last)


def test_without_libpython_the_fmu_does_not_load(host, plant):
    """Why the preload is needed: the binary's Py* symbols are resolved from nowhere."""
    shared_libpython()
    done = run_host(host, plant, [], host_env())
    assert done.returncode == 3, (done.returncode, done.stderr)
    assert "undefined symbol" in done.stderr and "Py" in done.stderr, done.stderr

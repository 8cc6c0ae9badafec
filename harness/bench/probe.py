"""The thread-state probe (in `python -m harness bench --engines`): what a pythonfmu call costs from a thread
with a Python thread state and from one without (thread_probe.c, compiled with gcc at run time)."""

import ctypes
import shutil
import statistics
import subprocess
import tempfile
from ctypes import c_double, c_int, c_uint, c_void_p
from pathlib import Path

from ..fmus import build
from ..cosim.fmi import Instance

SOURCE = Path(__file__).with_name("thread_probe.c")


def thread_state_probe(n=20000, repeats=3, out=print):
    """µs per fmi2GetReal of the plant FMU from a thread with a Python thread state and from one without.

    pythonfmu takes the GIL with PyGILState_Ensure on every call; on a thread
    the interpreter has no state for (an engine's worker thread) that creates
    and, at the matching Release, destroys a thread state each time. Needs gcc
    (compiles a 20-line C helper); returns {"with": us, "without": us} or None.
    """
    gcc = shutil.which("gcc")
    plant = build.fmu_dir() / "Manipulator.fmu"
    if gcc is None or not plant.is_file():
        out("thread-state probe skipped: %s" % ("no gcc" if gcc is None else "%s not built" % plant))
        return None
    with tempfile.TemporaryDirectory(prefix="armcosim-probe-") as tmp:
        lib = Path(tmp) / "libprobe.so"
        res = subprocess.run([gcc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(SOURCE), "-lpthread"],
                             capture_output=True, text=True)
        if res.returncode != 0:
            out("thread-state probe skipped: gcc failed: %s" % res.stderr.strip()[:200])
            return None
        probe = ctypes.CDLL(str(lib))  # CDLL: the GIL is released across the call
        with Instance(plant, "probe") as inst:
            inst.initialize(0.0)
            inst.exit_initialization()
            f = ctypes.cast(inst.fmu.dll.fmi2GetReal, c_void_p)
            result = {}
            for key, name in (("with", "calls_here"), ("without", "calls_on_new_thread")):
                fn = getattr(probe, name)
                fn.restype, fn.argtypes = c_double, [c_void_p, c_void_p, c_uint, c_int]
                secs = [fn(f, inst.component, inst.vr("x"), n) for _ in range(repeats)]
                result[key] = 1e6 * statistics.median(secs) / n
    out("pythonfmu call cost, fmi2GetReal of one variable, median of %d x %d calls: %.2f us from a thread "
        "with a Python thread state, %.2f us from a new thread without one (%.1fx): the toll an engine's "
        "worker threads pay on every call" % (repeats, n, result["with"], result["without"],
                                             result["without"] / result["with"]))
    return result


__all__ = ["SOURCE", "thread_state_probe"]

"""What the FMUs' binary costs per call (`python -m harness bench --loader`).

The plant FMU, FMI 2.0 and 3.0, three ways in one process, blocks interleaved round by round: as built (the
loader forwarding to the wrapper), the wrapper alone as the FMU's binary, and pythonfmu's (pythonfmu3's)
own library as it comes. Each times a getReal of one value, a setReal of one value and a doStep (max_step
= h: one RK4 substep), in µs per call, the median over the rounds. The loader's forwarding cost is the
first minus the second; what the FMI 2.0 wrapper changes against pythonfmu's is the second minus the third.
"""

import statistics
import tempfile
import time
import zipfile
from ctypes import POINTER, c_bool, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

from ..fmus import build, fmu_binary
from ..cosim.fmi import Instance

CALLS = 2000
ROUTES = ("loader", "wrapper alone", "pythonfmu's own")


def _pythonfmu_library(fmi):
    if fmi == "2.0":
        import pythonfmu as package
        rel = "resources/binaries/linux64/libpythonfmu-export.so"
    else:
        import pythonfmu3 as package
        rel = "resources/binaries/x86_64-linux/libpythonfmu-export.so"
    return Path(package.__file__).resolve().parent / rel


def _variant(fmu, folder, route, fmi):
    """A copy of the FMU archive whose binary is the route's (the wrapper's file dropped for pythonfmu's)."""
    ident = Path(fmu).stem
    with zipfile.ZipFile(fmu) as z:
        entries = [(i, z.read(i)) for i in z.infolist()]
    names = [i.filename for i, _ in entries]
    binary = fmu_binary.binary_names(names, ident)[0]
    wrapper = binary[:-3] + fmu_binary.WRAPPER_SUFFIX
    by_name = dict((i.filename, data) for i, data in entries)
    replace = {"loader": None, "wrapper alone": by_name[wrapper],
               "pythonfmu's own": _pythonfmu_library(fmi).read_bytes()}[route]
    out = Path(folder) / ("%s-%s-%s.fmu" % (ident, fmi, ROUTES.index(route)))
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in entries:
            if route == "pythonfmu's own" and info.filename == wrapper:
                continue
            z.writestr(info, replace if (replace is not None and info.filename == binary) else data)
    return out


class _Calls:
    """One plant instance, initialized, with ready-made ctypes arguments for its three hot calls."""

    def __init__(self, path, name, fmi):
        self.inst = Instance(path, name)
        self.inst.initialize(0.0)
        self.inst.set_values({"max_step": 1e-3})
        self.inst.exit_initialization()
        comp = c_void_p(self.inst.component)
        lib = self.inst._lib
        self.v3 = fmi == "3.0"
        vr = (c_uint * 1)(self.inst.vr("theta1"))
        tau = (c_uint * 1)(self.inst.vr("tau1"))
        out, val = (c_double * 1)(), (c_double * 1)(0.1)
        n = (c_size_t(1),) if self.v3 else ()
        get = lib["fmi3GetFloat64" if self.v3 else "fmi2GetReal"]
        put = lib["fmi3SetFloat64" if self.v3 else "fmi2SetReal"]
        step = lib["fmi3DoStep" if self.v3 else "fmi2DoStep"]
        for f in (get, put, step):
            f.restype = c_int
        self.t = c_double(0.0)
        flags = (c_bool(), c_bool(), c_bool(), c_double()) if self.v3 else ()
        from ctypes import byref

        self.calls = {
            "getReal (1 value)": (get, (comp, vr, c_size_t(1), out) + n),
            "setReal (1 value)": (put, (comp, tau, c_size_t(1), val) + n),
            "doStep": (step, (comp, self.t, c_double(1e-3), (c_bool if self.v3 else c_int)(1))
                       + tuple(byref(f) for f in flags)),
        }

    def block(self, what):
        f, args = self.calls[what]
        t0 = time.perf_counter()
        if what == "doStep":
            for _ in range(CALLS):
                f(*args)
                self.t.value += 1e-3
        else:
            for _ in range(CALLS):
                f(*args)
        return (time.perf_counter() - t0) / CALLS * 1e6

    def close(self):
        self.inst.close()


def bench_loader(rounds=5, out=print):
    """Print µs per call of each route and call, FMI 2.0 and 3.0; returns {(fmi, route, call): median}."""
    results = {}
    with tempfile.TemporaryDirectory(prefix="armbench_") as tmp:
        for fmi in build.FMI_VERSIONS:
            fmu = build.fmu_dir(fmi) / "Manipulator.fmu"
            with zipfile.ZipFile(fmu) as z:
                if not any(n.endswith(fmu_binary.WRAPPER_SUFFIX) for n in z.namelist()):
                    out("FMI %s: %s has pythonfmu's binary (built without a C compiler): nothing to compare"
                        % (fmi, fmu))
                    continue
            calls = {r: _Calls(_variant(fmu, tmp, r, fmi), "bench-%s-%d" % (fmi, i), fmi)
                     for i, r in enumerate(ROUTES)}
            try:
                samples = {(r, c): [] for r in ROUTES for c in calls[ROUTES[0]].calls}
                for _ in range(rounds):
                    for c in calls[ROUTES[0]].calls:
                        for r in ROUTES:
                            samples[(r, c)].append(calls[r].block(c))
            finally:
                for c in calls.values():
                    c.close()
            out("FMI %s, Manipulator.fmu, µs per call (median of %d rounds of %d calls):" % (fmi, rounds, CALLS))
            out("  %-20s %10s %14s %16s %12s %12s" % ("call", *ROUTES, "forwarding", "wrapper vs"))
            for c in calls[ROUTES[0]].calls:
                m = [statistics.median(samples[(r, c)]) for r in ROUTES]
                for r, v in zip(ROUTES, m):
                    results[(fmi, r, c)] = v
                out("  %-20s %10.3f %14.3f %16.3f %+12.3f %+12.3f" % (c, *m, m[0] - m[1], m[1] - m[2]))
    return results

"""The master's stepping loop in C (native_loop.c): built when a C compiler is there, never required.

`python -m harness build` compiles native_loop.c with the system's C compiler
(`$CC`, else Python's own, else `cc`, `gcc`, `clang`) into
armloop-<hash of the source>.so in the folder its caller hands it (the build's
build/native/, harness.fmus.locations.native_dir; the engine reads no build
setting): a changed source is a library that is not there yet, never a stale one. Without a compiler, or if the
compile fails, the build says so in one line and the Python loop runs.

Which loop runs: `[simulation] loop` = "auto" (default: native if built),
"native" (refused in one line if not built) or "python"; the environment
variable ARMCOSIM_LOOP (same values) overrides it for the whole process.
Both loops make the same FMI calls in the same order on the same record
array, so every value is the same bit for bit (tests/cosim/test_native.py).

The library is loaded with ctypes.PyDLL: the GIL stays held while it runs,
and pythonfmu's own PyGILState_Ensure inside each FMI call finds it held.
"""

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
from ctypes import Structure, c_double, c_int64, c_uint, c_void_p
from pathlib import Path

from . import choices
from .fmi import HOT

SOURCE = Path(__file__).with_name("native_loop.c")
ENV = "ARMCOSIM_LOOP"
DONE, FAILED, END = 0, 1, 2
CFLAGS = ("-O2", "-shared", "-fPIC", "-std=c99", "-Wall", "-Werror")


class NativeError(ValueError):
    """The native loop was asked for and cannot run (one line)."""


def library_path(folder):
    """Where the library of the current source is (or would be) built in folder."""
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]
    return Path(folder) / ("armloop-%s%s" % (digest, ".dylib" if sys.platform == "darwin" else ".so"))


def compiler():
    """The C compiler to use: $CC, Python's own if it is there, else cc, gcc or clang; None if none."""
    candidates = [os.environ.get("CC"), (sysconfig.get_config_var("CC") or "").split()[:1]]
    candidates = [c if isinstance(c, str) else (c[0] if c else None) for c in candidates]
    for name in candidates + ["cc", "gcc", "clang"]:
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def build(folder, out=print, shown=str):
    """Compile the library into folder if it is not built yet; returns its path, or None (the Python loop
    runs). shown(path) is how out's lines name the path."""
    path = library_path(folder)
    if path.is_file():
        out("up to date  %s" % shown(path))
        return path
    cc = compiler()
    if cc is None:
        out("skipped     native loop: no C compiler ($CC, cc, gcc, clang); the Python loop runs")
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(".%s.%d.tmp" % (path.name, os.getpid()))
    proc = subprocess.run([cc, *CFLAGS, "-o", str(tmp), str(SOURCE)], capture_output=True, text=True)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = (proc.stderr.strip().splitlines() or ["exit %d" % proc.returncode])[0]
        out("skipped     native loop: %s failed (%s); the Python loop runs" % (Path(cc).name, first))
        return None
    os.replace(tmp, path)
    for old in path.parent.glob("armloop-*"):   # libraries of earlier sources
        if old != path:
            old.unlink(missing_ok=True)
    out("built       %s" % shown(path))
    return path


@functools.lru_cache(maxsize=None)
def _load(path):
    lib = ctypes.PyDLL(path)
    for name in ("arm_run", "arm_floor"):
        fn = getattr(lib, name)
        fn.argtypes = [c_void_p, c_int64, c_int64]
        fn.restype = ctypes.c_int
    return lib


def library(folder):
    """The library built in folder, loaded, or None if it is not built (for the current source) or folder is None."""
    if folder is None:
        return None
    path = library_path(folder)
    return _load(str(path)) if path.is_file() else None


def choose(requested="auto", folder=None):
    """The loop that runs ("native" or "python") for a scenario's `loop`, after ARMCOSIM_LOOP, with the
    library built in folder (None: none).

    NativeError if either names "native" and it is not built, or the variable has another value.
    """
    env = os.environ.get(ENV, "")
    if env and env not in choices.LOOPS:
        raise NativeError("%s = %r is not one of %s" % (ENV, env, ", ".join(choices.LOOPS)))
    wanted = env or requested
    if wanted == "python":
        return "python"
    if library(folder) is not None:
        return "native"
    if wanted == "native":
        raise NativeError("the native loop is asked for (%s) but not built for this source: run `python -m "
                          "harness build` with a C compiler, or use loop = \"python\""
                          % ("%s=native" % ENV if env else "[simulation] loop = \"native\""))
    return "python"


# --- the structures of native_loop.c ---------------------------------------------------

class _Comp(Structure):
    _fields_ = [("comp", c_void_p), ("set_real", c_void_p), ("get_real", c_void_p), ("do_step", c_void_p),
                ("version", c_int64), ("n_in", c_int64), ("in_vrs", c_void_p), ("direct", c_int64), ("in_rel", c_int64),
                ("gather", c_void_p), ("scratch", c_void_p), ("n_noisy", c_int64), ("noisy_dst", c_void_p),
                ("noisy_src", c_void_p), ("noise", c_void_p), ("n_out", c_int64), ("out_vrs", c_void_p),
                ("out_rel", c_int64), ("shift", c_int64), ("factor", c_int64), ("h", c_double), ("lead", c_int64),
                ("n_hold", c_int64), ("hold", c_void_p), ("aligned", c_int64), ("gather_align", c_void_p),
                ("noisy_align", c_void_p)]


class _Bool(Structure):
    _fields_ = [("get_bool", c_void_p), ("comp", c_void_p), ("vr", c_uint), ("column", c_int64),
                ("shift", c_int64), ("version", c_int64)]


class _Loop(Structure):
    _fields_ = [("comps", c_void_p), ("n_comps", c_int64), ("rec", c_void_p), ("n_cols", c_int64),
                ("brec", c_void_p), ("n_bools", c_int64), ("bools", c_void_p), ("logs", c_void_p),
                ("n_logs", c_int64), ("t0", c_double), ("h", c_double), ("n_steps", c_int64),
                ("decimation", c_int64), ("jacobi", c_int64), ("multirate", c_int64), ("seen", c_int64), ("fail_k", c_int64),
                ("fail_comp", c_int64), ("fail_call", c_int64), ("fail_status", c_int64)]


def _array(ctype, values):
    values = list(values)
    return (ctype * max(len(values), 1))(*values)


class Loop:
    """The C loop over a harness.cosim.plan.Stepping (whose record arrays the caller keeps alive), in the
    loaded library lib (`library`)."""

    def __init__(self, s, lib):
        wirings, rec, brec, bools, logs = s.wirings, s.rec, s.brec, s.bools, s.logs
        self.lib = lib
        keep = []   # every ctypes array the C side points into lives as long as this object

        def ptr(obj):
            keep.append(obj)
            return ctypes.addressof(obj)

        comps = (_Comp * len(wirings))()
        for c, w in zip(comps, wirings):
            c.comp, c.shift = w.comp, w.shift
            c.set_real, c.get_real, c.do_step = (w.inst.address(what) for what in ("set_real", "get_real", "do_step"))
            c.version = w.inst.version
            c.n_in, c.in_vrs, c.direct, c.in_rel = w.n_in, ptr(w.in_vrs), int(w.direct), w.in_rel or 0
            c.gather = ptr(_array(c_int64, (rel for _, rel, _ in w.gather)))
            c.gather_align = ptr(_array(c_int64, (a for _, _, a in w.gather)))
            c.scratch = ptr((c_double * max(w.n_in, 1))())
            c.n_noisy = len(w.noisy)
            c.noisy_dst = ptr(_array(c_int64, (dst for dst, _, _, _ in w.noisy)))
            c.noisy_src = ptr(_array(c_int64, (src for _, src, _, _ in w.noisy)))
            c.noisy_align = ptr(_array(c_int64, (a for _, _, _, a in w.noisy)))
            keep.extend(noise for _, _, noise, _ in w.noisy)
            c.noise = ptr(_array(c_void_p, (noise.ctypes.data for _, _, noise, _ in w.noisy)))
            c.n_out, c.out_vrs, c.out_rel = w.n_out, ptr(w.out_vrs), w.out_rel or 0
            c.factor, c.h, c.lead = w.factor, w.factor * s.h, w.lead
            c.n_hold, c.hold = len(w.hold), ptr(_array(c_int64, w.hold))
            c.aligned = int(any(a > 1 for _, _, a in w.gather) or any(a > 1 for *_, a in w.noisy))
        table = (_Bool * max(len(bools), 1))()
        for b, read in zip(table, bools):
            b.get_bool, b.comp, b.vr = read.inst.address("get_boolean"), read.inst.component, read.vr
            b.column, b.shift, b.version = read.column, read.shift, read.inst.version
        counters = _array(c_void_p, (ctypes.addressof(log.count) for log in logs))
        keep.extend(logs)
        self.state = _Loop(comps=ptr(comps), n_comps=len(wirings), rec=rec.ctypes.data, n_cols=rec.shape[1],
                           brec=brec.ctypes.data, n_bools=len(bools), bools=ptr(table), logs=ptr(counters),
                           n_logs=len(logs), t0=s.t0, h=s.h, n_steps=s.n_steps, decimation=s.decimation,
                           jacobi=int(s.jacobi), multirate=int(s.multirate), seen=sum(log.count.value for log in logs))
        self._keep = keep
        self.versions = [w.inst.version for w in wirings]
        self._arg = ctypes.addressof(self.state)

    def run(self, k_from, k_to):
        """Steps k_from .. k_to - 1: DONE, FAILED (see failure) or END (Jacobi's last row)."""
        return self.lib.arm_run(self._arg, k_from, k_to)

    def floor(self, k_from, k_to):
        """The same set / step / get calls and nothing else (bench)."""
        return self.lib.arm_floor(self._arg, k_from, k_to)

    def failure(self):
        """(step k, component index, FMI function name, status) of the failed call."""
        s = self.state
        what = ("set_real", "do_step", "get_real")[s.fail_call]
        return s.fail_k, s.fail_comp, HOT[self.versions[s.fail_comp]][what], s.fail_status


__all__ = ["NativeError", "Loop", "build", "choose", "library", "library_path", "ENV"]

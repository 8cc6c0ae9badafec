"""The floors: the FMI calls of the master's Gauss-Seidel step on plant + CV-SMC with nothing else
(no signals, no recording, no checks), timed per block of BLOCK steps.

In C: native_loop.c's arm_floor (GIL held) on the master's own Stepping. In
Python ctypes, three ways (FLOORS): ctypes.PyDLL with ready-made ctypes
arguments (as the Python loop calls), PyDLL with argtypes conversion, and
ctypes.CDLL with argtypes (as fmpy calls: the GIL released per call). The
Python floors step one row of the master's record, laid out and wired by the
master's plan of the same scenario, so every call reads and writes where the
master's would.
"""

import ctypes
import dataclasses
import time
from ctypes import POINTER, c_double, c_int, c_size_t, c_uint, c_void_p

from ..cosim import native
from ..fmus import locations
from ..core import run
from .timing import BLOCK, SCENARIO, sets_for

READY = "PyDLL, ready-made arguments"
FLOORS = (READY, "PyDLL", "CDLL")
_ARRAY_CALL = [c_void_p, POINTER(c_uint), c_size_t, c_void_p]
_SIGNATURES = (("fmi2SetReal", _ARRAY_CALL), ("fmi2GetReal", _ARRAY_CALL), ("fmi2GetBoolean", _ARRAY_CALL),
               ("fmi2DoStep", [c_void_p, c_double, c_double, c_int]))


def _stepping(master, decimation):
    """The master's Stepping of its diagram: loaded, recorded and initialized as a run is."""
    master.load()
    return master.stepping(master.plan(), decimation)


def native_floor(master, decimation=1, block=BLOCK):
    """µs per step of arm_floor (the master's FMI calls in a plain C loop, GIL held) per block of
    `block` steps, on the master's Stepping after its own initialization."""
    s = _stepping(master, decimation)
    # s keeps the record arrays the C loop points into alive
    loop = native.Loop(s, native.library(locations.native_dir()))
    out = []
    for k in range(0, s.n_steps - block + 1, block):
        t0 = time.perf_counter()
        loop.floor(k, k + block)
        out.append((time.perf_counter() - t0) / block * 1e6)
    return out


def c_floor_blocks(steps):
    """µs/step of the C floor on SCENARIO, `steps` steps, per block of BLOCK steps."""
    prepared = run.Prepared(SCENARIO, sets_for(steps))
    with prepared.master() as master:
        return native_floor(master, prepared.scenario["simulation"]["decimation"])


@dataclasses.dataclass
class _Calls:
    """One component's calls as the Python floor makes them: its functions, component and arguments."""

    set_real: object
    get_real: object
    get_boolean: object
    do_step: object
    comp: object
    in_vrs: object
    n_in: object
    in_ptr: object     # the inputs' first column in the row
    out_vrs: object
    n_out: object
    out_ptr: object    # the outputs' first column in the row


def _functions(inst, kind):
    """fmi2SetReal, fmi2GetReal, fmi2GetBoolean and fmi2DoStep of inst's library, loaded as `kind` says."""
    dll = (ctypes.CDLL if kind == "CDLL" else ctypes.PyDLL)(inst.fmu.dll._name)
    out = []
    for name, args in _SIGNATURES:
        f = dll[name]
        f.restype = c_int
        if kind != READY:
            f.argtypes = args
        out.append(f)
    return out


def _calls(s, wiring, kind):
    """The _Calls of one Wiring on row 0 of the Stepping's record: the plant's outputs too go to this
    row (one row, stepped over and over), the other offsets are the master's."""
    if not wiring.direct:
        raise ValueError("the Python floor needs %s's inputs in one run of the row" % wiring.inst.name)
    row, size = s.rec.ctypes.data, s.rec.itemsize
    out_rel = wiring.out_rel - wiring.shift * s.rec.shape[1]
    in_ptr, out_ptr = row + size * wiring.in_rel, row + size * out_rel
    comp, n_in, n_out = wiring.comp, wiring.n_in, wiring.n_out
    if kind == READY:
        comp, in_ptr, out_ptr = c_void_p(comp), c_void_p(in_ptr), c_void_p(out_ptr)
        n_in, n_out = c_size_t(n_in), c_size_t(n_out)
    return _Calls(*_functions(wiring.inst, kind), comp, wiring.in_vrs, n_in, in_ptr, wiring.out_vrs, n_out, out_ptr)


def python_floor_blocks(steps, kind):
    """µs/step of the Python ctypes floor `kind` (one of FLOORS) on SCENARIO per block of BLOCK steps."""
    prepared = run.Prepared(SCENARIO, sets_for(steps))
    with prepared.master() as master:
        s = _stepping(master, prepared.scenario["simulation"]["decimation"])
        wirings = {w.inst.name: w for w in s.wirings}
        ctrl, plant = (_calls(s, wirings[name], kind) for name in ("controller", "plant"))
        (singular,) = s.bools   # the controller's `singular`
        return _time_floor(ctrl, plant, (c_uint * 1)(singular.vr), s, kind == READY, steps // BLOCK)


def _time_floor(c, p, b_vr, s, ready, n_blocks):
    """Time n_blocks blocks of the controller's then the plant's calls and the Boolean at stored rows."""
    # Locals only in the timed loop: an attribute lookup would be part of the figure.
    c_set, c_get, c_getb, c_step, cc = c.set_real, c.get_real, c.get_boolean, c.do_step, c.comp
    c_in_vr, n_cin, c_in, c_out_vr, n_cout, c_out = c.in_vrs, c.n_in, c.in_ptr, c.out_vrs, c.n_out, c.out_ptr
    p_set, p_get, p_step, pc = p.set_real, p.get_real, p.do_step, p.comp
    p_in_vr, n_pin, p_in, p_out_vr, n_pout, p_out = p.in_vrs, p.n_in, p.in_ptr, p.out_vrs, p.n_out, p.out_ptr
    b_out = (c_int * 1)()
    dec, step = s.decimation, s.h
    if ready:
        h, t, n1, true = c_double(step), c_double(s.t0), c_size_t(1), c_int(1)
    else:
        h, t, n1, true = step, s.t0, 1, 1
    blocks = []
    k = 0
    # As the master calls them: the controller's inputs (the reference moves), its outputs, the
    # plant's torques (tau_d is constant: set once, in initialization), its outputs, and the
    # Boolean `singular` at stored rows only.
    for _ in range(n_blocks):
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            c_set(cc, c_in_vr, n_cin, c_in)
            c_step(cc, t, h, true)
            c_get(cc, c_out_vr, n_cout, c_out)
            if k % dec == 0:
                c_getb(cc, b_vr, n1, b_out)
            p_set(pc, p_in_vr, n_pin, p_in)     # tau1, tau2 from the controller's outputs in the row
            p_step(pc, t, h, true)
            p_get(pc, p_out_vr, n_pout, p_out)
            if ready:
                t.value += step
            else:
                t += h
            k += 1
        blocks.append((time.perf_counter() - t0) / BLOCK * 1e6)
    return blocks


__all__ = ["FLOORS", "READY", "c_floor_blocks", "native_floor", "python_floor_blocks"]

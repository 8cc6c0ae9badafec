"""The master's stepping loop in Python: the reference that the native loop (harness.cosim.native)
equals bit for bit, making the same FMI calls in the same order on the same record array.

A component of factor d steps at base steps k % d == 0 over d h; in the other rows its held
columns are copied from the row before, first thing in the step (docs/models.md,
"Multi-rate co-simulation")."""

from ctypes import byref, c_bool, c_double, c_int, c_size_t, c_uint, c_void_p

import numpy as np

from .fmi import HOT

CHECK_EVERY = 1000  # steps between finiteness checks of the record (and progress reports)


def _component(w, mv, addr, clock, fail, ncol, n_steps):
    """(set_inputs, step, get_outputs, shift, factor) closures of one component's Wiring.

    ctypes converts arguments through argtypes on every call; the hot calls instead
    take ready-made ctypes objects (pointers and times updated in place), through
    function pointers without argtypes. clock: (t, h) as c_double, t shared by all.
    """
    inst, n_in, in_vrs, shift = w.inst, w.n_in, w.in_vrs, w.shift
    comp = c_void_p(w.comp)
    set_real, get_real, do_step = inst.hot("set_real"), inst.hot("get_real"), inst.hot("do_step")
    names = HOT[inst.version]
    n_in_c, in_ptr, scratch = c_size_t(n_in), c_void_p(), (c_double * max(n_in, 1))()
    direct, gather = w.direct, w.gather
    in_off = addr + w.in_rel * 8 if direct else None
    noisy = [(dst, src, noise.tolist()) for dst, src, noise, _ in w.noisy]
    aligned = any(a > 1 for _, _, a in gather) or any(a > 1 for *_, a in w.noisy)
    if aligned:   # a Jacobi input read at the last common point of two non-harmonic factors
        noisy = [(dst, src, noise.tolist(), a) for dst, src, noise, a in w.noisy]
    else:
        gather = [(i, src) for i, src, _ in gather]
    n_out, out_vrs = w.n_out, w.out_vrs
    n_out_c, out_ptr = c_size_t(n_out), c_void_p()
    out_off = addr + w.out_rel * 8 if n_out else None
    # The arguments of each call, made once: the pointers in them move in place. FMI 3.0
    # passes a value count after each array and takes four out-arguments in doStep.
    v3 = inst.version == 3
    t_c, h_c = clock[0], c_double(w.factor * clock[1].value)
    lead = w.lead
    set_args = (comp, in_vrs, n_in_c, in_ptr if direct else scratch) + ((n_in_c,) if v3 else ())
    get_args = (comp, out_vrs, n_out_c, out_ptr) + ((n_out_c,) if v3 else ())
    step_args = (comp, t_c, h_c) + ((c_bool(True),) + tuple(byref(c_bool()) for _ in range(3))
                                    + (byref(c_double()),) if v3 else (c_int(1),))

    def set_inputs(k, base, t):
        if not n_in:
            return
        for dst, src, noise in noisy:
            mv[base + dst] = mv[base + src] + noise[k]
        if direct:
            in_ptr.value = in_off + base * 8
        else:
            for i, src in gather:
                scratch[i] = mv[base + src]
        st = set_real(*set_args)
        if st > 1:
            fail(inst, shift, names["set_real"], st, k, t)

    def set_aligned(k, base, t):
        if not n_in:
            return
        for dst, src, noise, a in noisy:
            mv[base + dst] = mv[base - (k % a) * ncol + src] + noise[k]
        for i, src, a in gather:
            scratch[i] = mv[base - (k % a) * ncol + src]
        st = set_real(*set_args)
        if st > 1:
            fail(inst, shift, names["set_real"], st, k, t)

    def step(k, t):
        st = do_step(*step_args)
        if st > 1:
            fail(inst, shift, names["do_step"], st, k, t)

    def get_outputs(k, base, t):
        if n_out:
            out_ptr.value = out_off + base * 8
            st = get_real(*get_args)
            if st > 1:
                fail(inst, shift, names["get_real"], st, k, t)

    def get_ahead(k, base, t):
        if k + lead <= n_steps:   # else its outputs lie past the stop time, outside the record
            get_outputs(k, base, t)

    return (set_aligned if aligned else set_inputs), step, (get_ahead if lead > 1 else get_outputs), shift, w.factor


def _holder(s, mv, ncol):
    """hold(k, base): copy, for each component not stepping at k, its held columns from row k - 1."""
    held = [(w.factor, w.hold) for w in s.wirings if w.factor > 1 and w.hold]

    def hold(k, base):
        for factor, columns in held:
            if k % factor:
                for j in columns:
                    mv[base + j] = mv[base - ncol + j]

    return hold


def _bool_reader(s):
    """read(k): every Boolean output into the Boolean record's row k + shift."""
    bval, bval3 = c_int(), c_bool()   # an fmi2Boolean is an int, an fmi3Boolean a C bool
    reads = [(b.inst.get_bool_raw, (b.inst.component, (c_uint * 1)(b.vr), 1) +
              ((byref(bval3), 1) if b.inst.version == 3 else (byref(bval),)),
              bval3 if b.inst.version == 3 else bval, b.column, b.shift)
             for b in s.bools]
    brec, n_steps = s.brec, s.n_steps

    def read(k):
        for get_bool, args, value, j, shift in reads:
            if k + shift <= n_steps and get_bool(*args) < 2:
                brec[k + shift, j] = 1 if value.value else 0

    return read if reads else None


def run(s, fail, on_progress=None):
    """Step a harness.cosim.plan.Stepping; returns the number of complete rows.

    fail(inst, shift, function, status, k, t) raises for a failed call; a block
    with a non-finite value ends the loop early (the caller pinpoints the row).
    """
    rec, n_steps, decimation = s.rec, s.n_steps, s.decimation
    ncol = rec.shape[1]
    flat = rec.reshape(-1)
    mv = memoryview(flat)   # rec is C-contiguous and outlives the loop
    clock = (c_double(s.t0), c_double(s.h))
    every = [_component(w, mv, flat.ctypes.data, clock, fail, ncol, n_steps) for w in s.wirings]
    comps = every
    hold = _holder(s, mv, ncol) if s.multirate else None
    read_bools = _bool_reader(s)
    # Booleans are read at stored rows, and also at any step in which a
    # component logged: a guard's warning marks the first guarded sample.
    logs = s.logs
    seen = sum(map(len, logs))
    log = logs[0] if len(logs) == 1 else None
    n_logged = (lambda: len(log)) if log is not None else (lambda: sum(map(len, logs)))
    t_c = clock[0]
    for k in range(n_steps + 1):
        t = s.t0 + k * s.h
        t_c.value = t
        base = k * ncol
        last = k == n_steps
        if hold is not None:
            hold(k, base)
            comps = [c for c in every if k % c[4] == 0]
        if s.jacobi:
            if last:
                break
            for set_inputs, _, _, _, _ in comps:
                set_inputs(k, base, t)
            for _, step, _, _, _ in comps:
                step(k, t)
            for _, _, get_outputs, _, _ in comps:
                get_outputs(k, base, t)
            stored = k % decimation == 0 or k == n_steps - 1
        else:
            for set_inputs, step, get_outputs, shift, _ in comps:
                if last and shift == 1:
                    continue  # a plant's state at t_N is already in the last row
                set_inputs(k, base, t)
                step(k, t)
                get_outputs(k, base, t)
            stored = k % decimation == 0 or last
        if read_bools is not None and (stored or n_logged() != seen):
            read_bools(k)
            seen = n_logged()
        if k % CHECK_EVERY == 0 and k:
            if on_progress is not None:
                on_progress(k, n_steps)
            if not np.isfinite(rec[k - CHECK_EVERY:k + 1]).all():
                return k + 1
    return n_steps + 1

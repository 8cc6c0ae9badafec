"""Run an exported SSP archive (`harness.interop.ssp`) in independent co-simulation engines.

Each `run_*` takes the archive and returns a dict of numpy arrays: "step"
(the communication point's index k, t_k = start + k h), "time" (the
engine's own time of that point, in seconds) and one array per observed
output "component.variable" (default the plant's TCP, "plant.x",
"plant.y"). The experiment (start, stop, step) is the archive's
DefaultExperiment and fixed-step annotation unless given.

All three engines are Jacobi masters: at t_k every FMU steps over
[t_k, t_k + h] with the inputs it holds, then the outputs are copied along
the connections, so every connection has a one-step delay. That is
`harness.cosim.master.Master(..., ordering="jacobi")`. What else differs:

* libcosim (`libcosimpy`, the Open Simulation Platform's C++ engine, its
  own FMI loader): time is an integer number of nanoseconds; t_k is
  k * h_ns ns and reaches the FMUs as the double k * h_ns / 1e9 (the
  harness's k * h up to an ulp), the step as the difference of two such
  doubles, t_{k+1} - t_k (libcosim's `to_double_duration`), which differs
  from h by ulps of t: the source of libcosim's ~1e-15 m from the harness.
  h must be a whole number of nanoseconds; "step" is the step number and
  "time" its nanoseconds / 1e9.
  Initialization copies the connections as the harness does, so the first
  step already sees the sources' initial outputs. A component with an OSP
  step size hint of d h (`harness.interop.ssp`) steps every d-th base step
  over d h, with the connection rule of the harness's multi-rate Jacobi
  (docs/models.md, "Multi-rate co-simulation"); the time-series observer
  samples it at its own steps only, so its values are held in between, as
  the harness's record holds them. That observer's sample reader
  (libcosimpy 0.0.6) trims a sample list at its zeros, dropping the last
  sample of a read that starts at step 0; reads go on from the last step
  returned.
* Ecos (`ecospy`; needs Debian's libtbb12): variables are named
  "component::variable"; a parameter set applies only if `init` names it
  (every .ssv of ours is the set `harness.interop.ssp.PARAMETER_SET`); time is
  accumulated by repeated addition (t_300 at h = 1e-3 is
  0.3000000000000002), so "time" drifts by ulps while "step" is exact.
  Initialization copies the connections like libcosim's. It reads the
  step size hint too and steps a component of factor d at base steps
  m % d == 0, but reads its outputs right after that step and copies the
  connections at every base step: the value for t_m + d h is seen from
  t_{m+1} on, where the harness and libcosim hold that of t_m until t_{m+d}
  (docs/interop.md, "Multi-rate systems").
* FMPy's `fmpy.ssp` (pure Python, no delay-free option): every connector
  starts at 0 and the inputs are set from the connectors before every
  step, so at the first step every connected input is 0 (the plant gets
  no torque, the controller measures a zero state and a zero reference);
  from the second step on it is Jacobi. It ignores step size hints: every
  component steps at h.
  `harness.interop.harness_engine.harness_fmpy_convention` runs the
  harness the same way. It records after each step under the step's start
  time: its row i holds the outputs at t_{i+1}, so there is no row for
  t_0 and `run_fmpy_ssp` returns steps 1..N. It applies no
  ParameterBinding of the SSD itself (`simulate_ssp` takes one parameter
  set of hierarchical names), reads Booleans as `value != 0.0` (so the text
  "false" would be true) and has no String setter: `run_fmpy_ssp` reads
  each component's bound .ssv with fmpy.ssp.ssd, prefixes the names with
  the component, types the values and adds a String setter. Its time is
  accumulated too; it is given stop = start + (N - 1/2) h so that its
  `while time < stop` loop takes exactly N steps.

From the command line: harness.interop.engine_cli (run, time).
"""

import contextlib
import importlib
import importlib.util

import numpy as np

from . import ssp as _ssp

OBSERVED = ("plant.x", "plant.y")
ENGINES = ("libcosim", "ecos", "fmpy.ssp")
MODULES = {"libcosim": "libcosimpy", "ecos": "ecospy", "fmpy.ssp": "fmpy.ssp"}


class EngineError(RuntimeError):
    """An engine could not load or run the archive."""


def missing(engine):
    """Why `engine` cannot run here (its Python package is not installed), or None."""
    module = MODULES[engine]
    try:
        found = importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        found = False
    if not found:
        return "%s needs the Python package %s (pip install -e '.[test]')" % (engine, module.split(".")[0])
    if engine == "ecos":
        try:
            importlib.import_module("ecospy")  # loads libecosc.so, which needs libtbb.so.12
        except OSError as exc:
            return "ecospy cannot load its library (Debian: apt-get install libtbb12): %s" % exc
    return None


def experiment_times(ssp_path, start, stop, step):
    s0, s1, h = _ssp.experiment(ssp_path)
    start = s0 if start is None else start
    stop = s1 if stop is None else stop
    step = h if step is None else step
    if step is None:
        raise EngineError("%s names no step size; give one" % ssp_path)
    n = int(round((stop - start) / step))
    return start, step, n


def _split(ref):
    comp, dot, var = ref.partition(".")
    if not dot:
        raise EngineError("%r is not component.variable" % ref)
    return comp, var


# --- libcosim ---------------------------------------------------------------------------------------

def libcosim_execution(ssp_path, step):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    h_ns = step * 1e9
    if abs(h_ns - round(h_ns)) > 1e-6:
        raise EngineError("libcosim counts time in whole nanoseconds; h = %r s is not" % step)
    try:
        ex = CosimExecution.from_ssp_file(str(ssp_path), step_size=int(round(h_ns)))
    except AssertionError as exc:  # libcosimpy reports a failed load so
        raise EngineError("libcosim could not load %s: %s" % (ssp_path, exc)) from None
    return ex, int(round(h_ns))


def run_libcosim(ssp_path, outputs=OBSERVED, start=None, stop=None, step=None):
    """Run the archive in libcosim; see the module docstring for its conventions."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    start, step, n = experiment_times(ssp_path, start, stop, step)
    ex, h_ns = libcosim_execution(ssp_path, step)
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    index = {info.name.decode(): info.index for info in ex.slave_infos()}
    refs = []
    for ref in outputs:
        comp, var = _split(ref)
        if comp not in index:
            raise EngineError("libcosim: no component %r (have %s)" % (comp, ", ".join(index)))
        vrs = {v.name.decode(): v.reference for v in ex.slave_variables(index[comp])}
        if var not in vrs:
            raise EngineError("libcosim: %s has no variable %r" % (comp, var))
        obs.start_time_series(index[comp], vrs[var], CosimVariableType.REAL)
        refs.append((ref, index[comp], vrs[var]))
    t0_ns = int(round(start * 1e9))
    if not ex.simulate_until(t0_ns + n * h_ns):
        raise EngineError("libcosim: the simulation failed (status %s)" % ex.status().error_code)
    out = {"step": np.arange(n + 1), "time": (t0_ns + np.arange(n + 1) * h_ns) * 1e-9}
    for ref, slave, vr in refs:
        out[ref] = _libcosim_held(obs, slave, vr, n, ref)
    return out


def _libcosim_held(obs, slave, vr, n, ref):
    """A variable's values at base steps 0..n from its samples, held between a decimated slave's steps.

    The observer samples a slave at the steps it takes (every d-th base step for a step size hint of
    d h); a read from step 0 can come back without its last sample (libcosimpy 0.0.6), so reads go on
    from the last step returned until nothing new comes.
    """
    steps, values = [], []
    while True:
        first = steps[-1] + 1 if steps else 0
        _, more_steps, more_values = obs.time_series_real_samples(slave, vr, first, n + 1)
        fresh = [(s, v) for s, v in zip(more_steps, more_values) if s >= first and s <= n]
        if not fresh:
            break
        steps.extend(s for s, _ in fresh)
        values.extend(v for _, v in fresh)
    if not steps or steps[0] != 0:
        raise EngineError("libcosim: no sample of %s at step 0" % ref)
    at = np.searchsorted(np.array(steps), np.arange(n + 1), side="right") - 1
    return np.array(values)[at]


# --- Ecos ---------------------------------------------------------------------------------------------

def ecos_simulation(ssp_path, step):
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("err")
    try:
        return EcosSimulation(step_size=step, ssp_path=str(ssp_path))
    except Exception as exc:  # ecospy raises bare Exception with the library's message
        raise EngineError("Ecos could not load %s: %s" % (ssp_path, exc)) from None


def run_ecos(ssp_path, outputs=OBSERVED, start=None, stop=None, step=None):
    """Run the archive in Ecos; see the module docstring for its conventions."""
    start, step, n = experiment_times(ssp_path, start, stop, step)
    sim = ecos_simulation(ssp_path, step)
    try:
        sim.init(start, _ssp.PARAMETER_SET)
        names = ["%s::%s" % _split(ref) for ref in outputs]
        rows, times = [], []
        for k in range(n + 1):
            if k:
                sim.step(1)
            times.append(sim.get_time())
            rows.append([sim.get_real(name) for name in names])
        sim.terminate()
    except Exception as exc:
        raise EngineError("Ecos: %s" % exc) from None
    finally:
        sim.free()
    rows = np.array(rows)
    out = {"step": np.arange(n + 1), "time": np.array(times)}
    out.update({ref: rows[:, j] for j, ref in enumerate(outputs)})
    return out


# --- fmpy.ssp -----------------------------------------------------------------------------------------

def fmpy_parameter_set(ssp_path):
    """One parameter set of hierarchical names from every component's bound .ssv, typed."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    convert = {"Real": float, "Integer": int, "Boolean": lambda v: v.strip() in ("true", "1"), "String": str}
    params = []
    for comp in find_components(read_ssd(str(ssp_path)).system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    if p.type not in convert:
                        raise EngineError("fmpy.ssp: %s.%s has type %s" % (comp.name, p.name, p.type))
                    params.append(Parameter(name="%s.%s" % (comp.name, p.name), type=p.type,
                                            value=convert[p.type](p.value)))
    return ParameterSet(name=_ssp.PARAMETER_SET, parameters=params)


@contextlib.contextmanager
def _fmpy_string_setter():
    """fmpy.ssp.simulation.set_value, which sets Real, Integer and Boolean only, plus String."""
    import fmpy.ssp.simulation as fsim

    original = fsim.set_value

    def set_value(component, name, value):
        variable = component.variables[name]
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [str(value)])
        else:
            original(component, name, value)

    fsim.set_value = set_value
    try:
        yield
    finally:
        fsim.set_value = original


def run_fmpy_ssp(ssp_path, outputs=OBSERVED, start=None, stop=None, step=None):
    """Run the archive in fmpy.ssp; returns steps 1..N (see the module docstring)."""
    from fmpy.ssp.simulation import simulate_ssp

    start, step, n = experiment_times(ssp_path, start, stop, step)
    pset = fmpy_parameter_set(ssp_path)
    try:
        with _fmpy_string_setter():
            rec = simulate_ssp(str(ssp_path), start_time=start, stop_time=start + (n - 0.5) * step,
                               step_size=step, parameter_set=pset)
    except Exception as exc:
        raise EngineError("fmpy.ssp: %s" % exc) from None
    if len(rec) != n:
        raise EngineError("fmpy.ssp took %d steps, expected %d" % (len(rec), n))
    out = {"step": np.arange(1, n + 1), "time": rec["time"] + step}
    for ref in outputs:
        if ref not in rec.dtype.names:
            raise EngineError("fmpy.ssp: no connector %s (have %s)" % (ref, ", ".join(rec.dtype.names[1:])))
        out[ref] = np.asarray(rec[ref], dtype=float)
    return out


RUNNERS = {"libcosim": run_libcosim, "ecos": run_ecos, "fmpy.ssp": run_fmpy_ssp}


def run(engine, ssp_path, **kwargs):
    if engine not in RUNNERS:
        raise EngineError("unknown engine %r (engines: %s)" % (engine, ", ".join(ENGINES)))
    return RUNNERS[engine](ssp_path, **kwargs)

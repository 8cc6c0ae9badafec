"""A scenario as a diagram of FMUs only: trajectory, (sensor noise,) controller, plant.

`harness.core.run` drives the loop with signals it computes itself (numpy
references, noise arrays); a tool without our harness has only FMUs. This
module describes the same scenario as FMU components and connections, the
form that SSP export (`harness.interop.ssp`) writes and that every engine, ours
included, can run:

    trajectory.{x,y,vx,vy,ax,ay}_ref -> controller.*_ref
    plant.{theta,omega}{1..N}        -> controller.*            (no noise)
    plant.* -> noise.* ; noise.*_meas -> controller.*         (with [noise]; 2-link only)
    controller.tau{1..N}             -> plant.tau{1..N}

A constant disturbance becomes the start values of the plant's tau_d inputs;
other disturbances have no FMU and are refused. The sensor noise FMU draws
from Python's own generator (Mersenne Twister), not the harness's numpy
PCG64 streams: the same standard deviations, other samples.
"""

import dataclasses
from pathlib import Path

import numpy as np

from ..core import build, run as _run, scenario as scn, signals, values
from ..core.master import Component, ConfigError, Connection, Master

__all__ = ["System", "SystemError", "check_fmu", "from_scenario", "master", "run", "TRAJECTORY_FMU", "NOISE_FMU"]

TRAJECTORY_FMU = "Trajectory.fmu"
NOISE_FMU = "SensorNoise.fmu"
MEASURED = _run.MEASURED
REFERENCE = _run.REFERENCE


class SystemError(ValueError):  # noqa: A001 - the module's own error, named for its domain
    """The scenario cannot be expressed as FMUs (or they are missing or stale)."""


@dataclasses.dataclass
class System:
    """Components (FMU, start values) and connections; a fixed-step experiment [s]."""

    name: str
    components: list
    connections: list
    start: float
    stop: float
    step: float

    @property
    def n_steps(self):
        return int(round((self.stop - self.start) / self.step))

    def component(self, name):
        return next(c for c in self.components if c.name == name)


def check_fmu(path):
    """An FMU file, checked: it exists and, if it is one of fmus/, it is built from the current sources."""
    path = Path(path)
    if not path.is_file():
        raise SystemError("%s is missing: run `python -m harness build`" % path)
    for fmi in build.FMI_VERSIONS:
        if path.resolve().parent == build.fmu_dir(fmi).resolve():
            spec = next((s for s in build.SPECS if s.identifier + ".fmu" == path.name), None)
            if spec is not None and not build.is_current(spec, fmi):
                raise SystemError("%s is stale (its sources changed since it was built): run "
                                  "`python -m harness build`" % path)
    return path


def project_fmu(name, fmi=2):
    """The project's FMU `name` of FMI version fmi (fmus/ or fmus/fmi3/), checked (see check_fmu)."""
    return check_fmu(scn.project_fmus(fmi) / name)


def _trajectory_parameters(ref):
    kind = ref["type"]
    if kind == "point":
        return {"shape": "point", "x": float(ref["x"]), "y": float(ref["y"])}
    if kind == "thesis_tracking":
        return {"shape": "thesis_tracking"}
    if kind == "circle":
        return {"shape": "circle", "center_x": float(ref["center_x"]), "center_y": float(ref["center_y"]),
                "radius": float(ref["radius"]), "period": float(ref["period"]),
                "phase": float(ref.get("phase", 0.0))}
    if kind == "csv":
        return {"shape": "table", "table_file": str(ref["path"])}
    raise SystemError("reference.type = %r has no Trajectory FMU shape" % kind)


def _noise_parameters(noise):
    """SensorNoise start values from a scenario's [noise], or None without noise."""
    stds = signals.noise_std(noise)
    if not stds:
        return None
    return dict({"seed": int(noise["seed"])}, **{"std_" + c: float(std) for c, std in stds.items()})


def _check_start_values(component):
    """Refuse a start value its FMU declares otherwise (a seed beyond its 32-bit Integer, say).

    The scenario's values are checked already; the trajectory's and the noise's
    are derived from them.
    """
    declared = values.parameters(component.path)
    for key, value in component.parameters.items():
        problem = declared[key].problem(component.name, value) if key in declared else None
        if problem:
            raise SystemError(problem)


def from_scenario(source, sets=()):
    """The System of a scenario (TOML path, built-in name or dict), checked as `harness run` checks it."""
    try:
        prepared = _run.Prepared(source, sets)
    except (scn.ScenarioError, _run.RunError) as exc:
        raise SystemError(str(exc)) from None
    sc = prepared.scenario
    if sc["simulation"]["fmi"] == 3 and sc["simulation"]["start"] != 0.0:
        # pythonfmu3 0.3.4 drops fmi3EnterInitializationMode's startTime: the Trajectory FMU would
        # start from p_d(0), not p_d(start), silently
        raise SystemError("[simulation] start = %r with fmi = 3: the FMI 3.0 Trajectory FMU (pythonfmu3 0.3.4) "
                          "does not take a start time; start at 0, or use fmi = 2" % sc["simulation"]["start"])
    links = prepared.links
    measured = _run.measured(links)
    dist = sc["disturbance"]
    plant = values.fmu_parameters("plant", sc["plant"])
    if dist["type"] == "constant":
        plant.update({"tau_d%d" % i: float(dist.get("tau%d" % i, 0.0)) for i in range(1, links + 1)})
    elif dist["type"] != "none":
        raise SystemError("disturbance.type = %r cannot be expressed with FMUs: only none and constant "
                          "(start values of the plant's tau_d inputs) can" % dist["type"])
    ref = dict(sc["reference"])
    if ref["type"] == "csv":
        ref["path"] = str((prepared.base_dir / ref["path"]).resolve())
    controller = values.fmu_parameters("controller", sc["controller"])
    # In this order a Gauss-Seidel master runs the thesis's sampled-data loop: the noise FMU
    # samples y(t_k), the controller computes tau_k from it and ref(t_k) (the trajectory,
    # listed after it, published ref(t_k) at the end of its previous step), the plant
    # integrates with tau_k held. Jacobi engines ignore the order.
    components = [
        Component("controller", check_fmu(prepared.ctrl_fmu), controller),
        Component("plant", check_fmu(prepared.plant_fmu), plant),
        Component("trajectory", project_fmu(TRAJECTORY_FMU, sc["simulation"]["fmi"]), _trajectory_parameters(ref)),
    ]
    connections = [Connection("trajectory.%s" % r, "controller.%s" % r) for r in REFERENCE]
    noise = _noise_parameters(sc["noise"])
    if noise is None:
        connections += [Connection("plant.%s" % m, "controller.%s" % m) for m in measured]
    elif links != 2:
        raise SystemError("[noise] cannot be expressed with FMUs for a %d-link arm: %s measures the "
                          "2-link arm's channels %s only" % (links, NOISE_FMU, ", ".join(MEASURED)))
    else:
        components.insert(0, Component("noise", project_fmu(NOISE_FMU, sc["simulation"]["fmi"]), noise))
        connections += [Connection("plant.%s" % m, "noise.%s" % m) for m in measured]
        connections += [Connection("noise.%s_meas" % m, "controller.%s" % m) for m in measured]
    connections += [Connection("controller." + tau, "plant." + tau) for tau in _run.torques(links)]
    for component in components:
        _check_start_values(component)
    sim = sc["simulation"]
    return System(sc.get("name") or str(source), components, connections,
                  sim["start"], sim["stop"], sim["step"])


def master(system, ordering="jacobi"):
    """A harness Master of the system (components in the System's order)."""
    return Master(system.components, system.connections, ordering=ordering)


def run(system, ordering="jacobi"):
    """Run the system in the harness; {"time": array, "comp.var": array} at every communication point.

    Raises SystemError naming the FMU and time if a component fails.
    """
    with master(system, ordering) as m:
        try:
            result = m.run(system.start, system.step, system.n_steps)
        except ConfigError as exc:
            raise SystemError(str(exc)) from None
    if result.status != "ok":
        raise SystemError("%s: %s" % (system.name, result.reason))
    out = {"time": np.asarray(result.time)}
    for j, name in enumerate(result.columns):
        if "~" not in name:
            out[name] = result.record[:, j]
    return out

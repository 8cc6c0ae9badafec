"""A prepared scenario as the diagram of its closed loop: the one place where a scenario becomes
components and connections, whether the harness runs it, SSP exports it or an engine runs that.

The loop itself is always the same:

    plant.{theta,omega}{1..N}  -> controller.*        (with harness noise added on the wire)
    controller.tau{1..N}       -> plant.tau{1..N}

and the signals around it come in one of two forms:

* as arrays (`sources="arrays"`, what `harness run` steps): the reference
  columns and the disturbance torques are external signals computed by
  harness.core.signals, the sensor noise rides on the wires;
* as FMUs (`sources="fmus"`, what a tool without our harness can run):
  `Trajectory.fmu` feeds the reference (the UR5's tool pose: `PoseTrajectory.fmu`), `SensorNoise.fmu` sits between plant
  and controller (2-link arm only), and a constant disturbance becomes the
  start values of the plant's tau_d inputs; other disturbances have no FMU
  and are refused. The noise FMU draws from Python's own generator (Mersenne
  Twister), not the harness's numpy PCG64 streams: the same standard
  deviations, other samples.

The controller comes first, then the plant: in this order a Gauss-Seidel
master runs the thesis's sampled-data loop (harness.cosim.master).

A scenario's optional [sensor] and [actuator] put the encoder and the actuator FMUs in the loop:

    plant (or the noise) -> sensor.{theta,omega}i, sensor.*_meas -> controller.*
    controller.tau_i -> actuator.tau_cmd_i, actuator.tau_i -> plant.tau_i

in the Gauss-Seidel order (noise,) sensor, controller, actuator, plant: each samples what the one
before it published at t_k, so the controller computes tau_k from the sensor's sample of y(t_k),
the actuator turns tau_k into the torque it holds over the plant's step, and devices that are
identities (docs/scenarios.md, "[sensor]" and "[actuator]") leave the loop as it was. In the
arrays form the harness noise rides on the plant -> sensor wires.
"""

from pathlib import Path

from ..fmus import build, locations
from . import scenario as scn, schema, signals
from .arms import POSE_TRAJECTORY_FMU, REFERENCE, TRAJECTORY_FMU, measured, torques
from ..cosim.diagram import Component, Connection, Diagram
from ..cosim.model_info import ModelInfo

NOISE_FMU = "SensorNoise.fmu"
SOURCES = ("arrays", "fmus")


class LoopError(ValueError):
    """The scenario cannot be expressed in the asked form (or its FMUs are missing or stale); one line."""


def check_fmu(path):
    """An FMU file, checked: it exists and, if it is one of fmus/, it is built from the current sources."""
    path = Path(path)
    if not path.is_file():
        raise LoopError(locations.missing("%s is missing" % path))
    for fmi in build.FMI_VERSIONS:
        if path.resolve().parent == build.fmu_dir(fmi).resolve():
            spec = next((s for s in build.SPECS if s.identifier + ".fmu" == path.name), None)
            if spec is not None and not build.is_current(spec, fmi):
                raise LoopError("%s is stale (its sources changed since it was built): run "
                                "`python -m harness build`" % path)
    return path


def project_fmu(name, fmi=2):
    """The project's FMU `name` of FMI version fmi (fmus/ or fmus/fmi3/), checked (see check_fmu)."""
    return check_fmu(scn.project_fmus(fmi) / name)


def diagram(prepared, sources="arrays"):
    """The Diagram of a harness.core.run.Prepared scenario, its signals as arrays or as FMUs."""
    if sources not in SOURCES:
        raise ValueError("sources %r is not one of %s" % (sources, ", ".join(SOURCES)))
    sc, links = prepared.scenario, prepared.links
    sim = sc["simulation"]
    plant = Component("plant", prepared.plant_fmu, schema.fmu_parameters("plant", sc["plant"]))
    ctrl = Component("controller", prepared.ctrl_fmu, schema.fmu_parameters("controller", sc["controller"]),
                     factor=prepared.factors.get("controller", 1))
    devices = _devices(prepared)
    feedback = _feedback(links, devices)
    name = sc.get("name") or ""
    if sources == "arrays":
        sensed = "sensor" if "sensor" in devices else "controller"
        connections = [Connection("plant.%s" % m, "%s.%s" % (sensed, m), prepared.noise.get(m))
                       for m in measured(links)] + _sensed(links, devices) + feedback
        external = {"controller.%s" % k: v for k, v in prepared.ref.columns().items()}
        external.update({"plant.tau_d%d" % (i + 1): d for i, d in enumerate(prepared.tau_d)})
        components = _in_order(ctrl, plant, devices)
        return Diagram(name, components, connections, sim["start"], sim["stop"], sim["step"], external)
    return _with_signal_fmus(prepared, ctrl, plant, feedback, name, devices)


def _devices(prepared):
    """{"sensor": Component, "actuator": Component} of the scenario's devices, those it has."""
    sc = prepared.scenario
    return {section: Component(section, path, schema.fmu_parameters(section, sc[section]),
                               factor=prepared.factors.get(section, 1))
            for section, path in prepared.device_fmus.items()}


def _in_order(ctrl, plant, devices):
    """The loop's components in Gauss-Seidel order: sensor, controller, actuator, plant."""
    return ([devices["sensor"]] if "sensor" in devices else []) + [ctrl] + (
        [devices["actuator"]] if "actuator" in devices else []) + [plant]


def _sensed(links, devices):
    """The sensor's outputs to the controller (none without a sensor)."""
    if "sensor" not in devices:
        return []
    return [Connection("sensor.%s_meas" % m, "controller.%s" % m) for m in measured(links)]


def _feedback(links, devices):
    """controller.tau_i -> plant.tau_i, through the actuator if there is one."""
    if "actuator" not in devices:
        return [Connection("controller." + tau, "plant." + tau) for tau in torques(links)]
    return ([Connection("controller.tau%d" % i, "actuator.tau_cmd%d" % i) for i in range(1, links + 1)]
            + [Connection("actuator." + tau, "plant." + tau) for tau in torques(links)])


def _with_signal_fmus(prepared, ctrl, plant, feedback, name, devices):
    sc, links = prepared.scenario, prepared.links
    sim = sc["simulation"]
    if sim["fmi"] == 3 and sim["start"] != 0.0:
        # pythonfmu3 drops fmi3EnterInitializationMode's startTime: the Trajectory FMU would
        # start from p_d(0), not p_d(start), silently
        raise LoopError("[simulation] start = %r with fmi = 3: the FMI 3.0 Trajectory FMU (pythonfmu3 0.3.4) "
                        "does not take a start time; start at 0, or use fmi = 2" % sim["start"])
    dist = sc["disturbance"]
    if dist["type"] == "constant":
        plant.parameters.update({"tau_d%d" % i: float(dist.get("tau%d" % i, 0.0)) for i in range(1, links + 1)})
    elif dist["type"] != "none":
        raise LoopError("disturbance.type = %r cannot be expressed with FMUs: only none and constant "
                        "(start values of the plant's tau_d inputs) can" % dist["type"])
    ref = dict(prepared.reference_table)
    if ref["type"] == "csv":
        ref["path"] = str((prepared.base_dir / ref["path"]).resolve())
    # The trajectory, listed after the controller, published ref(t_k) at the end of its previous step.
    checked = {k: Component(c.name, check_fmu(c.path), c.parameters, factor=c.factor) for k, c in devices.items()}
    components = _in_order(Component("controller", check_fmu(ctrl.path), ctrl.parameters, factor=ctrl.factor),
                           Component("plant", check_fmu(plant.path), plant.parameters), checked)
    source, wires = prepared.arm.reference_fmu, prepared.arm.reference_columns
    parameters = {TRAJECTORY_FMU: _trajectory_parameters, POSE_TRAJECTORY_FMU: _pose_trajectory_parameters}[source](ref)
    components.append(Component("trajectory", project_fmu(source, sim["fmi"]), parameters))
    connections = [Connection("trajectory.%s" % r, "controller.%s" % r) for r in wires]
    connections += _sensed(links, devices)
    sensed = "sensor" if "sensor" in devices else "controller"
    noise = _noise_parameters(sc["noise"])
    if noise is None:
        connections += [Connection("plant.%s" % m, "%s.%s" % (sensed, m)) for m in measured(links)]
    elif links != 2:
        raise LoopError("[noise] cannot be expressed with FMUs for a %d-link arm: %s measures the "
                        "2-link arm's channels %s only" % (links, NOISE_FMU, ", ".join(measured(2))))
    else:
        # The noise FMU samples y(t_k) before the controller computes tau_k from it.
        components.insert(0, Component("noise", project_fmu(NOISE_FMU, sim["fmi"]), noise))
        connections += [Connection("plant.%s" % m, "noise.%s" % m) for m in measured(links)]
        connections += [Connection("noise.%s_meas" % m, "%s.%s" % (sensed, m)) for m in measured(links)]
    for component in components:
        _check_start_values(component)
    return Diagram(name, components, connections + feedback, sim["start"], sim["stop"], sim["step"])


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
    raise LoopError("reference.type = %r has no Trajectory FMU shape" % kind)


def _pose_trajectory_parameters(ref):
    """PoseTrajectory start values of a UR5 [reference] (docs/scenarios.md, "The UR5"): its keys are
    the FMU's parameters."""
    keys = {"pose": ("x", "y", "z"),
            "pose_circle": ("center_x", "center_y", "center_z", "radius", "period", "ramp", "phase")}
    if ref["type"] not in keys:
        raise LoopError("reference.type = %r has no PoseTrajectory FMU shape" % ref["type"])
    # ramp and phase are optional, 0 by default (harness.core.pose_signals.reference)
    values = {k: float(ref.get(k, 0.0)) for k in keys[ref["type"]] + ("qw", "qx", "qy", "qz")}
    return dict({"shape": ref["type"]}, **values)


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
    declared = ModelInfo.of(component.path).parameters
    for key, value in component.parameters.items():
        problem = declared[key].problem(component.name, value) if key in declared else None
        if problem:
            raise LoopError(problem)


__all__ = ["LoopError", "NOISE_FMU", "POSE_TRAJECTORY_FMU", "REFERENCE", "SOURCES", "TRAJECTORY_FMU", "check_fmu", "diagram",
           "measured", "project_fmu", "torques"]

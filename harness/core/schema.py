"""The scenario schema: what every value of a scenario must be, checked before anything runs.

`harness run`, `export-ssp` (both through harness.core.run.resolve_scenario) and
`campaign` (every run's scenario, when the campaign is expanded) call
`scenario_problem`; scenario.resolve and harness.core.signals use the same
tables for the sections they read. Each returns or raises one line,

    [section] key = <value as TOML> must be <what it must be>

(choices: `... is not <a or b>` / `is not one of <a, b, c>`), which the
callers raise as their own error class, so the command line prints it and
exits with code 2.

The kinds of the harness's own keys are the tables below. [plant] and
[controller] parameters are typed by their FMU's model description: Real
(a finite int or float, within min and max where declared), Integer (an
int, not a float or a bool; 32-bit), Boolean, String; the allowed values of
a String parameter come from the FMU's own annotation, so the FMU
declaration stays their only home (harness.cosim.model_info reads them).
"""

import dataclasses
import re
from pathlib import Path

from ..cosim import choices
# the kinds of value and the refusal's form, the engine's too (its model information checks parameters)
from ..cosim.kinds import (COUNT, NON_NEGATIVE, NUMBER, PATH, POSITIVE, SEED, STD, TEXT, Choice, Kind,  # noqa: F401
                           alternatives, as_toml, is_integer, is_number, key_problem, refusal)


# --- the harness's own keys ------------------------------------------------------

TOP = {"name": TEXT, "description": TEXT}  # a scenario's top-level keys
SIMULATION = {"start": NUMBER, "stop": NUMBER, "step": POSITIVE, "ordering": Choice(choices.ORDERINGS),
              "decimation": COUNT, "on_singular": Choice(choices.ON_SINGULAR), "loop": Choice(choices.LOOPS),
              "fmi": Kind("%s (the FMI version of the project's FMUs)" % alternatives(tuple(map(str, choices.FMI_VERSIONS))),
                          lambda v: is_integer(v) and v in choices.FMI_VERSIONS)}


@dataclasses.dataclass(frozen=True)
class Key:
    """A key of a signal table: its kind, and whether the table must give it."""

    kind: object
    required: bool = False


# The keys of [plant] and [controller] that are not FMU parameters: which FMU and how many
# links, which controller, the time scaling of its gains (harness.core.gains) and its own
# communication step (docs/models.md, "Multi-rate co-simulation").
STRUCTURAL = {"plant": ("fmu", "links", "model", "arm", "urdf", "tool", "base", "locked"), "controller": ("fmu", "type", "time_scale", "base_gains", "step"),
              "sensor": ("fmu", "step"), "actuator": ("fmu", "step")}
# The optional device sections: the encoder between plant and controller, the actuator between
# controller and plant (docs/scenarios.md, "[sensor]" and "[actuator]").
DEVICES = ("sensor", "actuator")
# The sections that may give their component's own communication `step` [s], a whole multiple
# of [simulation] step (harness.core.scenario.factor).
RATED = ("controller",) + DEVICES
LINKS = (2, 3)  # the planar arms the project builds (plant_fmu.manipulator, plant_fmu.manipulator3)
MAX_JOINTS = max(LINKS)
# [plant] model: the planar arms (of `links` links) or the spatial UR5 (docs/scenarios.md, "The UR5")
MODELS = ("planar", "ur5")
UR5_JOINTS = 6
# the most joints a disturbance or noise table can name, and a chain arm can have (docs/arms.md)
SIGNAL_JOINTS = 12
PLANT = {"links": Kind("2 or 3 (the number of links of the planar arm)", lambda v: is_integer(v) and v in LINKS),
         "model": Choice(MODELS)}
CONTROLLER = {"time_scale": POSITIVE, "step": POSITIVE}
DEVICE = {"step": POSITIVE}


# [hardware] preset: named sets of [sensor], [actuator] and [controller] keys that scenario.resolve
# expands before its other checks, each overridable by the scenario's own keys (docs/scenarios.md,
# "[hardware]": a 4096-count encoder as on Dynamixel X-series servos, a 17-bit industrial one; the
# 1 kHz loop of a Franka Emika arm; rates by backward difference through a 200 Hz first-order
# filter, one sample of delay, a 5 N.m limit and a 1 ms motor lag). "exact" sets nothing: the
# thesis's exact sensing and actuation, the reference of a preset sweep.
_LAB = {"sensor": {"counts": 4096, "rate": "difference", "cutoff": 200.0, "delay": 1},
        "actuator": {"tau_max": 5.0, "tau_a": 1e-3},
        "controller": {"step": 1e-3}}
HARDWARE_PRESETS = {"lab": _LAB,
                    "industrial": dict(_LAB, sensor=dict(_LAB["sensor"], counts=2 ** 17)),
                    "exact": {}}
HARDWARE = {"preset": Choice(tuple(HARDWARE_PRESETS))}


def fmu_parameters(section, table):
    """The FMU parameters of a [plant], [controller], [sensor] or [actuator] table: its keys less the
    structural ones."""
    return {k: v for k, v in table.items() if k not in STRUCTURAL[section]}


# [reference] and [disturbance]: type -> {key: Key}; the first type is the default.
_TORQUES = {"tau%d" % i: Key(NUMBER) for i in range(1, SIGNAL_JOINTS + 1)}  # a disturbance per joint [N.m]
SIGNALS = {
    "reference": {
        "point": {"x": Key(NUMBER, True), "y": Key(NUMBER, True)},
        "thesis_tracking": {},
        # radius >= 0 as the Trajectory FMU declares it (export-ssp hands it there)
        "circle": {"center_x": Key(NUMBER, True), "center_y": Key(NUMBER, True),
                   "radius": Key(NON_NEGATIVE, True), "period": Key(POSITIVE, True), "phase": Key(NUMBER)},
        "csv": {"path": Key(PATH, True)},
        # the UR5's tool poses (harness.core.pose_signals): a set point, a circle in a tool plane
        "pose": dict({k: Key(NUMBER, True) for k in ("x", "y", "z", "qw", "qx", "qy", "qz")}),
        "pose_circle": dict({k: Key(NUMBER, True) for k in ("center_x", "center_y", "center_z",
                                                            "qw", "qx", "qy", "qz")},
                            radius=Key(NON_NEGATIVE, True), period=Key(POSITIVE, True),
                            ramp=Key(NON_NEGATIVE), phase=Key(NUMBER)),
        # relative to the start's tool pose, so that one problem serves every arm (pose_signals.absolute)
        "pose_move": {k: Key(NUMBER) for k in ("dx", "dy", "dz", "rx", "ry", "rz")},
        "pose_circle_start": {"radius": Key(NON_NEGATIVE, True), "period": Key(POSITIVE, True),
                              "ramp": Key(NON_NEGATIVE), "phase": Key(NUMBER)},
    },
    "disturbance": {
        "none": {},
        "constant": dict(_TORQUES),
        "step": dict(_TORQUES, time=Key(NUMBER, True)),
        "sine": dict(_TORQUES, frequency=Key(NUMBER, True), phase=Key(NUMBER)),
        "white": dict({"std%d" % i: Key(STD) for i in range(1, SIGNAL_JOINTS + 1)}, seed=Key(SEED)),
    },
}
# [noise]: a std per measured channel, in SI units or (`<channel>_deg`) in degrees. Joint 3's
# channels come after joints 1 and 2's, the UR5's joints 4 to 6 last: each channel's random
# stream is seeded by its place here.
NOISE_CHANNELS = dict({"theta1": "rad", "theta2": "rad", "omega1": "rad/s", "omega2": "rad/s",
                       "theta3": "rad", "omega3": "rad/s"},
                      **{"%s%d" % (c, i): u for i in range(4, SIGNAL_JOINTS + 1) for c, u in (("theta", "rad"),
                                                                                              ("omega", "rad/s"))})
NOISE = dict({"seed": Key(SEED)},
             **{name: Key(STD) for c in NOISE_CHANNELS for name in (c, c + "_deg")})


def default_type(section):
    """The signal type of a [reference] or [disturbance] table without `type`."""
    return next(iter(SIGNALS[section]))


# --- sections --------------------------------------------------------------------

def table_problem(section, table, kinds):
    """The first malformed value of a table's keys in kinds (others are not looked at), or None."""
    for key, kind in kinds.items():
        if key in table:
            problem = key_problem(section, key, table[key], kind)
            if problem:
                return problem
    return None


def simulation_problem(sim):
    """The first malformed value of a [simulation] table (known keys only), or None."""
    return table_problem("simulation", sim, SIMULATION)


def _keys_problem(section, spec, keys, what):
    """Unknown, missing or malformed keys of a signal table, in that order; or None.

    what: the table's `type = ...` for [reference] and [disturbance], None for [noise].
    """
    allowed = (["type"] if what else []) + list(keys)
    unknown = [k for k in spec if k not in allowed]
    if unknown:
        return "[%s] unknown key(s)%s: %s (allowed: %s)" % (section, " for " + what if what else "",
                                                             ", ".join(unknown), ", ".join(allowed))
    required = [k for k, key in keys.items() if key.required]
    missing = [k for k in required if k not in spec]
    if missing:
        return "[%s] %s needs %s; missing: %s" % (section, what, ", ".join(required), ", ".join(missing))
    for k, key in keys.items():
        if k in spec:
            problem = key_problem(section, k, spec[k], key.kind)
            if problem:
                return problem
    return None


def signal_problem(section, spec):
    """The first problem of a [reference], [disturbance] or [noise] table, or None."""
    if not isinstance(spec, dict):
        return "[%s] must be a table" % section
    if section == "noise":
        problem = _keys_problem(section, spec, NOISE, None)
        for channel in NOISE_CHANNELS:
            if problem is None and channel in spec and channel + "_deg" in spec:
                problem = "[noise] give %s or %s_deg, not both" % (channel, channel)
        return problem
    types = SIGNALS[section]
    kind = spec.get("type", default_type(section))
    problem = key_problem(section, "type", kind, Choice(tuple(types)))
    if problem:
        return problem
    return _keys_problem(section, spec, types[kind], "type = " + as_toml(kind))


# --- FMU parameters ------------------------------------------------------------------

def parameters_problem(section, table, declared, unknown=True):
    """The first unknown or malformed parameter of a [plant] or [controller] table, or None.

    declared: {name: Parameter} of the section's FMU; unknown: whether a
    name the FMU does not declare is a problem (else its value goes unchecked).
    The structural keys (which FMU, which controller) are scenario.resolve's.
    """
    structural = STRUCTURAL[section]
    for key in table:
        if unknown and key not in structural and key not in declared:
            fmu = Path(table["fmu"]).name
            return ("[%s] %s: %s has no parameter %r (parameters: %s)"
                    % (section, key, fmu, key, ", ".join(sorted(declared))))
    for key, value in table.items():
        if key in declared and key not in structural:
            problem = declared[key].problem(section, value)
            if problem:
                return problem
    return None


# --- joints --------------------------------------------------------------------------

_JOINT_KEY = re.compile(r"^(?:theta|omega|m|l|b|tau|std)([0-9]+)(?:_0|_deg)?$")  # theta3_0, m3, tau3, ...


def joint_problem(scenario, links):
    """A key of the scenario naming a joint the arm of `links` links does not have, as one line; or None."""
    for section in ("plant", "controller", "disturbance", "noise"):
        for key in scenario.get(section) or {}:
            match = _JOINT_KEY.match(key)
            if match and int(match.group(1)) > links:
                return ("[%s] %s: a %d-link arm has no joint %s (%s)"
                        % (section, key, links, match.group(1),
                           "set [plant] links = %d for the %d-link arm" % (MAX_JOINTS, MAX_JOINTS)
                           if int(match.group(1)) <= MAX_JOINTS else "joints: 1 to %d" % links))
    return None


_PLANAR_ONLY = re.compile(r"^(?:m|l|I)[0-9]+$")  # the planar arms' masses, lengths and inertias


def spatial_joint_problem(scenario, joints, title="the UR5", source="plant_fmu/ur5_model.py"):
    """A key of a spatial arm's scenario naming a joint it does not have, or a planar arm's mass,
    length or inertia (a spatial arm's are its URDF's), as one line; or None. title: how the
    message names the arm; source: where its constants are."""
    for section in ("plant", "controller", "disturbance", "noise"):
        for key in scenario.get(section) or {}:
            match = _JOINT_KEY.match(key)
            if match and not 1 <= int(match.group(1)) <= joints:
                return ("[%s] %s: %s has no joint %s (joints: 1 to %d)"
                        % (section, key, title, match.group(1), joints))
            if section == "plant" and _PLANAR_ONLY.match(key):
                return ("[plant] %s: a planar arm's parameter; %s's masses, lengths and inertias are "
                        "its URDF's (%s), the payload it carries is [plant] payload [kg]" % (key, title, source))
    return None


def links_problem(links, fmus, given=None):
    """The plant, controller or device FMU that does not have `links` joints, as one line; or None.

    fmus: {"plant": ModelInfo, "controller": ModelInfo} (harness.cosim.model_info), and those of
    "sensor" and "actuator" where the scenario has them; given: what set the number of joints
    (default `[plant] links = N`).
    """
    for section, causality, what in (("plant", "input", "a %d-link plant (inputs %s)"),
                                     ("controller", "output", "a controller of %d joints (outputs %s)"),
                                     ("sensor", "input", "an encoder of %d joints (angle inputs %s)"),
                                     ("actuator", "output", "an actuator of %d joints (outputs %s)")):
        if section not in fmus:
            continue
        names = _joint_names(fmus[section], section, causality)
        if len(names) != links:
            return ("%s, but [%s] fmu = %s is %s" % (given or "[plant] links = %d" % links, section,
                                                      fmus[section].path.name,
                                                      what % (len(names), ", ".join(names) or "none")))
    return None


def _joint_names(info, section, causality):
    """The per-joint variables a component's joints are counted by: torques, or a sensor's angles."""
    if section == "sensor":
        return tuple(n for n in info.named(causality, "Real") if n[:5] == "theta" and n[5:].isdigit())
    return info.torques(causality)


# --- the whole scenario ------------------------------------------------------------------

def scenario_problem(scenario, declared, unknown=True):
    """The first malformed value of a resolved scenario, as one line; None if all are well-formed.

    declared: {"plant": {name: Parameter}, "controller": {...}} of the
    scenario's FMUs (see `parameters`); unknown: see `parameters_problem`.
    """
    problem = table_problem(None, scenario, TOP) or simulation_problem(scenario["simulation"])
    for section in ("reference", "disturbance", "noise"):
        problem = problem or signal_problem(section, scenario[section])
    # (the joints the keys name were checked by the arm's description: harness.core.scenario.resolve)
    problem = problem or table_problem("plant", scenario["plant"], PLANT)
    for section in ("plant", "controller"):
        problem = problem or parameters_problem(section, scenario[section], declared[section], unknown)
    problem = problem or table_problem("controller", scenario["controller"], CONTROLLER)
    for section in DEVICES:
        if problem is None and section in scenario:
            problem = (table_problem(section, scenario[section], DEVICE)
                       or parameters_problem(section, scenario[section], declared[section], unknown))
    return problem or devices_problem(scenario)


# --- the devices ---------------------------------------------------------------------------

def devices_problem(scenario):
    """What the device FMUs' model descriptions cannot say of a [sensor] or [actuator], as one line;
    or None. The FMUs refuse the same at their first doStep (docs/fmus.md, "The encoder and
    actuator FMUs"); here it is refused before the run."""
    sensor, actuator = scenario.get("sensor"), scenario.get("actuator")
    if sensor is not None and is_number(sensor.get("cutoff")) and sensor["cutoff"] > 0:
        if sensor.get("rate", "exact") != "difference":
            return refusal("sensor", "cutoff", sensor["cutoff"], "must be 0 unless rate = \"difference\" "
                           "(it filters the difference estimate of the rate)")
        step = sensor.get("step", scenario["controller"].get("step", scenario["simulation"]["step"]))
        if is_number(step) and step > 0 and sensor["cutoff"] > 1.0 / (2.0 * step):
            return refusal("sensor", "cutoff", sensor["cutoff"], "must be at most half the sampling rate, "
                           "1 / (2 step) = %s Hz (the sensor's step %s s)" % (as_toml(1.0 / (2.0 * step)),
                                                                             as_toml(step)))
    if actuator is not None and is_integer(actuator.get("bits")):
        bits = actuator["bits"]
        if bits == 1:
            return refusal("actuator", "bits", bits, "must be 0 (no quantiser) or at least 2")
        per_joint = [v for k, v in actuator.items() if k.startswith("tau_max") and k[len("tau_max"):].isdigit()]
        if bits > 0 and actuator.get("tau_max", 0.0) == 0 and not (per_joint and all(
                is_number(v) and v > 0 for v in per_joint)):
            return refusal("actuator", "bits", bits, "needs tau_max > 0: the quantiser spans "
                           "[-tau_max, tau_max] (tau_max = 0 is no saturation)")
    return None

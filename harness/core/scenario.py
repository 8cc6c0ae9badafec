"""Scenarios: TOML files (or built-in names) resolved into a complete, checked dict.

Sections: [simulation] start, stop, step [s], ordering, decimation (store
every n-th communication point), on_singular ("fail": a run in which the
controller raised `singular` is failed; "warn": it stays ok), loop (the stepping loop:
"auto", "native", "python"; harness.cosim.native), fmi (2 or 3: the FMI version of the
project's FMUs a scenario names, fmus/ or fmus/fmi3/); [plant] and [controller] the FMUs'
parameters by their FMU names ([plant] also `links`, 2 (default) or 3, which
picks the plant and controller FMUs; [controller] also `type`; either may
name its `fmu` file; [controller] also `step` [s], its own communication step, a whole
multiple of [simulation] step: `factor`); [reference], [disturbance], [noise] (see
harness.core.signals). Optional: [sensor] and [actuator], the encoder and the actuator FMUs'
parameters (`fmu` and `step` as the controller's; absent, the loop has no devices and the
resolved scenario no such tables); [hardware] `preset`, a named set of [sensor], [actuator] and
[controller] keys (schema.HARDWARE_PRESETS) expanded first, the scenario's own keys winning; and
top-level `name` and `description`. A resolved scenario also has [arm] `name`, the arm its
[plant] chose (harness.core.arms; given, it must agree with [plant]).

A resolved scenario lists every value the run used, FMU start values
included, so writing it back (`dump`) and running that file reproduces
the run bit for bit.
"""

import copy
import math
import tomllib
from pathlib import Path

from ..fmus import build, locations
from ..cosim import diagram
from . import arms, arms_study, schema, thesis, ur5_study

SECTIONS = ("simulation", "plant", "controller", "reference", "disturbance", "noise") + schema.DEVICES + ("hardware", "arm")
OPTIONAL = schema.DEVICES + ("hardware", "arm")  # sections a resolved scenario has only where the scenario gives them
TOP_KEYS = ("name", "description")
SIMULATION = {"start": 0.0, "stop": 1.0, "step": 1e-4, "ordering": "gauss-seidel", "decimation": 1,
              "on_singular": "fail", "loop": "auto", "fmi": 2}
CONTROLLER_TYPES = arms.CONTROLLER_TYPES


class ScenarioError(ValueError):
    """The scenario is malformed; the message names the section and key."""


# built-in names <matrix>/<problem>/<variant>/<controller>
MATRICES = {"thesis": thesis, "spatial": ur5_study, "arms": arms_study}


def builtin_names(matrix="thesis"):
    """The built-in scenarios of a matrix: "thesis" (the planar arm's) or "spatial" (the UR5's)."""
    return MATRICES[matrix].names()


def load(source):
    """A scenario dict from a built-in name (thesis/..., spatial/...) or a TOML file path.

    Returns (scenario, base_dir): relative paths inside resolve against base_dir.
    """
    text = str(source)
    matrix = MATRICES.get(text.split("/")[0])
    if matrix is not None and not Path(text).exists():
        kind = text.split("/")[0]
        parts = text.split("/")
        if len(parts) != 4:
            raise ScenarioError("built-in scenarios are named %s/<problem>/<variant>/<controller>, "
                                "got %r" % (kind, text))
        if (parts[1] not in matrix.PROBLEMS or parts[2] not in matrix.VARIANTS
                or parts[3] not in matrix.CONTROLLERS):
            raise ScenarioError(
                "unknown built-in scenario %r: problem in {%s}, variant in {%s}, controller in {%s}"
                % (text, ", ".join(matrix.PROBLEMS), ", ".join(matrix.VARIANTS),
                   ", ".join(matrix.CONTROLLERS)))
        return matrix.scenario(*parts[1:]), Path.cwd()
    path = Path(text)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError("cannot read scenario %s: %s (not a file, nor a built-in name thesis/... or "
                            "spatial/<problem>/<variant>/<controller>)" % (path, exc.strerror or exc)) from None
    try:
        scenario = tomllib.loads(data.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError("%s is not valid TOML: %s" % (path, exc)) from None
    return scenario, path.resolve().parent


def parse_set(assignment):
    """'section.key=value' -> (section, key, value); value in TOML syntax, bare word = string."""
    lhs, eq, rhs = assignment.partition("=")
    section, dot, key = lhs.strip().partition(".")
    if not eq or not dot or not section or not key:
        raise ScenarioError("--set %r: expected section.key=value" % assignment)
    rhs = rhs.strip()
    try:
        value = tomllib.loads("v = " + rhs)["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return section, key, value


def setting(key, value):
    """The --set assignment 'section.key=<value as TOML>' of a Python value (parse_set reads it back)."""
    return "%s=%s" % (key, schema.as_toml(value))


def apply_sets(scenario, assignments):
    """A copy of scenario with --set overrides applied."""
    scenario = copy.deepcopy(scenario)
    for assignment in assignments:
        section, key, value = parse_set(assignment)
        if section not in SECTIONS:
            raise ScenarioError("--set %s: unknown section %r (sections: %s)"
                                % (assignment, section, ", ".join(SECTIONS)))
        if section == "simulation" and key not in SIMULATION:
            raise ScenarioError("--set %s: [simulation] has no key %r (keys: %s)"
                                % (assignment, key, ", ".join(SIMULATION)))
        table = scenario.setdefault(section, {})
        if section in ("reference", "disturbance") and key == "type" and table.get("type") != value:
            table.clear()  # another kind of signal: its old keys do not apply
        table[key] = value
    return scenario


def project_fmus(fmi=2):
    """The folder of the project's FMUs of FMI version fmi (2: fmus/, 3: fmus/fmi3/)."""
    return build.fmu_dir("%d.0" % fmi)


def find_fmu(name, base_dir, fmi=2):
    """An FMU file: absolute, relative to the scenario, or one of the project's (fmus/, or fmus/fmi3/ for fmi = 3)."""
    p = Path(name)
    folder = project_fmus(fmi)
    for candidate in ([p] if p.is_absolute() else [Path(base_dir) / p, folder / p]):
        if candidate.is_file():
            return candidate.resolve()
    raise ScenarioError(locations.missing("FMU file %r not found (looked in %s and %s)" % (name, base_dir, folder)))


def resolve(scenario, base_dir="."):
    """Check a scenario and fill every default; returns a new dict.

    FMU start values are filled in by harness.core.run once the FMUs are read.
    """
    if not isinstance(scenario, dict):
        raise ScenarioError("a scenario is a TOML table")
    unknown = sorted(set(scenario) - set(SECTIONS) - set(TOP_KEYS))
    if unknown:
        raise ScenarioError("unknown section(s) %s (sections: %s)" % (", ".join(unknown), ", ".join(SECTIONS)))
    scenario = expand_hardware(scenario, base_dir)
    out = {k: scenario[k] for k in TOP_KEYS if k in scenario}
    problem = schema.table_problem(None, out, schema.TOP)
    if problem:
        raise ScenarioError(problem)
    for section in SECTIONS:
        if section in OPTIONAL and section not in scenario:
            continue
        value = scenario.get(section, {})
        if not isinstance(value, dict):
            raise ScenarioError("[%s] must be a table" % section)
        out[section] = copy.deepcopy(value)

    sim = out["simulation"]
    bad = sorted(set(sim) - set(SIMULATION))
    if bad:
        raise ScenarioError("[simulation] unknown key(s) %s (keys: %s)" % (", ".join(bad), ", ".join(SIMULATION)))
    for key, default in SIMULATION.items():
        sim.setdefault(key, default)
    problem = schema.simulation_problem(sim)
    if problem:
        raise ScenarioError(problem)
    for key in ("start", "stop", "step"):
        sim[key] = float(sim[key])
    if sim["stop"] <= sim["start"]:
        raise ScenarioError("[simulation] stop = %r must be after start = %r" % (sim["stop"], sim["start"]))
    n = (sim["stop"] - sim["start"]) / sim["step"]
    if not math.isfinite(n) or abs(n - round(n)) > 1e-9 * max(1.0, n):  # inf: 1e308 - -1e308
        raise ScenarioError("[simulation] (stop - start) / step = %.12g is not a whole number of steps" % n)

    arm = _resolve_plant(out, base_dir)
    ctrl = out["controller"]
    if "type" not in ctrl:
        raise ScenarioError("[controller] type is missing: it must be %s" % schema.alternatives(CONTROLLER_TYPES))
    problem = schema.key_problem("controller", "type", ctrl["type"], schema.Choice(CONTROLLER_TYPES))
    if problem:
        raise ScenarioError(problem)
    if "fmu" not in ctrl:
        problem = arm.refusal(ctrl["type"])
        if problem:
            raise ScenarioError(problem)
        ctrl["fmu"] = arm.controller_fmus[ctrl["type"]]
    problem = arm.devices_refusal([d for d in schema.DEVICES if d in out])
    if problem:
        raise ScenarioError(problem)
    _resolve_devices(out, arm)
    if "fmu" not in scenario.get("plant", {}):
        try:
            arm.ensure_built(sim["fmi"])
        except Exception as exc:   # a build that fails is the scenario's problem, named in one line
            raise ScenarioError("building the FMUs of %s failed: %s" % (arm.title, exc)) from None
    for section in ("plant", "controller") + tuple(d for d in schema.DEVICES if d in out):
        problem = schema.key_problem(section, "fmu", out[section]["fmu"], schema.PATH)
        if problem:
            raise ScenarioError(problem)
        find_fmu(out[section]["fmu"], base_dir, sim["fmi"])
    out["reference"].setdefault("type", schema.default_type("reference"))
    out["disturbance"].setdefault("type", schema.default_type("disturbance"))
    out["noise"].setdefault("seed", 0)
    for section in schema.RATED:
        if section in out:
            factor(out, section)
    out["arm"] = arm.record()
    return out


def _resolve_plant(out, base_dir="."):
    """Check [plant]'s structural keys and put them first (`fmu`, then `links` or `model`, or the chain
    arm's `arm` / `urdf` keys, one order however the scenario was put together); returns the arm
    (harness.core.arms). A relative `urdf` is the scenario file's."""
    plant = out["plant"]
    _anchor_urdf(plant, base_dir)
    problem = schema.table_problem("plant", plant, schema.PLANT)
    if problem:
        raise ScenarioError(problem)
    try:
        arm = arms.describe(out)
        table = arm.plant_table(plant)
    except arms.ArmError as exc:
        raise ScenarioError(str(exc)) from None
    problem = arm.joint_problem(out)   # on the table as given: the first problem in the user's order
    if problem:
        raise ScenarioError(problem)
    out["plant"] = table
    return arm


def _anchor_urdf(plant, base_dir):
    """[plant] urdf made absolute: a relative one is the scenario file's (base_dir)."""
    if isinstance(plant.get("urdf"), str) and plant["urdf"]:
        plant["urdf"] = str((Path(base_dir) / Path(plant["urdf"]).expanduser()).resolve())


def expand_hardware(scenario, base_dir="."):
    """The scenario with its [hardware] preset's keys filled in where it does not give them (a copy;
    the scenario itself without a [hardware] table). The controller's `delay` (the sliding-mode
    FMUs' known loop delay, in controller samples) is the encoder's, converted from sensor samples."""
    hardware = scenario.get("hardware")
    if hardware is None:
        return scenario
    if not isinstance(hardware, dict):
        raise ScenarioError("[hardware] must be a table")
    bad = sorted(set(hardware) - set(schema.HARDWARE))
    if bad:
        raise ScenarioError("[hardware] unknown key(s) %s (keys: %s)" % (", ".join(bad), ", ".join(schema.HARDWARE)))
    if "preset" not in hardware:
        raise ScenarioError("[hardware] preset is missing: it must be %s"
                            % schema.alternatives(tuple(schema.HARDWARE_PRESETS)))
    problem = schema.table_problem("hardware", hardware, schema.HARDWARE)
    if problem:
        raise ScenarioError(problem)
    out = copy.deepcopy(scenario)
    plant = dict(scenario["plant"]) if isinstance(scenario.get("plant"), dict) else {}
    _anchor_urdf(plant, base_dir)
    try:
        arm = arms.describe({"plant": plant})   # the preset's torque limits are the arm's
    except arms.ArmError as exc:
        raise ScenarioError(str(exc)) from None
    for section, keys in arm.hardware(schema.HARDWARE_PRESETS[hardware["preset"]]).items():
        table = out.setdefault(section, {})
        if not isinstance(table, dict):
            raise ScenarioError("[%s] must be a table" % section)
        out[section] = dict(keys, **table)
    ctrl, sensor = out.get("controller", {}), out.get("sensor")
    if sensor is None:   # the exact preset: no encoder, no delay to know
        return out
    if arm.knows_delay() and "delay" not in ctrl and "fmu" not in ctrl and ctrl.get("type") in ("cv_smc", "rv_smc"):
        steps = [sensor.get("step", ctrl["step"]), ctrl["step"], sensor["delay"]]
        if all(schema.is_number(v) and v > 0 for v in steps[:2]) and schema.is_integer(steps[2]):
            ctrl["delay"] = round(steps[2] * steps[0] / steps[1])
    return out


def _resolve_devices(out, arm):
    """[sensor] and [actuator], where given: their FMU and their step [s] first. The sensor samples
    at the controller's step unless told otherwise, the actuator at the plant's (the base step)."""
    steps = {"sensor": out["controller"].get("step", out["simulation"]["step"]),
             "actuator": out["simulation"]["step"]}
    for section in schema.DEVICES:
        if section in out:
            table = out[section]
            out[section] = dict({"fmu": table.get("fmu", arm.device_fmus[section]),
                                 "step": table.get("step", steps[section])},
                                **{k: v for k, v in table.items() if k not in ("fmu", "step")})


def factor(scenario, section):
    """The multiple of [simulation] step that a section's component steps at: its `step` [s] over
    the base step, 1 without one (harness.cosim.diagram.factor; ScenarioError in one line)."""
    table, sim = scenario[section], scenario["simulation"]
    if "step" not in table:
        return 1
    problem = schema.key_problem(section, "step", table["step"], schema.POSITIVE)
    if problem:
        raise ScenarioError(problem)
    try:
        return diagram.factor("[%s] step" % section, float(table["step"]), sim["step"], sim["stop"] - sim["start"])
    except diagram.ConfigError as exc:
        raise ScenarioError(str(exc)) from None


def n_steps(sim):
    """The number of steps of a [simulation] table (harness.cosim.diagram.n_steps)."""
    return diagram.n_steps(sim["start"], sim["stop"], sim["step"])


def dump(scenario):
    """The scenario as TOML text (floats written exactly)."""
    import tomli_w

    ordered = {k: scenario[k] for k in TOP_KEYS if k in scenario}
    ordered.update({k: scenario[k] for k in SECTIONS if k in scenario})
    return tomli_w.dumps(ordered)


# Scenario keys whose value is a file path (a relative one is relative to the scenario file).
PATH_KEYS = (("reference", "path"), ("plant", "urdf"), ("plant", "fmu"), ("controller", "fmu"), ("sensor", "fmu"),
             ("actuator", "fmu"))


def anchor_paths(assignments, base_dir):
    """--set assignments with relative file paths made absolute against base_dir.

    A path a user types on the command line is relative to the current folder,
    one written in a campaign file relative to that file, whatever scenario the
    assignment lands in. An FMU given by bare name (no folder) stays a name:
    it is looked up next to the scenario and in the project's fmus/.
    """
    out = []
    for assignment in assignments:
        section, key, value = parse_set(assignment)
        if (section, key) in PATH_KEYS and isinstance(value, str) and value:
            p = Path(value)
            bare_fmu = key == "fmu" and len(p.parts) == 1
            if not p.is_absolute() and not bare_fmu:
                assignment = setting("%s.%s" % (section, key), str((Path(base_dir) / p).resolve()))
        out.append(assignment)
    return out

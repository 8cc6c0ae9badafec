"""Scenarios: TOML files (or built-in names) resolved into a complete, checked dict.

Sections: [simulation] start, stop, step [s], ordering, decimation (store
every n-th communication point), on_singular ("fail": a run in which the
controller raised `singular` is failed; "warn": it stays ok); [plant] and [controller] the FMUs'
parameters by their FMU names ([controller] also `type`, and either may
name its `fmu` file); [reference], [disturbance], [noise] (see
harness.signals). Optional top-level `name` and `description`.

A resolved scenario lists every value the run used, FMU start values
included, so writing it back (`dump`) and running that file reproduces
the run bit for bit.
"""

import copy
import math
import tomllib
from pathlib import Path

from . import build, thesis

SECTIONS = ("simulation", "plant", "controller", "reference", "disturbance", "noise")
TOP_KEYS = ("name", "description")
SIMULATION = {"start": 0.0, "stop": 1.0, "step": 1e-4, "ordering": "gauss-seidel", "decimation": 1,
              "on_singular": "fail"}
CONTROLLER_FMUS = {"cv_smc": "CvSmc.fmu", "rv_smc": "RvSmc.fmu", "sfc": "Sfc.fmu", "pid": "Pid.fmu"}
PLANT_FMU = "Manipulator.fmu"


class ScenarioError(ValueError):
    """The scenario is malformed; the message names the section and key."""


def builtin_names():
    return thesis.names()


def load(source):
    """A scenario dict from a built-in name (thesis/...) or a TOML file path.

    Returns (scenario, base_dir): relative paths inside resolve against base_dir.
    """
    text = str(source)
    if text.startswith("thesis/") and not Path(text).exists():
        parts = text.split("/")
        if len(parts) != 4:
            raise ScenarioError("built-in scenarios are named thesis/<problem>/<variant>/<controller>, "
                                "got %r" % text)
        try:
            return thesis.scenario(*parts[1:]), Path.cwd()
        except KeyError:
            raise ScenarioError(
                "unknown built-in scenario %r: problem in {%s}, variant in {%s}, controller in {%s}"
                % (text, ", ".join(thesis.PROBLEMS), ", ".join(thesis.VARIANTS),
                   ", ".join(thesis.CONTROLLERS))) from None
    path = Path(text)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError("cannot read scenario %s: %s (not a file, nor a built-in name "
                            "thesis/<problem>/<variant>/<controller>)" % (path, exc.strerror or exc)) from None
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


def find_fmu(name, base_dir):
    """An FMU file: absolute, relative to the scenario, or one of the project's fmus/."""
    p = Path(name)
    for candidate in ([p] if p.is_absolute() else [Path(base_dir) / p, build.FMU_DIR / p]):
        if candidate.is_file():
            return candidate.resolve()
    raise ScenarioError("FMU file %r not found (looked in %s and %s; run `python -m harness build`?)"
                        % (name, base_dir, build.FMU_DIR))


def _number(section, key, value, positive=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError("[%s] %s = %r must be a finite number" % (section, key, value))
    if positive and value <= 0:
        raise ScenarioError("[%s] %s = %r must be positive" % (section, key, value))
    return float(value)


def resolve(scenario, base_dir="."):
    """Check a scenario and fill every default; returns a new dict.

    FMU start values are filled in by harness.run once the FMUs are read.
    """
    if not isinstance(scenario, dict):
        raise ScenarioError("a scenario is a TOML table")
    unknown = sorted(set(scenario) - set(SECTIONS) - set(TOP_KEYS))
    if unknown:
        raise ScenarioError("unknown section(s) %s (sections: %s)" % (", ".join(unknown), ", ".join(SECTIONS)))
    out = {k: scenario[k] for k in TOP_KEYS if k in scenario}
    for section in SECTIONS:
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
    sim["start"] = _number("simulation", "start", sim["start"])
    sim["stop"] = _number("simulation", "stop", sim["stop"])
    sim["step"] = _number("simulation", "step", sim["step"], positive=True)
    if sim["stop"] <= sim["start"]:
        raise ScenarioError("[simulation] stop = %r must be after start = %r" % (sim["stop"], sim["start"]))
    if sim["ordering"] not in ("gauss-seidel", "jacobi"):
        raise ScenarioError("[simulation] ordering = %r is not gauss-seidel or jacobi" % sim["ordering"])
    if sim["on_singular"] not in ("fail", "warn"):
        raise ScenarioError("[simulation] on_singular = %r is not fail or warn" % sim["on_singular"])
    dec = sim["decimation"]
    if isinstance(dec, bool) or not isinstance(dec, int) or dec < 1:
        raise ScenarioError("[simulation] decimation = %r must be a positive integer" % dec)
    n = (sim["stop"] - sim["start"]) / sim["step"]
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise ScenarioError("[simulation] (stop - start) / step = %.12g is not a whole number of steps" % n)

    ctrl = out["controller"]
    kind = ctrl.get("type")
    if kind not in CONTROLLER_FMUS:
        raise ScenarioError("[controller] type = %r is not one of %s" % (kind, ", ".join(CONTROLLER_FMUS)))
    ctrl.setdefault("fmu", CONTROLLER_FMUS[kind])
    out["plant"].setdefault("fmu", PLANT_FMU)
    for section in ("plant", "controller"):
        if not isinstance(out[section]["fmu"], str):
            raise ScenarioError("[%s] fmu must be a file name" % section)
        find_fmu(out[section]["fmu"], base_dir)
    out["reference"].setdefault("type", "point")
    out["disturbance"].setdefault("type", "none")
    out["noise"].setdefault("seed", 0)
    return out


def n_steps(sim):
    return int(round((sim["stop"] - sim["start"]) / sim["step"]))


def dump(scenario):
    """The scenario as TOML text (floats written exactly)."""
    import tomli_w

    ordered = {k: scenario[k] for k in TOP_KEYS if k in scenario}
    ordered.update({k: scenario[k] for k in SECTIONS if k in scenario})
    return tomli_w.dumps(ordered)

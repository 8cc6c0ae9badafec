"""A controller's gains as one knob: time scaling ([controller] time_scale), and gains files.

Time scaling (docs/study.md, "One settling time for every controller": a fair comparison). A gain with time exponent n (the
FMU declares it: fmu_runtime.model_description.tool_annotation, read by
harness.core.schema) is set to base * a^n for `[controller] time_scale = a`:
the loop's response is then, as far as the plant allows, the base response
run a times faster. For the feedback-linearised PID and SFC with an exact
model that is exact in continuous time (every closed-loop pole times a);
gravity and the Coriolis terms, which a sliding-mode law does not cancel,
do not scale, so for the SMCs it is a family of tunings, not an identity.

The base is the gains the scenario sets, or the FMU's defaults. A resolved
scenario records `time_scale`, the base (`base_gains`) and the scaled gains
it set; reading it back recomputes the scaled gains from the base, and a
scaled gain that disagrees (edited by hand) is refused.

A gains file (`tune`'s tuned.toml) holds one table per problem and
controller, `[regulation.cv_smc] lam = ..., k = ...`, with the gains by
their FMU names and what the tuner measured beside them.
"""

import math
import tomllib
from pathlib import Path

from . import schema

# What a gains file's table may hold besides the gains: the tuner's record of how it got them.
RECORD_KEYS = ("time_scale", "settling_time", "worst_start", "settling_time_ideal", "settling_time_initial",
               "evaluations", "status", "target")


class GainsError(ValueError):
    """A malformed time scaling or gains file; one line."""


def time_exponents(declared):
    """{gain: n} of a controller FMU's parameters ({name: schema.Parameter})."""
    return {name: p.time_exponent for name, p in declared.items() if p.time_exponent is not None}


def scale(base, exponents, a):
    """{gain: base[gain] * a^n}: the gains of a loop a times faster (inf where a^n overflows)."""
    out = {}
    for name, value in base.items():
        try:
            factor = a ** exponents[name]
        except OverflowError:
            factor = math.inf
        out[name] = float(value) * factor
    return out


def apply_time_scale(table, declared):
    """Scale a resolved [controller] table's gains in place by its time_scale (if it has one).

    table holds every parameter (FMU defaults filled in); declared the FMU's
    {name: Parameter}. Records base_gains; GainsError on a malformed base or
    a scaled gain that disagrees with it.
    """
    if "time_scale" not in table:
        if "base_gains" in table:
            raise GainsError("[controller] base_gains is given without time_scale")
        return table
    a = table["time_scale"]  # checked by harness.core.schema: finite and > 0
    exponents = time_exponents(declared)
    if not exponents:
        raise GainsError("[controller] time_scale: %s declares no time-scaled gain" % Path(table["fmu"]).name)
    if "base_gains" in table:
        base = table["base_gains"]
        if not isinstance(base, dict):
            raise GainsError("[controller] base_gains = %s must be a table of gains" % schema.as_toml(base))
        wrong = sorted(set(base) ^ set(exponents))
        if wrong:
            raise GainsError("[controller] base_gains must hold exactly the time-scaled gains %s (not: %s)"
                             % (", ".join(sorted(exponents)), ", ".join(wrong)))
        for name, value in base.items():
            problem = declared[name].problem("controller", value)
            if problem:
                raise GainsError(problem.replace("[controller] %s" % name, "[controller] base_gains.%s" % name, 1))
        scaled = scale(base, exponents, a)
        for name, value in scaled.items():
            if name in table and table[name] != value:
                raise GainsError("[controller] %s = %s disagrees with base_gains.%s x time_scale^%d = %s: edit "
                                 "base_gains or time_scale, not the scaled gain"
                                 % (name, schema.as_toml(table[name]), name, exponents[name], schema.as_toml(value)))
    else:
        base = {name: table[name] for name in exponents}
        scaled = scale(base, exponents, a)
    for name, value in scaled.items():
        if not math.isfinite(value):
            raise GainsError("[controller] time_scale = %s makes %s = %s x %s^%d overflow"
                             % (schema.as_toml(a), name, schema.as_toml(base[name]), schema.as_toml(a),
                                exponents[name]))
        problem = declared[name].problem("controller", value)
        if problem:
            raise GainsError("%s (time_scale = %s)" % (problem, schema.as_toml(a)))
    table.update(scaled)
    table["base_gains"] = dict(base)
    return table


def read(path):
    """A gains file: {problem: {controller: {key: value}}} as written (tomllib); GainsError if unreadable."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GainsError("cannot read gains file %s: %s" % (path, exc.strerror or exc)) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise GainsError("gains file %s is not valid TOML: %s" % (path, exc)) from None
    for problem, table in data.items():
        if not isinstance(table, dict) or not all(isinstance(t, dict) for t in table.values()):
            raise GainsError("gains file %s: [%s] must hold one table per controller, [%s.<controller>]"
                             % (path, problem, problem))
    return data


def gains_of(entry):
    """The gains of one controller's table of a gains file: every key but the tuner's record."""
    return {k: v for k, v in entry.items() if k not in RECORD_KEYS}

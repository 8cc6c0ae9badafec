"""A random call-sequence machine for one FMU: legal and illegal FMI calls against support.fmi_standard.

`Calls.of(path, strict)` builds a hypothesis RuleBasedStateMachine for the FMU at `path` (either
FMI version). Each rule makes one FMI call (or two: a deserialization and the restore of what
it gave), classifies it with the model of the standard (legal, illegal, or a case the standard
leaves open, which is skipped) and checks the answer: a legal call succeeds (OK or Warning, no
Error logged), an illegal one is refused (support.fmi_standard.refusal), nothing is ever Fatal,
and whatever was refused, the outputs are those of a clean run: the reference trajectory, the
outputs at initialization and after each doStep(k h, h) from the start values, computed once
by a separate instance. strict: the first violation fails the example (hypothesis shrinks it);
otherwise (a survey) each violation is counted by kind and the instance replaced by a new one.

Run as `python -m support.fmi_calls FMU [--survey] [--examples N] [--steps N]` (tests/ on the
path): one FMU's machine in its own process, so that a crash shows as that process's exit
status; it prints one line `SUMMARY {json}`.
"""

import collections
import json
import math
import os
import struct
import sys

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, precondition, rule, run_state_machine_as_test

from harness.cosim.model_info import ModelInfo
from support import fmi_standard as std
from support.fmi_call_values import StateRules, ValueRules
from support.fmi_raw import ERROR, RawFMU

H = 1e-4                                  # the communication step, s
FATAL = 4
_KIND = {"Real": "real", "Float64": "real", "Integer": "integer", "Int32": "integer",
         "Boolean": "boolean", "String": "string"}
_BAD_REAL = (math.nan, math.inf, -math.inf)
_BAD_H = (0.0, -H, math.nan, math.inf, -1.0)
_BAD_T = (2 * H, -2 * H, 1.0, math.nan, math.inf)


class Violation(AssertionError):
    """A call the model of the standard says should have been answered otherwise."""


def _bits(value):
    return struct.pack("<d", value) if isinstance(value, float) else value


class Calls(ValueRules, StateRules, RuleBasedStateMachine):
    """The machine; `of` makes the per-FMU subclass with its FMU, variables and reference."""

    raw = None          # RawFMU
    strict = True
    counts = None       # collections.Counter: (what, kind) -> n

    @classmethod
    def of(cls, path, strict=True, trace=None, steps=40):
        raw = RawFMU(path, trace)
        info = ModelInfo.of(path)
        variables = [v for v in raw.md.modelVariables]
        outputs = [v for v in variables if v.causality == "output"]
        body = dict(raw=raw, strict=strict, counts=collections.Counter(), variables=variables,
                    by_name={v.name: v for v in variables},
                    outputs=outputs, inputs=[v for v in variables if v.causality == "input"],
                    choices={n: p.choices for n, p in info.parameters.items() if p.choices},
                    unknown_vr=max(v.valueReference for v in variables) + 1000)
        machine = type("Calls_" + raw.md.modelName, (cls,), body)
        machine.reference, machine.own_bytes = machine._reference(steps)
        machine.foreign = _state_bytes(RawFMU(_sibling(path)))
        return machine

    # --- the reference trajectory -----------------------------------------------------

    @classmethod
    def _reference(cls, n_steps):
        raw = cls.raw
        raw.instantiate()
        if raw.version == 2:
            raw.setup_experiment(0.0)
        raw.enter_init(0.0)
        raw.exit_init()
        rows = [cls._outputs_now()]
        _, handle = raw.get_state()
        _, own = raw.serialize(handle)
        raw.free_state(handle)
        for k in range(n_steps):
            cls._set_start_inputs()
            assert raw.do_step(k * H, H) <= 1, "a clean run failed at step %d" % k
            rows.append(cls._outputs_now())
        raw.free_instance()
        return rows, own

    @classmethod
    def _outputs_now(cls):
        row = {}
        for kind in ("real", "boolean"):
            vs = [v for v in cls.outputs if _KIND[v.type] == kind]
            if vs:
                _, values = cls.raw.get(kind, [v.valueReference for v in vs])
                row.update((v.valueReference, _bits(x)) for v, x in zip(vs, values))
        return row

    @classmethod
    def _set_start_inputs(cls):
        if cls.inputs:
            return cls.raw.set("real", [v.valueReference for v in cls.inputs], [float(v.start) for v in cls.inputs])
        return 0

    # --- the model's state ------------------------------------------------------------

    @initialize()
    def start(self):
        self.state = "start"
        self.underlying = None        # in "error": the state before the refusal
        self.latched = False          # a refused set: the next doStep must be refused
        self.k = 0                    # doSteps completed: the reference row the outputs are at
        self.fresh = True             # the outputs are the reference's (no tunable set since a step)
        self.saved = []               # [c_void_p handle, state, k, fresh]
        self.counts["sequences"] += 1

    def teardown(self):
        if getattr(self, "state", "start") != "start":
            self._drop_instance()

    def _drop_instance(self):
        if self.state == "abandoned":
            self.state = "start"
            return
        for entry in self.saved:
            self.raw.free_state(entry[0])
        self.saved = []
        self.raw.free_instance()
        self.state = "start"

    def _judge(self, function):
        if self.state == "error":
            return std.after_refusal(self.raw.version, function, self.underlying)
        return std.allowed(self.raw.version, function, self.state)

    def _phase(self):
        return self.underlying if self.state == "error" else self.state

    # --- checking one call ---------------------------------------------------------------

    def _call(self, kind, expect, fn, *args, function=None):
        """Make a call expected "legal" or "illegal"; returns (status, result, refused?)."""
        mark = len(self.raw.log)
        result = fn(*args)
        status, rest = (result, None) if isinstance(result, int) else (result[0], result[1])
        logged = [s for s, _ in self.raw.log[mark:]]
        errors = any(s >= ERROR for s in logged)
        self.counts[("calls", kind)] += 1
        if status >= FATAL or FATAL in logged:
            # FMI: after fmi2Fatal / fmi3Fatal no call at all, not even FreeInstance (pythonfmu has by
            # then released the instance's Python objects: freeing it can crash): abandon it
            self.saved, self.state = [], "abandoned"
            return self._violation("fatal", kind, status, mark)
        if expect == "legal":
            if status > std.WARNING or errors:
                return self._violation("legal call failed", kind, status, mark)
            return status, rest, False
        self.counts[("illegal", kind)] += 1
        statuses, latches = std.refusal(self.raw.version, function or kind.split(":")[0])
        if kind.startswith("latched"):
            statuses, latches = std.LATCHED_STEP[self.raw.version], False
        if status not in statuses or not errors:
            return self._violation("not refused", kind, status, mark)
        self.counts[("refused", kind)] += 1
        if self.state != "error":
            self.underlying, self.state = self.state, "error"
        self.latched = self.latched or latches
        return status, rest, True

    def _violation(self, what, kind, status, mark):
        messages = "; ".join("[%d] %s" % m for m in self.raw.log[mark:])[:400]
        self.counts[("violation", "%s: %s" % (what, kind))] += 1
        if self.strict:
            raise Violation("%s: %s in state %s (underlying %s, latched %s), status %d; logged: %s"
                            % (what, kind, self.state, self.underlying, self.latched, status, messages or "nothing"))
        self._drop_instance()
        return status, None, None

    def _check_outputs(self, vrs, values, after):
        """Outputs read back: those of the reference at step k, bit for bit, when they should be."""
        if self.state == "start" or not self.fresh:
            return
        row = self.reference[self.k]
        for vr, value in zip(vrs, values):
            if vr in row and _bits(value) != row[vr]:
                self._violation("outputs changed", "%s (vr %d: %r, clean run %r)"
                                % (after, vr, value, row[vr]), 0, len(self.raw.log))
                return

    # --- rules: the life cycle ---------------------------------------------------------------

    @precondition(lambda self: self.state == "start")
    @rule(depth=st.sampled_from(["instantiated", "init", "step", "step", "step"]), n=st.integers(0, 6))
    def instantiate(self, depth, n):
        """A new instance, taken legally (mostly) into Step Mode and n steps on: the misuse starts there."""
        self.raw.instantiate()
        self.counts[("calls", "instantiate")] += 1
        self.state, self.underlying, self.latched, self.k, self.fresh = "instantiated", None, False, 0, True
        if depth != "instantiated":
            if self.raw.version == 2:
                self.life_cycle("setup_experiment")
            self.life_cycle("enter_init")
        if depth == "step" and self.state == "init":
            self.life_cycle("exit_init")
            self.run_steps(n)

    @precondition(lambda self: self.state != "start")
    @rule()
    def free_instance(self):
        self._drop_instance()

    @precondition(lambda self: self.state != "start")
    @rule(function=st.sampled_from(["setup_experiment", "enter_init", "exit_init", "terminate", "reset"]))
    def life_cycle(self, function):
        if function == "setup_experiment" and self.raw.version == 3:
            return
        expect = self._judge(function)
        if expect == std.GRAY:
            return
        legal = expect == std.ALLOWED
        args = (0.0,) if function in ("setup_experiment", "enter_init") else ()
        kind = function if legal else "%s@%s" % (function, self._phase())
        _, _, refused = self._call(kind, "legal" if legal else "illegal", getattr(self.raw, function), *args,
                                   function=function)
        if not legal or refused is None:
            return
        nxt = {"enter_init": "init", "exit_init": "step", "terminate": "terminated", "reset": "instantiated"}
        self.state = nxt.get(function, self.state)
        if function == "reset":
            self.underlying, self.latched, self.k, self.fresh = None, False, 0, True

    @precondition(lambda self: self.state in ("instantiated", "init"))
    @rule()
    def initialize_fmu(self):
        """A master's initialization, call by call: setupExperiment (FMI 2.0), enter, exit."""
        if self.state == "instantiated":
            if self.raw.version == 2:
                self.life_cycle("setup_experiment")
            self.life_cycle("enter_init")
        if self.state == "init":
            self.life_cycle("exit_init")

    @precondition(lambda self: self.state == "step")
    @rule(n=st.integers(1, 8))
    def run_steps(self, n):
        """n legal doSteps, each from the start inputs (the reference run's)."""
        for _ in range(n):
            if self.state == "step":
                self.do_step("legal", 0)

    @precondition(lambda self: self.state != "start")
    @rule(variant=st.sampled_from(["legal"] * 4 + ["h"] + ["t"]), pick=st.integers(0, 4))
    def do_step(self, variant, pick):
        t, h = self.k * H, H
        if variant == "h":
            h = _BAD_H[pick]
        elif variant == "t":
            if self.raw.version == 3 and self.k == 0:
                return    # pythonfmu3 0.3.4 drops the start time: the first doStep's time cannot be checked
            t = t + _BAD_T[pick]
        expect = self._judge("do_step")
        if self.state == "error" and self.latched:
            expect, kind = std.FORBIDDEN, "latched:do_step"
        elif expect == std.FORBIDDEN:
            kind = "do_step@%s" % self._phase()
        elif expect == std.ALLOWED and variant != "legal":
            expect, kind = std.FORBIDDEN, "do_step:bad_%s" % variant
        else:
            kind = "do_step"
        if expect == std.GRAY or (kind == "do_step" and self.k + 1 >= len(self.reference)):
            return
        if kind == "do_step":
            self._call("set:start_inputs", "legal", self._set_start_inputs)
            if self.state == "start":
                return
        _, _, refused = self._call(kind, "legal" if expect == std.ALLOWED else "illegal", self.raw.do_step, t, h,
                                   function="do_step")
        if kind == "do_step" and refused is False:
            self.k, self.fresh = self.k + 1, True
            self._check_outputs(*self._read_outputs(), after="doStep")
        elif refused:
            self._check_outputs(*self._read_outputs(), after="a refused " + kind)

    def _read_outputs(self):
        """All outputs (Real, Boolean) when a getter is legal now, else nothing."""
        if self._judge("get") != std.ALLOWED:
            return [], []
        vrs, values = [], []
        for kind in ("real", "boolean"):
            vs = [v.valueReference for v in self.outputs if _KIND[v.type] == kind]
            if vs and self.state != "start":
                status, got, _ = self._call("get:outputs", "legal", self.raw.get, kind, vs)
                if got is None:
                    return [], []
                vrs += vs
                values += [_bits(x) if kind == "real" else x for x in got]
        return vrs, values


def _sibling(path):
    """Another FMU of the same folder (the next by name): its states are foreign to `path`'s."""
    from pathlib import Path

    path = Path(path)
    names = sorted(p for p in path.parent.glob("*.fmu"))
    return names[(names.index(path) + 1) % len(names)]


def _state_bytes(raw):
    """The serialized FMU state of an FMU right after a clean initialization."""
    raw.instantiate()
    if raw.version == 2:
        raw.setup_experiment(0.0)
    raw.enter_init(0.0)
    raw.exit_init()
    _, handle = raw.get_state()
    _, data = raw.serialize(handle)
    raw.free_state(handle)
    raw.free_instance()
    return data


def run(path, strict=True, examples=30, steps=40, derandomize=True, trace=None):
    """Run one FMU's machine; returns (failure text or None, counts)."""
    machine = Calls.of(path, strict=strict, trace=trace, steps=steps + 1)
    config = settings(max_examples=examples, stateful_step_count=steps, deadline=None, database=None,
                      derandomize=derandomize, suppress_health_check=list(HealthCheck), print_blob=False,
                      report_multiple_bugs=False)
    failure = None
    machine.counts["fmi_calls"] = 0
    try:
        run_state_machine_as_test(machine, settings=config)
    except Violation as exc:
        failure = "\n".join([str(exc)] + list(getattr(exc, "__notes__", [])))
    machine.counts["fmi_calls"] = machine.raw.calls
    return failure, machine.counts


def summary(counts):
    """The counts as JSON-able: sequences, calls, illegal calls, refused, violations by kind."""
    out = {"sequences": counts["sequences"], "fmi_calls": counts["fmi_calls"], "calls": 0, "illegal": 0,
           "refused": 0, "violations": {}}
    for key, n in counts.items():
        if isinstance(key, tuple):
            what, kind = key
            if what == "violation":
                out["violations"][kind] = n
            else:
                out[what] = out[what] + n
    return out


def main(argv):
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu")
    parser.add_argument("--survey", action="store_true", help="count every violation instead of failing")
    parser.add_argument("--examples", type=int, default=30)
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--random", action="store_true", help="random sequences (default: derandomized)")
    parser.add_argument("--trace", help="write every call to this file before making it")
    args = parser.parse_args(argv)
    trace = open(args.trace, "w", buffering=1) if args.trace else None
    failure, counts = run(args.fmu, strict=not args.survey, examples=args.examples, steps=args.steps,
                          derandomize=not args.random, trace=trace)
    if failure:
        print("VIOLATION " + failure)
    print("SUMMARY " + json.dumps(summary(counts)), flush=True)
    sys.exit(1 if failure else 0)


if __name__ == "__main__":
    main(sys.argv[1:])

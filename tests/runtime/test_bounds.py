"""The declared bounds (fmu_runtime/bounds.py): the one check, and every refusal an FMU gives for a
declared parameter out of its bounds, against a golden list.

For every FMU class (in-process, as pythonfmu instantiates it), for every combination of its
String choices: each Real and Integer parameter set, in initialization mode, below its minimum,
at it (the strict bound), to NaN and +-inf; each String choice to a value it does not allow; a
String without choices to a file that does not exist; then exitInitializationMode. What the
instance logs at Warning or Error is compared with refusals.json, which was written from the
code before the bounds were checked by the base (`python tests/runtime/test_bounds.py --write`
rewrites it).
"""

import importlib
import itertools
import json
import math
import sys
from pathlib import Path

import pytest

from fmu_runtime.bounds import Bound, refusal
from harness.fmus import build

GOLDEN = Path(__file__).with_name("refusals.json")
NAN, INF = math.nan, math.inf


def _classes():
    seen = {}
    for spec in build.SPECS:
        seen[spec.identifier] = getattr(importlib.import_module(spec.module), spec.identifier)
    return seen


def _probe(cls):
    """The names and declared minima of a fresh instance's parameters, by kind, and its choices."""
    slave = cls(instance_name="golden")
    params = slave._parameter_vrs
    minima = slave._declared.minimums
    reals = [(n, minima.get(n)) for vr, n in slave._real_names.items() if vr in params]
    ints = [(n, minima.get(n)) for vr, n in slave._int_names.items() if vr in params]
    strings = [n for vr, n in slave._string_names.items() if vr in params]
    return reals, ints, strings, dict(slave._declared.choices)


def _run(cls, strings, reals=None, ints=None, bad_strings=None):
    """The messages (status, text) of one instance set so and initialized."""
    slave = cls(instance_name="golden")
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    by_name = {n: vr for vr, n in slave._string_names.items()}
    for name, value in {**strings, **(bad_strings or {})}.items():
        slave.set_string([by_name[name]], [value])
    for kind, values, names in (("real", reals, slave._real_names), ("int", ints, slave._int_names)):
        vrs = {n: vr for vr, n in names.items()}
        for name, value in (values or {}).items():
            (slave.set_real if kind == "real" else slave.set_integer)([vrs[name]], [value])
    slave.exit_initialization_mode()
    return [[m.status.name, m.msg] for m in slave.log_queue if m.status.name in ("warning", "error")]


def _cases_combos(cls):
    choices = _probe(cls)[3]
    return [dict(zip(choices, values)) for values in itertools.product(*choices.values())]


def _cases(cls):
    reals, ints, strings, choices = _probe(cls)
    combos = _cases_combos(cls)
    for combo in combos:
        label = ",".join("%s=%s" % kv for kv in combo.items())
        yield "%s [%s] defaults" % (cls.__name__, label), dict(strings=combo)
        for name, minimum in reals:
            values = [NAN, INF, -INF]
            if minimum is not None:
                values = [minimum - 1.0, float(minimum), -1e-300 + minimum, 1.0, 1e300] + values
            for value in values:
                yield ("%s [%s] %s=%r" % (cls.__name__, label, name, value),
                       dict(strings=combo, reals={name: value}))
        for name, minimum in ints:
            if minimum is not None:
                for value in (int(minimum) - 1, int(minimum)):
                    yield ("%s [%s] %s=%r" % (cls.__name__, label, name, value),
                           dict(strings=combo, ints={name: value}))
        for name in strings:
            bad = "no-such-%s" % name if name in choices else "/no/such/dir/reference.csv"
            yield ("%s [%s] %s=%r" % (cls.__name__, label, name, bad),
                   dict(strings=combo, bad_strings={name: bad}))


# rules of several parameters together, beside the bounds of one
EXTRA = {
    "PoseTrajectory": [dict(reals=dict(qw=0.0, qx=0.0, qy=0.0, qz=0.0)),
                       dict(reals=dict(qw=1e-10, qx=0.0, qy=0.0, qz=0.0))],
    "Actuator": [dict(ints=dict(bits=8), reals=dict(tau_max=0.0)), dict(ints=dict(bits=1))],
    # a quantiser needs every joint's limit: one joint's own limit alone is not enough
    "Actuator6": [dict(ints=dict(bits=8), reals=dict(tau_max1=5.0)),
                  dict(ints=dict(bits=8), reals={"tau_max%d" % i: 5.0 for i in range(1, 7)})],
    "Encoder": [dict(reals=dict(cutoff=1e9))],
}


def refusals():
    """Every case's messages, keyed by a label naming the FMU, its choices and the value set."""
    out = {}
    for cls in _classes().values():
        for label, case in _cases(cls):
            out[label] = _run(cls, **case)
        for i, case in enumerate(EXTRA.get(cls.__name__, ())):
            for combo in _cases_combos(cls):
                out["%s [%s] extra %d" % (cls.__name__, ",".join("%s=%s" % kv for kv in combo.items()), i)] = \
                    _run(cls, strings=combo, **case)
    return out


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text())


def test_every_refusal_is_the_golden_one(golden):
    got = refusals()
    assert sorted(got) == sorted(golden)
    changed = [label for label in golden if got[label] != golden[label]]
    assert not changed, "\n".join("%s:\n  was %r\n  now %r" % (k, golden[k], got[k]) for k in changed[:20])


def test_the_golden_list_refuses_something_of_every_fmu(golden):
    refused = {label.split(" ")[0] for label, messages in golden.items() if messages}
    assert refused == set(_classes())


def test_a_bound_is_inclusive_unless_strict():
    assert refusal("k", 0.0, 0.0) is None
    assert refusal("k", -1.0, 0.0) == "k = -1.0 must not be negative"
    assert refusal("lam", 0.0, 0.0, Bound(strict=True)) == "lam = 0.0 must be positive"
    assert refusal("lam", 1e-300, 0.0, Bound(strict=True)) is None


def test_an_upper_bound_and_a_bound_of_two_sides():
    delta = Bound(maximum=1.0, strict_max=True)
    assert refusal("delta", 0.0, 0.0, delta) is None
    assert refusal("delta", 1.0, 0.0, delta) == "delta = 1.0 must be >= 0.0 and < 1.0"
    assert refusal("x", 3.0, 1.0, Bound(maximum=2.0)) == "x = 3.0 must be >= 1.0 and <= 2.0"
    assert refusal("x", 3.0, None, Bound(maximum=2.0)) == "x = 3.0 must be <= 2.0"


def test_the_message_is_the_declarations():
    bound = Bound(strict=True, message="%s = %r: a mass or length must be positive")
    assert refusal("m1", 0.0, 0.0, bound) == "m1 = 0.0: a mass or length must be positive"


def test_a_real_must_be_finite_and_a_choice_one_of_its_values():
    for value in (NAN, INF, -INF):
        assert refusal("g", value) == "g = %r is not finite" % value
        assert refusal("k", value, 0.0).endswith("is not finite")
    assert refusal("n", 10 ** 400, 0) is None           # an int is always finite
    assert refusal("rate", "smooth", choices=("exact", "difference")) == (
        "rate = 'smooth' must be one of exact, difference")
    assert refusal("rate", "exact", choices=("exact", "difference")) is None
    assert refusal("table_file", "any.csv") is None


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    GOLDEN.write_text(json.dumps(refusals(), indent=1, sort_keys=True) + "\n")


# the arm FMUs of the UR5's table (support.chain_tables), against the golden refusals of the UR5's own
UR5_ARMS = {"Ur5Table": "Ur5", "Ur5TableQuatSmc": "QuatSmc", "Ur5TableRvSmc": "RvSmc6"}


def _arm_classes():
    from support import chain_tables

    return {cls.__name__: cls for cls in chain_tables.arm_classes().values()}


@pytest.mark.parametrize("arm, ur5", UR5_ARMS.items())
def test_the_ur5_tables_arm_fmus_refuse_as_the_ur5s(golden, arm, ur5):
    cls = _arm_classes()[arm]
    got = {label.replace(arm, ur5, 1): _run(cls, **case) for label, case in _cases(cls)}
    assert got == {label: messages for label, messages in golden.items() if label.split(" ")[0] == ur5}


@pytest.mark.parametrize("arm", ["Arm7", "Arm7QuatSmc", "Arm7RvSmc"])
def test_the_7_joint_arms_fmus_refuse_every_non_finite_or_negative_parameter(arm):
    cls = _arm_classes()[arm]
    cases = 0
    for label, case in _cases(cls):
        (name, value), = case.get("reals", {"": 0.0}).items()
        minimum = dict(_probe(cls)[0]).get(name)
        if not math.isfinite(value) or (minimum is not None and value < minimum):
            cases += 1
            assert any(name in text for _, text in _run(cls, **case)), label
    assert cases > 40

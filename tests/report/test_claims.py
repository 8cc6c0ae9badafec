"""The claims table is computed: synthetic runs where each claim clearly holds, clearly fails, or partly."""

import numpy as np
import pytest

from harness.report import claims
from harness.core.series import RunData
from tests.support.claim_runs import dataset


def verdicts(runs):
    return {c["id"]: c["verdict"] for c in claims.evaluate(runs)}


def test_every_claim_holds_on_supporting_data():
    table = claims.evaluate(dataset(True))
    assert [c["id"] for c in table] == list("abcdef")
    assert {c["id"]: c["verdict"] for c in table} == dict.fromkeys("abcdef", "holds")
    for c in table:
        assert c["evidence"] and c["rule"] and c["claim"]
    a = next(c for c in table if c["id"] == "a")
    assert "CV-SMC 0.300 s" in a["evidence"]
    c = next(c for c in table if c["id"] == "c")
    assert c["numbers"]["ratios"]["cv_smc/sfc"] == pytest.approx(0.1)
    f = next(c for c in table if c["id"] == "f")
    assert f["numbers"]["pid"]["ratio"] == pytest.approx(3.0)


def test_no_claim_holds_on_contrary_data():
    assert verdicts(dataset(False)) == dict.fromkeys("abcdef", "does not hold")


def test_partly_and_failed_runs():
    over = {("regulation", "ideal", "pid"): {"settling_time": 0.9},           # (a): 3 of 4 in time
            ("regulation", "ideal", "sfc"): {"overshoot_x": 0.2},             # (b): only PID overshoots
            ("regulation", "uncertainty", "rv_smc"): {"error": 4e-3},         # (d): one SMC misses
            ("tracking", "ideal", "sfc"): {"bump": 1.1}}                      # (f): only PID's error rises
    v = verdicts(dataset(True, over))
    assert v == {"a": "partly", "b": "partly", "c": "holds", "d": "partly", "e": "holds", "f": "partly"}
    # a diverged controller does not reach its target, nor hold it
    over = {("regulation", "ideal", "cv_smc"): {"status": "failed"},
            ("regulation", "disturbance", "cv_smc"): {"status": "failed"}}
    table = {c["id"]: c for c in claims.evaluate(dataset(True, over))}
    assert table["a"]["verdict"] == "partly" and "CV-SMC failed" in table["a"]["evidence"]
    assert table["c"]["verdict"] == "partly"
    assert table["d"]["verdict"] == "partly"


def test_missing_runs_are_not_evaluated():
    runs = [r for r in dataset(True) if r.axes["problem"] == "regulation"]
    v = verdicts(runs)
    assert v["e"] == v["f"] == "not evaluated"
    assert v["a"] == v["b"] == v["c"] == v["d"] == "holds"
    assert verdicts([]) == dict.fromkeys("abcdef", "not evaluated")


def test_thresholds_are_the_documented_ones():
    # the rules printed in the table quote the module's constants
    table = {c["id"]: c for c in claims.evaluate(dataset(True))}
    assert "[0.20, 0.40] s" in table["a"]["rule"]
    assert "1 mm" in table["d"]["rule"]
    assert "1.5 x" in table["f"]["rule"]


# --- evidence that is missing, None, zero or not finite --------------------------------------------

import json  # noqa: E402
import math  # noqa: E402

from harness.core import kpis  # noqa: E402

MISSING = object()  # the KPI key is absent from kpis.json
KINDS = {"None": None, "zero": 0.0, "negative zero": -0.0, "nan": math.nan, "inf": math.inf,
         "-inf": -math.inf, "missing": MISSING}


def _set_kpis(runs, value):
    for r in runs:
        for k in kpis.NAMES:
            if value is MISSING:
                r.report["kpis"].pop(k, None)
            else:
                r.report["kpis"][k] = value
    return runs


@pytest.mark.parametrize("kind", list(KINDS))
def test_kpis_that_are_not_numbers_are_no_data(kind):
    table = {c["id"]: c for c in claims.evaluate(_set_kpis(dataset(True), KINDS[kind]))}
    json.dumps(table, allow_nan=False)  # no NaN or inf leaks into the numbers (claims.json)
    # (a)-(c) and (e)'s effort ratios stand on the KPIs: no evidence, no support; (d), (f) on the envelopes
    assert {k: c["verdict"] for k, c in table.items()} == {
        "a": "does not hold", "b": "does not hold", "c": "does not hold", "d": "holds", "e": "partly", "f": "holds"}
    assert "no data" in table["c"]["evidence"] and "no data" in table["e"]["evidence"]
    assert table["c"]["numbers"]["ratios"] == dict.fromkeys(table["c"]["numbers"]["ratios"])
    settling = {"None": "never settles", "zero": "0.000 s", "negative zero": "0.000 s"}.get(kind, "no data")
    assert "CV-SMC %s" % settling in table["a"]["evidence"]


ENVELOPES = {  # an envelope for every run -> verdicts of (d), (e), (f)
    "none": (lambda t, e: None, ("does not hold", "not evaluated", "not evaluated")),
    "empty": (lambda t, e: {}, ("does not hold", "not evaluated", "not evaluated")),
    # long enough, but no error column: no error evidence; (e)'s effort ratios (from the KPIs) still hold
    "time only": (lambda t, e: {"time": t}, ("does not hold", "partly", "does not hold")),
    "no rows": (lambda t, e: {k: v[:0] for k, v in e.items()}, ("does not hold", "not evaluated", "not evaluated")),
    # one window: its mean is the steady error (d); too short for (e), (f)
    "one row": (lambda t, e: {k: v[:1] for k, v in e.items()}, ("holds", "not evaluated", "not evaluated")),
    # a time axis but no finite error: the same
    "nan values": (lambda t, e: dict(e, eavg_mean=e["eavg_mean"] * np.nan, e2_mean=e["e2_mean"] * np.inf),
                   ("does not hold", "partly", "does not hold")),
}


@pytest.mark.parametrize("case", list(ENVELOPES))
def test_envelopes_without_finite_data(case):
    make, expected = ENVELOPES[case]
    runs = []
    for r in dataset(True):
        env = make(r.envelope["time"], r.envelope)
        runs.append(RunData(r.id, r.axes, r.report, timeseries=r.timeseries, envelope=env))
    table = {c["id"]: c for c in claims.evaluate(runs)}
    json.dumps(table, allow_nan=False)
    assert (table["d"]["verdict"], table["e"]["verdict"], table["f"]["verdict"]) == expected
    assert {table[k]["verdict"] for k in "abc"} == {"holds"}  # the KPIs are intact
    for k in "ef":
        if table[k]["verdict"] == "not evaluated":
            assert "needs run tracking/ideal/" in table[k]["evidence"]


def test_error_runs_are_no_evidence():
    # a run the harness could not run says nothing about its controller: the claim is not evaluated
    over = {("regulation", "ideal", "pid"): {"status": "error"}}
    table = {c["id"]: c for c in claims.evaluate(dataset(True, over))}
    assert {k: c["verdict"] for k, c in table.items()} == {
        "a": "not evaluated", "b": "not evaluated", "c": "not evaluated", "d": "not evaluated",
        "e": "holds", "f": "holds"}
    assert "regulation/ideal/pid, which is error: diverged" in table["a"]["evidence"]
    # folders from before the "error" status: a harness failure was "failed" with stage "infrastructure"
    runs = dataset(True)
    old = next(r for r in runs if r.id == "tracking/ideal/sfc")
    old.report.update(status="failed", stage="infrastructure")
    assert verdicts(runs)["f"] == "not evaluated"


def test_every_run_failed():
    runs = dataset(True)
    for r in runs:
        r.report.update(status="failed", reason="the reference leaves the reachable annulus")
    table = {c["id"]: c for c in claims.evaluate(runs)}
    # a failed run reaches and holds no target; in (d) the failed PID and SFC do "miss" theirs
    assert {k: c["verdict"] for k, c in table.items()} == dict.fromkeys("abcef", "does not hold") | {"d": "partly"}
    # the reason once, then "same reason"
    assert table["a"]["evidence"].count("reachable annulus") == 1
    assert table["a"]["evidence"].count("same reason") == 3
    assert "CV-SMC failed" in table["c"]["evidence"] and "no data" not in table["c"]["evidence"].split(";")[0]

"""The claims per preset: synthetic result tables where a verdict flips between exact and a preset."""

import re

from harness.report import preset_claims
from tests.support.claim_runs import dataset


def _with_preset(runs, preset):
    for r in runs:
        r.axes["preset"] = preset
        r.id += "/preset=" + preset
    return runs


def _one_sentence(text):
    assert text.endswith(".") and not re.search(r"\. [A-Z]", text), text


def test_every_claim_flips_from_holds_on_exact_to_does_not_hold_on_lab():
    per = preset_claims.by_preset(_with_preset(dataset(True), "exact") + _with_preset(dataset(False), "lab"),
                                  "preset")
    assert list(per) == ["exact", "lab"]
    assert {c["verdict"] for c in per["exact"]} == {"holds"}
    assert {c["verdict"] for c in per["lab"]} == {"does not hold"}
    rows = {r[1]: r for r in preset_claims.rows(per)}
    assert set(rows) == {"(a)", "(b)", "(c)", "(d)", "(e)", "(f)"}
    for preset, _, verdict, ideal, sentence in rows.values():
        assert (preset, verdict, ideal) == ("lab", "does not hold", "holds")
        _one_sentence(sentence)
        assert "where it holds on exact hardware" in sentence
    # the headline numbers are the runs': settling 0.8 s on lab, 0.3 s exact; the SMC/linear peak ratio 1 and 0.1
    assert "settling times 0.8 s, against settling times 0.3 s there" in rows["(a)"][4]
    assert "ratios 1, against the SMC/linear peak-input ratios 0.1 there" in rows["(c)"][4]
    assert "0 of 8 sub-conditions" in rows["(d)"][4] and "there 8 of 8" not in rows["(d)"][4]


def test_a_claim_that_holds_on_both_says_how_its_margin_moved():
    lab = dataset(True, {("regulation", "ideal", "pid"): {"settling_time": 0.38}})
    per = preset_claims.by_preset(_with_preset(dataset(True), "exact") + _with_preset(lab, "industrial"), "preset")
    row = next(r for r in preset_claims.rows(per) if r[1] == "(a)")
    assert row[2:4] == ["holds", "holds"]
    assert row[4] == ("It holds as on exact hardware (4 of 4 sub-conditions, there 4 of 4): settling times 0.3 s "
                      "to 0.38 s, against settling times 0.3 s there.")


def test_a_partly_verdict_counts_its_sub_conditions():
    bad = {("regulation", v, c): {"error": 5e-3} for v in ("disturbance", "uncertainty") for c in ("cv_smc",)}
    per = preset_claims.by_preset(_with_preset(dataset(True), "exact") + _with_preset(dataset(True, bad), "lab"),
                                  "preset")
    row = next(r for r in preset_claims.rows(per) if r[1] == "(d)")
    assert row[2:4] == ["partly", "holds"]
    assert row[4].startswith("It holds partly (6 of 8 sub-conditions) where it holds on exact hardware (8 of 8)")
    _one_sentence(row[4])


def test_without_exact_runs_the_sentence_says_there_is_nothing_to_compare():
    per = preset_claims.by_preset(_with_preset(dataset(False), "lab"), "preset")
    rows = preset_claims.rows(per)
    assert len(rows) == 6 and all(r[3] == "not run" for r in rows)
    assert "no exact-hardware runs in this campaign to compare with" in rows[0][4]
    _one_sentence(rows[0][4])


def test_a_missing_run_is_not_evaluated_with_its_reason():
    lab = [r for r in dataset(True) if r.axes["controller"] != "sfc" or r.axes["problem"] != "tracking"]
    per = preset_claims.by_preset(_with_preset(dataset(True), "exact") + _with_preset(lab, "lab"), "preset")
    row = next(r for r in preset_claims.rows(per) if r[1] == "(e)")
    assert row[2] == "not evaluated"
    assert row[4] == "Not evaluated here: needs run tracking/ideal/sfc, which is not in this campaign."

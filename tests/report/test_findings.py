"""The report's findings (harness.report.findings): the claims table alone and beside another campaign's
verdicts, the sentence on what changed, and the redundant arm's statements."""

from harness.report import findings
from harness.report.document import Doc


def _claim(verdict, flags, evidence="e", cid="a"):
    return {"id": cid, "verdict": verdict, "flags": flags, "evidence": evidence, "claim": "c", "scope": "s",
            "rule": "r"}


def test_change_sentence():
    here, there = "the tuned gains (t.toml)", "the thesis's gains"
    s = findings.change_sentence(_claim("holds", [True, True]), _claim("partly", [True, False], "old numbers"),
                                 here, there)
    assert s == "It holds partly with the thesis's gains (old numbers) but holds with the tuned gains (t.toml)."
    s = findings.change_sentence(_claim("partly", [False, True]), _claim("partly", [True, False]), here, there)
    assert s.startswith("Unchanged: it holds partly") and "2 of its sub-conditions changed" in s
    s = findings.change_sentence(_claim("not evaluated", []), _claim("holds", [True]), here, there)
    assert s.startswith("Not comparable")


def _tables(doc):
    return [b for b in doc.blocks if b[0] == "table"]


def test_claims_alone_and_beside_another_campaign():
    mine = [_claim("holds", [True]), _claim("does not hold", [False], cid="b")]
    doc = Doc()
    findings.thesis_claims(doc, mine)
    ((_, header, rows, classes),) = _tables(doc)
    assert header[-1] == "verdict" and [r[0] for r in rows] == ["(a)", "(b)"]
    assert [c[-1] for c in classes] == ["holds", "nothold"]
    doc = Doc()
    other = ({"name": "old", "gains": None}, "/tmp/old", [_claim("partly", [False])])  # no claim (b) there
    findings.thesis_claims(doc, mine, {"gains": "harness/campaigns/g.toml"}, other)
    ((_, header, rows, classes),) = _tables(doc)
    assert header[4:] == ["verdict, the tuned gains (g.toml)", "verdict, the thesis's gains", "what changed"]
    assert rows[0][4:6] == ["holds", "partly"] and rows[0][6].startswith("It holds partly with the thesis's")
    assert rows[1][5] == "not evaluated" and rows[1][6].startswith("Not comparable")
    assert [c[4:6] for c in classes] == [["holds", "partly"], ["nothold", "na"]]


def test_redundant_arm_says_why_the_claims_are_left_out_when_every_run_is_redundant():
    statements = [{"id": "tracking", "statement": "st", "scope": "sc", "evidence": "ev"}]
    for only in (True, False):
        doc = Doc()
        findings.redundant_arm(doc, statements, only)
        ((_, _, rows, _),) = _tables(doc)
        assert rows == [["tracking", "st", "sc", "ev"]]
        assert ("are not evaluated here" in doc.blocks[1][1]) is only

"""The report's sections on the runs (harness.report.sections): the KPI tables' columns and cells, the
runs that are not ok, and the fronts section without a front."""

import math

from harness.core.series import RunData
from harness.report import sections
from harness.report.document import Doc
from harness.report.grouping import Grouping
from harness.studies import results

AXES = ["problem", "variant", "controller", "m2", "sample"]
META = {"axes": AXES, "spec": {"sweeps": [{"key": "plant.m2", "name": "m2"}], "monte_carlo": {"draws": []}}}


def _run(variant, controller, m2, sample, status="ok", final_error=0.0012, reason=""):
    axes = dict(problem="regulation", variant=variant, controller=controller, m2=m2, sample=sample)
    report = {"status": status, "reason": reason, "failed_at": 0.25 if status == "failed" else None,
              "kpis": {"final_error": final_error}}
    return RunData("regulation/%s/%s/m2=%s/%d" % (variant, controller, m2, sample), axes, report)


def _grid(doc):
    """{title: (header, rows, classes)} of the document's side-by-side tables."""
    (block,) = [b for b in doc.blocks if b[0] == "grid"]
    return {title: (header, rows, classes) for title, header, rows, classes in block[1]}


def test_kpi_tables_have_a_column_per_variant_and_splitting_axis():
    runs = [_run("ideal", "pid", 0.5, 0), _run("ideal", "pid", 1.5, 0, "failed", reason="diverged"),
            _run("ideal", "sfc", 0.5, 0, final_error=math.inf)]
    runs += [_run("noise", "pid", 0.5, i, final_error=1e-3 * (i + 1)) for i in range(3)]
    runs.append(_run("noise", "pid", 0.5, 3, "error"))
    doc = Doc()
    sections.kpi_tables(doc, results.summary_rows(runs, AXES), ["regulation"], ["pid", "sfc"], Grouping(runs, META))
    header, rows, classes = _grid(doc)["regulation: final |e| [mm]"]
    assert header == ["controller", "ideal, m2=0.5", "ideal, m2=1.5", "noise, m2=0.5"]
    # mm; the status of a run that is not ok; a spread over several runs; no value; no run
    assert rows[0] == ["PID", "1.2", "failed", "2 [1.1, 2.9] (1 error)"]
    assert rows[1] == ["SFC", sections.NO_VALUE, "", ""]
    assert classes == [["", "num", "failed", "num"], ["", "num", "na", "na"]]


def test_not_ok_lists_each_status_and_reason_once():
    rows = results.summary_rows([_run("ideal", c, 0.5, 0, "failed", reason="diverged") for c in ("pid", "sfc")] +
                                [_run("ideal", "cv_smc", 0.5, 0)], AXES)
    doc = Doc()
    sections.not_ok(doc, rows)
    assert doc.blocks[1][1].startswith("2 of 3 runs are not ok (2 failed), for 1 distinct reason(s). Status: "
                                       "**failed**, the simulation failed")
    ((_, _, table, _),) = [b for b in doc.blocks if b[0] == "table"]
    assert table == [["failed", 2, "diverged", "regulation/ideal/pid/m2=0.5/0 (at t = 0.25 s), "
                                               "regulation/ideal/sfc/m2=0.5/0 (at t = 0.25 s)"]]
    doc = Doc()
    sections.not_ok(doc, results.summary_rows([_run("ideal", "pid", 0.5, 0)], AXES))
    assert doc.blocks[1] == ("p", "None: every run completed.")


def test_error_effort_without_a_point():
    doc = Doc()
    sections.error_effort(doc, None, [])
    assert ("p", "No fronts: no ok run with a finite error and effort.") in doc.blocks
    assert not [b for b in doc.blocks if b[0] == "fig"]

"""The spatial section (harness.report.ur5_section): its tables show the KPIs given, claim (e) on the UR5
follows the numbers when they turn around, and runs that are not ok keep their reasons."""

import pytest

from harness.core.series import RunData
from harness.report import ur5_section
from harness.report.document import Doc

CV, RV = ur5_section.CV, ur5_section.RV
GOOD = {"rms_error_after_transient": 0.4e-3, "final_error": 0.2e-3, "rms_angle_after_transient": 0.05,
        "final_angle": 0.02,
        "int_uinf": 40.0, "max_uinf": 30.0, "chattering_inf": 120.0}
BAD = {"rms_error_after_transient": 2.5e-3, "final_error": 1.5e-3, "rms_angle_after_transient": 0.7,
       "final_angle": 0.3,
       "int_uinf": 400.0, "max_uinf": 140.0, "chattering_inf": 9000.0}


def _run(problem, variant, controller, kpis, status="ok", reason="", model="ur5"):
    return RunData("%s/%s/%s" % (problem, variant, controller),
                   {"problem": problem, "variant": variant, "controller": controller},
                   {"status": status, "reason": reason, "kpis": kpis, "failed_at": None if status == "ok" else 0.95},
                   scenario={"plant": {"model": model}})


def campaign(cv=GOOD, rv=BAD, cv_status="ok", rv_status="ok"):
    runs = []
    for p in ("regulation", "tracking"):
        for v in ("ideal", "disturbance"):
            for c, kpis, status in ((CV, cv, cv_status), (RV, rv, rv_status)):
                runs.append(_run(p, v, c, kpis, status, "" if status == "ok" else "the guard: singular Jacobian"))
    return runs


def _cells(doc, kind="grid"):
    return [b for b in doc.blocks if b[0] == kind]


def test_the_tables_show_the_kpis_given():
    runs = campaign()
    header, rows, classes = ur5_section.kpi_table(runs, "tracking", "ideal")
    assert header == ["controller"] + [h for _, h, _, _ in ur5_section.TABLE_KPIS]
    assert [r[0] for r in rows] == ["quaternion CV-SMC", "RV-SMC (6)"]
    assert rows[0][1:] == ["0.4", "0.2", "0.05", "0.02", "40", "30", "120"]   # mm, mm, deg, deg, N.m.s, N.m, N.m/s
    assert rows[1][1:] == ["2.5", "1.5", "0.7", "0.3", "400", "140", "9000"]
    assert classes[0] == [""] + ["num"] * 7
    missing = _run("tracking", "ideal", CV, {"int_uinf": float("nan")})
    assert ur5_section.kpi_table([missing], "tracking", "ideal")[1][0][1:] == [ur5_section.NO_VALUE] * 7


def test_the_claim_holds_flips_and_is_partly_with_the_numbers():
    holds = ur5_section.claim_e(campaign(GOOD, BAD))
    assert holds["verdict"] == "holds" and holds["flags"] == [True] * 4
    assert holds["numbers"]["ratio_int_uinf"] == pytest.approx(0.1)
    assert holds["numbers"]["ratio_max_uinf"] == pytest.approx(30 / 140)
    assert "0.4 mm" in holds["evidence"] and "2.5 mm" in holds["evidence"] and "0.7 deg" in holds["evidence"]
    assert holds["sentence"].endswith("claim (e) holds.") and "lower position and orientation error" in \
        holds["sentence"]
    flipped = ur5_section.claim_e(campaign(BAD, GOOD))
    assert flipped["verdict"] == "does not hold" and flipped["flags"] == [False] * 4
    assert "no lower error" in flipped["sentence"] and flipped["sentence"].endswith("does not hold.")
    mixed = dict(BAD, rms_error_after_transient=0.1e-3)   # tracks better, at a higher effort
    partly = ur5_section.claim_e(campaign(mixed, GOOD))
    assert partly["verdict"] == "partly" and partly["flags"] == [True, False, False, False]
    assert "holds partly" in partly["sentence"]


def test_a_failed_run_is_a_false_flag_and_a_missing_one_no_verdict():
    failed = ur5_section.claim_e(campaign(cv_status="failed"))
    assert failed["verdict"] == "does not hold" and failed["numbers"]["position"][CV] is None
    assert "quaternion CV-SMC failed at t = 0.95 s" in failed["evidence"]
    assert "the quaternion CV-SMC does not track to the end" in failed["sentence"]
    # a failed RV-SMC does not compete (as in the planar claim): the errors go to the CV-SMC, no effort ratio
    rv_failed = ur5_section.claim_e(campaign(GOOD, GOOD, rv_status="failed"))
    assert rv_failed["flags"] == [True, True, False, False] and rv_failed["verdict"] == "partly"
    assert rv_failed["sentence"] == (
        "On the UR5, tracking (ideal), the RV-SMC (6) failed at t = 0.95 s (its reason is under the tables); the "
        "quaternion CV-SMC tracks to the end with 0.4 mm and 0.05 deg RMS error after the transient; the effort is "
        "not compared (a failed run's stops at its failure): claim (e) holds partly.")
    short = [r for r in campaign() if r.axes["controller"] != RV or r.axes["problem"] != "tracking"]
    missing = ur5_section.claim_e(short)
    assert missing["verdict"] == "not evaluated" and "tracking/ideal/%s (not in the campaign)" % RV in \
        missing["evidence"]
    errored = campaign()
    errored[-3] = _run("tracking", "ideal", RV, {}, "error", "worker lost")
    assert "(error)" in ur5_section.claim_e(errored)["evidence"]


def test_the_section_keeps_runs_that_are_not_ok_with_their_reason():
    doc = Doc()
    runs = campaign(cv_status="failed") + [_run("tracking", "ideal", "pid", GOOD, model=None)]   # a planar run
    claim = ur5_section.section(doc, runs)
    assert claim["verdict"] == "does not hold"
    grids = _cells(doc)
    assert [[title for title, *_ in g[1]] for g in grids] == [
        ["regulation, ideal: UR5", "regulation, disturbance: UR5"],
        ["tracking, ideal: UR5", "tracking, disturbance: UR5"]]
    cv_row = grids[1][1][0][2][0]
    assert cv_row[0] == "quaternion CV-SMC" and cv_row[1] == "0.4 (failed)"   # up to the failure, with its status
    assert ur5_section.kpi_table([_run("tracking", "ideal", CV, {}, "failed")], "tracking", "ideal")[1][0][1:] == \
        ["failed"] * 7
    reasons = _cells(doc, "table")[-1]
    assert reasons[1] == ["run", "status", "reason"]
    assert ["tracking/ideal/%s" % CV, "failed", "the guard: singular Jacobian"] in reasons[2]
    assert len(reasons[2]) == 4 and all("pid" not in r[0] for r in reasons[2])   # only the spatial runs
    assert claim["sentence"] in [b[1] for b in doc.blocks if b[0] == "p"]


def test_a_planar_campaign_stands_beside_with_its_verdict():
    planar_runs = [_run("tracking", "ideal", c, {"rms_error_after_transient": 0.3e-3, "final_error": 0.1e-3,
                                                 "int_uinf": 50.0, "max_uinf": 60.0, "chattering_inf": 10.0},
                        model=None) for c in ("cv_smc", "rv_smc")]
    doc = Doc()
    ur5_section.section(doc, campaign(), ("thesis-tuned", planar_runs, [{"id": "e", "verdict": "partly"}]))
    claim_table = _cells(doc, "table")[0]
    assert claim_table[1][-1] == "verdict, planar (thesis-tuned)" and claim_table[2][0][-1] == "partly"
    tracking = _cells(doc)[1][1]
    assert [t for t, *_ in tracking] == ["tracking, ideal: UR5", "tracking, ideal: planar (thesis-tuned)",
                                         "tracking, disturbance: UR5"]
    planar_table = tracking[1]
    assert planar_table[1] == tracking[0][1]   # the same columns
    assert planar_table[2][0] == ["CV-SMC", "0.3", "0.1", ur5_section.NO_VALUE, ur5_section.NO_VALUE, "50", "60", "10"]


def test_a_report_of_ur5_runs_has_the_section_the_3d_arms_and_the_failed_run(tmp_path):
    """page.build on a folder of saved UR5 runs: the section and spatial.json, a 3-D arm per run of the
    first variant, the pose and torques per group, no planar claims; the failed run keeps its reason."""
    import json

    from harness.report import page
    from support import ur5_table

    table = ur5_table.table(stop=1.6, step=8e-3)
    cut = {k: v[:120] for k, v in table.items()}
    for v, c, status, kpis, ts in (("ideal", CV, "ok", GOOD, table), ("ideal", RV, "ok", BAD, table),
                                   ("noise", CV, "ok", GOOD, table), ("noise", RV, "failed", {}, cut)):
        ur5_table.save_run(tmp_path / "runs" / "tracking" / v / c, ts, status,
                           "" if status == "ok" else "the guard: singular Jacobian at t = 0.95 s", kpis)
    out = page.build(tmp_path, jobs=1)
    md = out["md"].read_text()
    assert "The spatial arm (UR5)" in md and "Claims of the thesis" not in md and "KPI tables" not in md
    assert "| tracking/noise/rv_smc | failed | the guard: singular Jacobian at t = 0.95 s |" in md
    assert "| quaternion CV-SMC | 0.4 | 0.2 | 0.05 | 0.02 | 40 | 30 | 120 |" in md
    assert json.loads((tmp_path / "spatial.json").read_text())["verdict"] == "holds"
    names = sorted(p.name for p in out["figures"])
    assert names == sorted(["tracking-ideal-cv_smc-arm3d.png", "tracking-ideal-rv_smc-arm3d.png"] +
                           ["tracking-%s-%s.png" % (v, k) for v in ("ideal", "noise") for k in ("pose", "torques")])
    assert all("figures/%s" % n in md for n in names)


def _arm_run(arm, problem, controller, kpis, status="ok"):
    return RunData("%s-%s/ideal/%s" % (arm, problem, controller),
                   {"problem": "%s-%s" % (arm, problem), "variant": "ideal", "controller": controller},
                   {"status": status, "reason": "", "kpis": kpis, "failed_at": None},
                   scenario={"plant": {"arm": arm}})


def test_several_arms_get_a_claim_each_and_the_runs_beyond_a_limit_are_listed():
    crossed = dict(BAD, limit_time=0.25, limit_joint=7)
    runs = [_arm_run("ur10", p, c, GOOD if c == CV else BAD) for p in ("regulation", "tracking") for c in (CV, RV)]
    runs += [_arm_run("panda", p, c, GOOD if c == CV else crossed) for p in ("regulation", "tracking")
             for c in (CV, RV)]
    doc = Doc()
    ur5_section.section(doc, runs)
    tables = [b for b in doc.blocks if b[0] == "table"]
    claims_rows = tables[0][2]
    assert [row[2] for row in claims_rows] == ["ur10-tracking, ideal (UR10)",
                                               "panda-tracking, ideal (Franka Emika Panda)"]
    assert all(row[-1] == "holds" for row in claims_rows)            # the CV-SMC GOOD, the RV-SMC BAD on both
    assert "RV-SMC (7)" in claims_rows[1][3] and "RV-SMC (6)" in claims_rows[0][3]
    limits = tables[-1][2]
    assert limits == [["panda-%s/ideal/rv_smc" % p, "0.25 s", "theta7 (panda_joint7)"]
                      for p in ("regulation", "tracking")]

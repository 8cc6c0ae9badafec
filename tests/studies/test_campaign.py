"""Campaigns on the local process pool: summary vs single runs, failures, resume after SIGKILL."""

import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness.studies import campaign, campaign_file, campaign_run, results
from harness.core import kpis, run
from support.small_campaign import small_campaign


def _write(tmp, text, name="small.toml"):
    path = Path(tmp) / name
    path.write_text(text)
    return path


def _files(out):
    """{relative path: bytes} of every run file under out/runs."""
    root = Path(out) / "runs"
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def small(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("campaign")
    camp = campaign.load(_write(tmp, small_campaign(0.05)))
    out = tmp / "out"
    res = campaign_run.run_campaign(camp, out, jobs=2, progress=False)
    return camp, out, res


def test_summary_matches_single_runs(small, tmp_path):
    camp, out, res = small
    assert (res["runs"], res["ok"], res["failed"], res["missing"]) == (5, 4, 1, 0)
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["run"]: r for r in summary["runs"]}
    assert [r["run"] for r in summary["runs"]] == ["regulation/ideal/%s" % c for c in
                                                   ("cv_smc", "rv_smc", "sfc", "pid", "pid_unstable")]
    for c in ("cv_smc", "rv_smc", "sfc", "pid"):
        single = tmp_path / c
        report = run.execute(run.Prepared("thesis/regulation/ideal/%s" % c, ["simulation.stop=0.05"]), single,
                             store_decimation=5).report
        d = out / "runs" / "regulation" / "ideal" / c
        for name in ("kpis.json", "timeseries.csv", "scenario.toml"):  # bit for bit the run command's files
            assert (d / name).read_bytes() == (single / name).read_bytes(), (c, name)
        row = rows["regulation/ideal/%s" % c]
        assert row["status"] == "ok" and row["reason"] == ""
        assert (row["problem"], row["variant"], row["controller"]) == ("regulation", "ideal", c)
        for k in kpis.NAMES:
            assert row[k] == report["kpis"][k], (c, k)
        # the envelope's running integrals end on the KPIs (both from every sample)
        env = np.genfromtxt(d / "envelope.csv", delimiter=",", names=True)
        assert env["cum_eavg"][-1] == pytest.approx(report["kpis"]["int_avg_error"], rel=1e-8)
        assert env["cum_uinf"][-1] == pytest.approx(report["kpis"]["int_uinf"], rel=1e-8)
    bad = rows["regulation/ideal/pid_unstable"]
    assert bad["status"] == "failed" and "non-finite" in bad["reason"] and bad["failed_at"] < 0.05
    csv_text = (out / "summary.csv").read_text().splitlines()
    assert csv_text[0].startswith("run,problem,variant,controller,status,reason,failed_at")
    assert len(csv_text) == 6


def test_refuses_to_mix_campaigns(small, tmp_path):
    camp, out, _ = small
    with pytest.raises(campaign.CampaignError, match="--resume"):
        campaign_run.run_campaign(camp, out, jobs=1, progress=False)
    other = campaign.load(_write(tmp_path, small_campaign(0.04)))
    with pytest.raises(campaign.CampaignError, match="another campaign"):
        campaign_run.run_campaign(other, out, jobs=1, resume=True, progress=False)
    # resume of a complete campaign runs nothing and changes nothing
    before = _files(out)
    res = campaign_run.run_campaign(camp, out, jobs=1, resume=True, progress=False)
    assert res["ran"] == 0 and res["skipped"] == 5
    assert _files(out) == before


KILL = """
name = "kill"
problems = ["regulation"]
variants = ["ideal", "disturbance"]
controllers = ["sfc", "pid", "rv_smc"]
set = ["simulation.stop=0.8"]          # runs long enough (the native loop: ~0.1 s each) to be killed between
store_decimation = 10
"""


def test_sigkill_and_resume(tmp_path, fmu_dir):
    spec = _write(tmp_path, KILL, "kill.toml")
    ref = tmp_path / "ref"
    campaign_run.run_campaign(campaign.load(spec), ref, jobs=2, progress=False)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "harness", "campaign", str(spec), "--out", str(out), "--jobs", "1", "--no-report"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            done = list((out / "runs").rglob("kpis.json")) if (out / "runs").is_dir() else []
            if len(done) >= 2:
                break
            assert proc.poll() is None, "the campaign ended before it could be killed"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its worker processes, mid-campaign
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    done = sorted(p.parent for p in (out / "runs").rglob("kpis.json"))
    assert 2 <= len(done) < 6, "kill came too late to test a resume"
    for d in (out / "runs").rglob("*"):  # a final run folder is complete or absent
        if d.is_dir() and ".tmp-" not in d.name and len(d.relative_to(out / "runs").parts) == 3:
            assert sorted(p.name for p in d.iterdir()) == ["envelope.csv", "kpis.json", "scenario.toml",
                                                          "timeseries.csv"]
    kept = {str(d): (d / "kpis.json").stat().st_mtime_ns for d in done}
    res = subprocess.run(cmd + ["--resume", "--quiet"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "resuming: %d of 6 runs already done" % len(done) in res.stderr
    assert {str(d): (d / "kpis.json").stat().st_mtime_ns for d in done} == kept  # finished runs untouched
    assert not list((out / "runs").rglob("*.tmp-*"))
    assert _files(out) == _files(ref)
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((ref / "summary.json").read_text())
    assert a == b
    ids = [r["run"] for r in a["runs"]]
    assert len(ids) == len(set(ids)) == 6 and all(r["status"] == "ok" for r in a["runs"])


def test_definitions_and_monte_carlo(tmp_path, fmu_dir):
    text = """
name = "mc"
problems = ["regulation"]
variants = ["heavy"]
controllers = ["pid", "sfc"]
[variant.heavy]
from = "disturbance"
set = ["plant.m2=2.5"]
[[sweep]]
key = "controller.Kd1"
name = "Kd1"
values = [40.0, 50.0]
[monte_carlo]
samples = 3
seed = 5
[[monte_carlo.draw]]
key = "plant.m1"
dist = "uniform"
spread = 0.2
[[monte_carlo.draw]]
key = "plant.m2"
dist = "normal"
rel_std = 0.1
[[monte_carlo.draw]]
key = "noise.seed"
dist = "seed"
"""
    camp = campaign.load(_write(tmp_path, text, "mc.toml"))
    assert len(camp.tasks) == 2 * 2 * 3
    assert camp.axes == ["problem", "variant", "controller", "Kd1", "sample", "plant.m1", "plant.m2", "noise.seed"]
    t = camp.tasks[0]
    assert t["id"] == "regulation/heavy/pid/Kd1=40.0,sample=0000"
    assert t["scenario"]["disturbance"] == {"type": "constant", "tau1": 0.5, "tau2": -0.5}
    assert t["scenario"]["controller"]["Kd1"] == 40.0
    m1 = [x["axes"]["plant.m1"] for x in camp.tasks]
    assert all(1.2 <= v <= 1.8 for v in m1)               # m1 nominal 1.5 kg (FMU start value) +- 20 %
    # common random numbers: sample i draws the same values for every controller and sweep value
    by_sample = {}
    for x in camp.tasks:
        by_sample.setdefault(x["axes"]["sample"], set()).add((x["axes"]["plant.m1"], x["axes"]["plant.m2"],
                                                              x["axes"]["noise.seed"]))
    assert all(len(v) == 1 for v in by_sample.values()) and len(by_sample) == 3
    again = campaign.load(_write(tmp_path, text, "mc.toml"))
    assert again.fingerprint == camp.fingerprint and again.tasks == camp.tasks
    thesis = campaign.load("thesis")
    assert len(thesis.tasks) == 40 and sum(x["steps"] for x in thesis.tasks) == 20 * 10000 + 20 * 75000
    assert thesis.tasks[0]["scenario"]["name"] == "thesis/regulation/ideal/cv_smc"


def test_monte_carlo_statistics():
    rows = [{"problem": "p", "variant": "v", "controller": c, "sample": i, "status": "ok" if i != 3 else "failed",
             **{k: (float(i + 1) if c == "a" else None) for k in kpis.NAMES}}
            for c in ("a", "b") for i in range(5)]
    stats = results.mc_stats(rows, ["problem", "variant", "controller", "sample"])
    a = next(s for s in stats if s["controller"] == "a" and s["kpi"] == "int_avg_error")
    vals = np.array([1.0, 2.0, 3.0, 5.0])
    assert (a["runs"], a["failed"], a["n"]) == (5, 1, 4)
    assert a["mean"] == pytest.approx(vals.mean()) and a["std"] == pytest.approx(vals.std(ddof=1))
    assert (a["p5"], a["p50"], a["p95"]) == tuple(np.percentile(vals, [5, 50, 95]))
    b = next(s for s in stats if s["controller"] == "b" and s["kpi"] == "int_avg_error")
    assert b["n"] == 0 and b["mean"] is None and b["n_missing"] == 4


@pytest.mark.parametrize("gains, text", [
    ('[regulation.pid]\nKp1 = 400.0\nKx = 1.0\n', "Pid.fmu has no parameter 'Kx'"),
    ('[regulation.lqr]\nK = 1.0\n[regulation.pid]\nKp1 = 400.0\n', "[regulation.lqr] is not a controller of this campaign"),
    ('[hovering.pid]\nKp1 = 400.0\n[regulation.pid]\nKp1 = 400.0\n', "[hovering] is not a problem of this campaign"),
    ('[regulation.pid]\nKp1 = 400.0\n', "has no [regulation.sfc]"),
    ('[regulation.pid]\nKp1 = 400.0\nstatus = "not reached: ..."\n', "was not tuned"),
    ('[regulation.pid]\nKp1 = "fast"\n', "Kp1"),
    ('regulation = 1\n', "one table per controller"),
])
def test_gains_file_refusals(tmp_path, fmu_dir, gains, text):
    (tmp_path / "g.toml").write_text(gains)
    controllers = '["pid", "sfc"]' if "regulation.sfc]" in text else '["pid"]'
    (tmp_path / "c.toml").write_text('problems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = %s\n'
                                     'gains = "g.toml"\n' % controllers)
    res = subprocess.run([sys.executable, "-m", "harness", "campaign", "c.toml", "--out", "o"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and text in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o" / "runs").exists()


def test_gains_file_sets_the_base_gains(tmp_path, fmu_dir):
    (tmp_path / "g.toml").write_text('[regulation.pid]\nKp1 = 400.0\nKd1 = 40.0\ntime_scale = 0.9\n'
                                     'settling_time = 0.3\nstatus = "ok"\n')
    (tmp_path / "c.toml").write_text('problems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = ["pid"]\n'
                                     'gains = "g.toml"\nset = ["controller.Kd1=41.0"]\n')
    camp = campaign.load(tmp_path / "c.toml")
    (task,) = camp.tasks
    ctrl = task["scenario"]["controller"]
    # the file's gains, then the campaign's own set; the tuner's record (time_scale, ...) is not set
    assert ctrl["Kp1"] == 400.0 and ctrl["Kd1"] == 41.0 and "time_scale" not in ctrl
    assert task["scenario"]["name"] == "c/regulation/ideal/pid"  # not the thesis cell's name: other gains
    assert camp.meta()["gains"] == str((tmp_path / "g.toml").resolve())
    # --gains (relative to the current folder) replaces the file's
    (tmp_path / "h.toml").write_text('[regulation.pid]\nKp1 = 300.0\n')
    other = campaign.load(tmp_path / "c.toml", gains=tmp_path / "h.toml")
    assert other.tasks[0]["scenario"]["controller"]["Kp1"] == 300.0 and other.fingerprint != camp.fingerprint


def test_gains_best_runs_the_best_gains_of_a_table_not_tuned(tmp_path, fmu_dir):
    (tmp_path / "g.toml").write_text('[regulation.pid]\nKp1 = 400.0\ntime_scale = 0.9\nstatus = "not reached: ..."\n'
                                     '[regulation.sfc]\nevaluations = 9\nstatus = "not reached: no evaluation ran ok"\n')
    text = 'problems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = ["pid", "sfc"]\ngains = "g.toml"\n'
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(campaign.CampaignError, match="was not tuned"):
        campaign.load(tmp_path / "c.toml")
    (tmp_path / "c.toml").write_text(text + "gains_best = true\n")
    pid, sfc = campaign.load(tmp_path / "c.toml").tasks
    assert pid["scenario"]["controller"]["Kp1"] == 400.0
    plain = campaign.load("thesis").tasks[2]                   # regulation/ideal/sfc: the thesis's gains
    assert plain["id"] == "regulation/ideal/sfc" and sfc["scenario"]["controller"] == plain["scenario"]["controller"]
    (tmp_path / "c.toml").write_text(text.replace('gains = "g.toml"\n', "") + "gains_best = true\n")
    with pytest.raises(campaign.CampaignError, match="true only with a gains file"):
        campaign.load(tmp_path / "c.toml")


def test_a_campaign_with_an_encoder_and_an_actuator_ships_their_fmus(tmp_path, fmu_dir):
    """Each run's files carry the sensor's and actuator's FMUs (a Dask worker has no fmus/), and the runs use them."""
    from harness import cli
    from harness.core import budget

    path = tmp_path / "devices.toml"
    path.write_text('name = "devices"\nproblems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = ["pid"]\n'
                    'set = ["simulation.stop=0.02", "sensor.counts=4096", "actuator.tau_max=5.0"]\n')
    camp = campaign.load(path)
    (task,) = camp.tasks
    assert {task["scenario"]["sensor"]["fmu"], task["scenario"]["actuator"]["fmu"]} == {"Encoder.fmu", "Actuator.fmu"}
    assert {"Encoder.fmu", "Actuator.fmu"} <= set(task["files"])
    assert budget.campaign_bytes(camp.tasks, camp.blobs) > 0
    out = tmp_path / "out"
    assert cli.main(["campaign", str(path), "--out", str(out), "--jobs", "1", "--quiet", "--no-report"]) == 0
    header = (out / "runs" / "regulation" / "ideal" / "pid" / "timeseries.csv").read_text().splitlines()[0]
    assert header.endswith(",theta1_meas,theta2_meas,omega1_meas,omega2_meas,tau_act1,tau_act2,saturated")


def _as_recorded(sc, fmus):
    """A resolved scenario as its run folder's scenario.toml says it, without the `name` line and with
    each FMU by its content's sha256 (a campaign's FMUs are its attached copies)."""
    from harness.core import scenario as scn

    rec = run.recorded(sc, fmus)
    rec.pop("name", None)
    for section, path in fmus.items():
        rec[section] = dict(rec[section], fmu=hashlib.sha256(Path(path).read_bytes()).hexdigest())
    return scn.dump(rec)


def _cells(camp, size=30, largest=200):
    """Every run of a campaign, or, above `largest` runs, a seeded sample of `size` that holds every
    controller and every sweep value at least once."""
    tasks = camp.tasks
    if len(tasks) <= largest:
        return tasks
    rng = random.Random(0)
    picked = {}
    for axis in ["controller"] + [s["name"] for s in camp.spec["sweeps"]]:
        for value in sorted({repr(t["axes"][axis]) for t in tasks}):
            task = rng.choice([t for t in tasks if repr(t["axes"][axis]) == value])
            picked[task["id"]] = task
    while len(picked) < size:
        task = rng.choice(tasks)
        picked[task["id"]] = task
    return list(picked.values())


@pytest.mark.parametrize("name", campaign_file.builtin_names())
def test_every_cell_resolves_to_its_run(name, fmu_dir, tmp_path):
    # A cell is `harness run` of its source and sets: the same scenario.toml but the name (the
    # preset's delay and the motor's tau_max included), and resolving a resolved scenario is the identity.
    from harness.core import scenario as scn

    camp = campaign.load(name)
    for task in _cells(camp):
        folder = tmp_path / hashlib.sha256(json.dumps(sorted(task["files"].items())).encode()).hexdigest()[:12]
        if not folder.is_dir():   # the worker's staging: the task's files under their names
            folder.mkdir()
            for file_name, sha in task["files"].items():
                (folder / file_name).write_bytes(camp.blobs[sha])
        (folder / "scenario.toml").write_text(scn.dump(task["scenario"]))
        cell, cell_fmus = run.resolve_scenario(*scn.load(folder / "scenario.toml"))[:2]
        assert scn.dump(cell) == scn.dump(task["scenario"]), task["id"]      # idempotent
        raw, base_dir = scn.load(task["source"])
        alone, alone_fmus = run.resolve_scenario(scn.apply_sets(raw, scn.anchor_paths(task["sets"], Path.cwd())),
                                                 base_dir)[:2]
        assert _as_recorded(cell, cell_fmus) == _as_recorded(alone, alone_fmus), task["id"]
        (folder / "alone.toml").write_text(scn.dump(alone))   # the run's resolved scenario, read back
        again = run.resolve_scenario(scn.load(folder / "alone.toml")[0], base_dir).scenario
        assert scn.dump(again) == scn.dump(alone), task["id"]

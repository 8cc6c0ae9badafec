"""The harness from Python (notebooks, scripts): one run, or a campaign folder read back.

    import harness
    r = harness.run_scenario("thesis/regulation/ideal/cv_smc", set={"simulation.stop": 0.5})
    r.status, r.kpis["settling_time"], r.series["x"]          # str, float [s], numpy array [m]
    c = harness.load_campaign("out/thesis")      # or harness.run_campaign("thesis", "out/thesis")
    c.counts, c.rows[0]["int_avg_error"], c.runs["tracking/ideal/pid"].timeseries["tau1"]

Bad input raises the same errors the command line reports in one line
(harness.core.scenario.ScenarioError, harness.core.run.RunError, ... all ValueError);
an FMU that fails mid-run is a result with status "failed", not an exception.
"""

import tempfile
from dataclasses import dataclass
from pathlib import Path

from .core.run import RunResult   # one run's result: the API's, the CLI's and the campaign worker's

__all__ = ["RunResult", "CampaignResult", "run_scenario", "run_campaign", "load_campaign"]


def _assignments(sets):
    """--set strings from a {"section.key": value} dict (Python values) or a list of strings."""
    if sets is None:
        return []
    if isinstance(sets, dict):
        from .core.scenario import setting

        return [setting(key, value) for key, value in sets.items()]
    return [str(s) for s in sets]


def run_scenario(scenario, set=None, out=None, reference_csv=None):
    """Run one scenario (a built-in name, a TOML file, or a scenario dict); returns a RunResult
    (harness.core.run.RunResult).

    set: overrides, {"plant.m1": 2.25, "controller.law": "equivalent"} or
    ["plant.m1=2.25", ...]. out: a folder for the run's files (timeseries.csv,
    kpis.json, scenario.toml), as `python -m harness run` writes them; None
    keeps nothing on disk. reference_csv: a t,x,y table replacing the reference.
    """
    from .core import run

    prepared = run.prepare(scenario, _assignments(set), reference_csv)
    with tempfile.TemporaryDirectory(prefix="armcosim-run-") as scratch:
        folder = Path(out) if out is not None else Path(scratch)
        result = run.execute(prepared, folder)
    result.out = None if out is None else Path(out)
    return result


def run_campaign(campaign, out, jobs=None, scheduler=None, resume=False, retry_failed=False, sets=(), gains=None,
                 make_report=True, compare=None, progress=True, log=None, run_timeout=None):
    """Run a campaign (a built-in name, a campaign file, or a harness.studies.campaign.Campaign) into
    folder out and write its report; returns counts by status and times (as `campaign` prints).

    resume / retry_failed: see `python -m harness campaign --help`; sets: --set overrides;
    gains: a gains file (a `tune` output); compare: another campaign's folder, whose claim
    verdicts the report shows beside this one's; run_timeout: each run's wall-time limit in s
    (default: the campaign's, docs/campaigns.md). SIGINT or SIGTERM raises
    harness.studies.interrupt.Interrupted once the finished runs and the summaries are saved.
    """
    import time

    from .studies import campaign as campaign_mod
    from .studies import campaign_run
    from .report import page as report

    camp = campaign if isinstance(campaign, campaign_mod.Campaign) else campaign_mod.load(campaign, sets, gains)
    res = campaign_run.run_campaign(camp, out, jobs=jobs, scheduler=scheduler, resume=resume,
                                    retry_failed=retry_failed, progress=progress, log=log,
                                    run_timeout=run_timeout)
    t0 = time.perf_counter()
    if make_report:
        report.build(out, jobs=jobs, compare=compare)
    res["report_wall_s"] = time.perf_counter() - t0
    res["wall_s"] += res["report_wall_s"]
    return res


@dataclass
class CampaignResult:
    """A campaign folder: its summary rows (dicts: run, axes, status, reason, KPIs), counts
    by status, and each run's saved data by run id (harness.core.series.RunData: .status,
    .reason, .kpis, .timeseries and .envelope as dicts of numpy arrays, read when asked)."""

    name: str
    axes: list
    rows: list
    counts: dict
    runs: dict
    out: Path


def load_campaign(out_dir):
    """Read a campaign folder (`python -m harness campaign ... --out DIR`); no simulation."""
    from .studies import results

    out = Path(out_dir)
    meta = results.read_meta(out)
    runs = results.load_runs(out, meta)
    rows = results.summary_rows(runs, meta["axes"])
    return CampaignResult(name=meta["name"], axes=list(meta["axes"]), rows=rows, counts=results.count_statuses(rows),
                          runs={r.id: r for r in runs}, out=out)

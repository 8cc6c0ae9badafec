"""The local backend's wall-time limit per run: a hung FMU's run ends as an error, its worker killed,
the other runs go on; --resume reruns only it. The hung FMU is tests/support/hung_controller.py."""

import time

from harness.studies import campaign, campaign_run
from support.hung_campaign import HUNG_RUN, OK_RUNS, campaign_cli, hung_file, rows  # noqa: F401 (a fixture)
from support.processes import gone



def test_a_hung_run_times_out_the_others_are_ok_and_resume_reruns_it(hung_file, tmp_path):
    t0 = time.monotonic()
    res = campaign_cli(tmp_path, str(hung_file), "--out", "o", "--jobs", "2", "--run-timeout", "5")
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert "1 run(s) error: timed out after 5 s [%s]" % HUNG_RUN in res.stderr
    out = tmp_path / "o"
    got = rows(out)
    assert got[HUNG_RUN]["status"] == "error" and got[HUNG_RUN]["reason"] == "timed out after 5 s"
    assert all(got[r]["status"] == "ok" for r in OK_RUNS)
    assert "timed out after 5 s" in (out / "summary.csv").read_text()
    assert "timed out after 5 s" in (out / "report.md").read_text()
    markers = list(tmp_path.glob("hung.*"))           # the hung worker said who it was: it is gone
    assert len(markers) == 1 and gone(int(markers[0].suffix[1:]))
    assert time.monotonic() - t0 < 60

    kept = {r: (out / "runs" / r / "timeseries.csv").stat().st_mtime_ns for r in OK_RUNS}
    res = campaign_cli(tmp_path, str(hung_file), "--out", "o", "--resume", "--run-timeout", "2", "--no-report")
    assert res.returncode == 1, res.stderr
    assert "resuming: 2 of 3 runs already done, 1 to run (0 missing, 1 error, 0 failed)" in res.stderr
    assert rows(out)[HUNG_RUN]["reason"] == "timed out after 2 s"
    assert {r: (out / "runs" / r / "timeseries.csv").stat().st_mtime_ns for r in OK_RUNS} == kept
    assert not list((out / "runs").rglob("*.tmp-*"))


def test_the_default_limit_grows_with_the_steps(hung_file):
    camp = campaign.load(hung_file)
    assert [campaign_run.run_limit(t) for t in camp.tasks] == [60.0] * 3    # 200 steps: the floor
    assert campaign_run.run_limit({"steps": 75000}) == 75.0                 # a thesis tracking run
    assert campaign_run.run_limit({"steps": 75000}, run_timeout=5) == 5.0

"""First contact: the command line as a user types it, from a folder of their own, with relative
paths (spaces and non-ASCII in them), and the outcomes of campaigns whose runs fail or error."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from harness.fmus import build

ROOT = Path(__file__).resolve().parent.parent
SHORT = ["--set", "simulation.stop=0.02"]
ODD = "dir with spaces ü"  # a folder name that needs quoting and %-escaping in a URI


def cli(cwd, *args, env=None, timeout=300):
    """`python -m harness ARGS` in cwd, as a subprocess; returns CompletedProcess (text)."""
    full_env = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "harness", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=full_env)


def no_traceback(res):
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout, res.stderr


@pytest.fixture
def user_dir(tmp_path, fmu_dir):
    """A user's current folder: not the repository, its name with spaces and non-ASCII."""
    d = tmp_path / ODD
    d.mkdir()
    return d


def _table(path, rows=((0.0, 0.0866, 0.25), (0.01, 0.0870, 0.249), (0.02, 0.0875, 0.248),
                       (0.03, 0.0880, 0.247), (0.04, 0.0885, 0.246))):
    path.write_text("t,x,y\n" + "".join("%r,%r,%r\n" % r for r in rows))
    return path


def test_run_relative_out_and_rerun_from_elsewhere(user_dir, tmp_path):
    res = cli(user_dir, "run", "thesis/regulation/ideal/pid", "--out", "out/é run", *SHORT)
    assert res.returncode == 0, res.stderr
    no_traceback(res)
    run = user_dir / "out" / "é run"
    assert sorted(p.name for p in run.iterdir()) == ["kpis.json", "scenario.toml", "timeseries.csv"]
    assert json.loads((run / "kpis.json").read_text())["status"] == "ok"
    # the written scenario reproduces the run bit for bit, read from another folder
    other = tmp_path / "elsewhere"
    other.mkdir()
    again = cli(other, "run", str(Path("..") / ODD / "out" / "é run" / "scenario.toml"), "--out", "again")
    assert again.returncode == 0, again.stderr
    assert (other / "again" / "timeseries.csv").read_bytes() == (run / "timeseries.csv").read_bytes()


def test_scenario_file_with_csv_relative_to_it(user_dir, tmp_path):
    sc_dir = user_dir / "scenarios ä"
    sc_dir.mkdir()
    _table(sc_dir / "ref table.csv")
    (sc_dir / "mine.toml").write_text(
        '[simulation]\nstop = 0.02\n[controller]\ntype = "sfc"\n'
        '[reference]\ntype = "csv"\npath = "ref table.csv"\n'
        '[plant]\ntheta1_0 = 1.0471975511965976\ntheta2_0 = 0.0\n')
    res = cli(user_dir, "run", "scenarios ä/mine.toml", "--out", "r1")
    assert res.returncode == 0, res.stderr
    assert (user_dir / "r1" / "reference.csv").read_bytes() == (sc_dir / "ref table.csv").read_bytes()
    # --reference-csv and --set paths are relative to the current folder, not the scenario's
    _table(user_dir / "mine.csv", rows=[(t, 0.09, 0.24) for t in (0.0, 0.01, 0.02, 0.03)])
    res = cli(user_dir, "run", "scenarios ä/mine.toml", "--out", "r2", "--reference-csv", "mine.csv")
    assert res.returncode == 0, res.stderr
    res = cli(user_dir, "run", "scenarios ä/mine.toml", "--out", "r3", "--set", "reference.path=mine.csv")
    assert res.returncode == 0, res.stderr
    a, b = ((user_dir / r / "timeseries.csv").read_bytes() for r in ("r2", "r3"))
    assert a == b and a != (user_dir / "r1" / "timeseries.csv").read_bytes()
    # from another folder, the same scenario file finds its own table
    res = cli(tmp_path, "run", str(Path(ODD) / "scenarios ä" / "mine.toml"), "--out", "r4")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "r4" / "timeseries.csv").read_bytes() == (user_dir / "r1" / "timeseries.csv").read_bytes()
    # a missing table is one line, exit 2
    res = cli(user_dir, "run", "scenarios ä/mine.toml", "--out", "r5", "--reference-csv", "nope.csv")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "nope.csv" in res.stderr, res.stderr
    no_traceback(res)


CAMPAIGN = """
name = "first-contact"
problems = ["regulation"]
variants = ["ideal"]
controllers = ["pid", "sfc", "pid_csv"]
set = ["simulation.stop=0.02"]
store_decimation = 4

[controller.pid_csv]          # a reference table named relative to this file
from = "pid"
set = ['reference.type="csv"', 'reference.path="tables/ref.csv"']
"""


def test_campaign_relative_paths_resume_and_report(user_dir):
    cdir = user_dir / "my campaigns"
    (cdir / "tables").mkdir(parents=True)
    _table(cdir / "tables" / "ref.csv")
    (cdir / "c.toml").write_text(CAMPAIGN)
    res = cli(user_dir, "campaign", "my campaigns/c.toml", "--out", "out/ç", "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    no_traceback(res)
    out = user_dir / "out" / "ç"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["counts"] == {"runs": 3, "ok": 3, "failed": 0, "error": 0, "missing": 0}
    assert (out / "report.html").is_file() and (out / "runs" / "regulation" / "ideal" / "pid_csv" /
                                                "reference.csv").is_file()
    assert json.loads((out / "campaign.json").read_text())["origin"] == str((cdir / "c.toml").resolve())
    # a run lost: --resume runs it alone, the others untouched; nothing duplicated
    kept = (out / "runs" / "regulation" / "ideal" / "pid" / "timeseries.csv").stat().st_mtime_ns
    lost = out / "runs" / "regulation" / "ideal" / "sfc"
    before = (lost / "timeseries.csv").read_bytes()
    for p in lost.iterdir():
        p.unlink()
    lost.rmdir()
    res = cli(user_dir, "campaign", "my campaigns/c.toml", "--out", "out/ç", "--resume", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "resuming: 2 of 3 runs already done, 1 to run" in res.stderr
    assert (lost / "timeseries.csv").read_bytes() == before
    assert (out / "runs" / "regulation" / "ideal" / "pid" / "timeseries.csv").stat().st_mtime_ns == kept
    # the report rebuilt from a relative folder, from inside another one
    (out / "report.html").unlink()
    res = cli(user_dir / "my campaigns", "report", str(Path("..") / "out" / "ç"))
    assert res.returncode == 0, res.stderr
    assert (out / "report.html").is_file()


def test_export_ssp_relative_out(user_dir):
    res = cli(user_dir, "export-ssp", "thesis/tracking/ideal/cv_smc", "archives é/cv smc.ssp",
              "--set", "simulation.stop=0.1")
    assert res.returncode == 0, res.stderr
    path = user_dir / "archives é" / "cv smc.ssp"
    with zipfile.ZipFile(path) as z:
        assert "SystemStructure.ssd" in z.namelist()
    from harness.interop import ssp

    assert ssp.validate(path) == []


def test_all_runs_fail_report_and_exit_1(user_dir):
    (user_dir / "bad.toml").write_text(
        'name = "all-fail"\nproblems = ["regulation"]\nvariants = ["ideal", "disturbance"]\n'
        'controllers = ["pid"]\nset = ["simulation.stop=0.02", "controller.Kp1=-1e6"]\n')
    res = cli(user_dir, "campaign", "bad.toml", "--out", "bad", "--jobs", "1", "--quiet")
    assert res.returncode == 1, res.stderr
    no_traceback(res)
    out = user_dir / "bad"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["counts"]["failed"] == 2 and summary["counts"]["ok"] == 0
    assert (out / "summary.csv").is_file() and (out / "report.html").is_file()
    report = (out / "report.md").read_text()
    assert "non-finite" in report
    # each distinct reason once, with its count
    lines = [ln for ln in res.stderr.splitlines() if " run(s) failed: " in ln]
    assert len(lines) == len({r["reason"] for r in summary["runs"]}) and lines


@pytest.fixture
def worker_bug():
    """The environment of a campaign whose workers have a bug: its SFC runs raise RuntimeError
    (tests/support/worker_bug/sitecustomize.py, loaded by every process through PYTHONPATH)."""
    path = [str(ROOT / "tests" / "support" / "worker_bug")] + [p for p in [os.environ.get("PYTHONPATH")] if p]
    return {"PYTHONPATH": os.pathsep.join(path)}


def test_error_then_resume_reruns_only_the_error(user_dir, worker_bug):
    (user_dir / "c.toml").write_text(
        'name = "err"\nproblems = ["regulation"]\nvariants = ["ideal"]\n'
        'controllers = ["pid", "sfc"]\nset = ["simulation.stop=0.02"]\n')
    res = cli(user_dir, "campaign", "c.toml", "--out", "o", "--jobs", "1", "--quiet", env=worker_bug)
    assert res.returncode == 1
    no_traceback(res)
    assert "1 run(s) error: RuntimeError: a bug in the worker (tests/support/worker_bug)" in res.stderr
    out = user_dir / "o"
    rows = {r["run"]: r for r in json.loads((out / "summary.json").read_text())["runs"]}
    assert rows["regulation/ideal/sfc"]["status"] == "error" and rows["regulation/ideal/pid"]["status"] == "ok"
    assert (out / "report.html").is_file()
    ok_file = out / "runs" / "regulation" / "ideal" / "pid" / "timeseries.csv"
    kept = ok_file.stat().st_mtime_ns
    # without --resume the folder is refused; --resume reruns the error only
    again = cli(user_dir, "campaign", "c.toml", "--out", "o", "--quiet")
    assert again.returncode == 2 and "--resume" in again.stderr and again.stderr.count("\n") == 1
    res = cli(user_dir, "campaign", "c.toml", "--out", "o", "--resume", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "1 to run (0 missing, 1 error, 0 failed)" in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["counts"] == {"runs": 2, "ok": 2, "failed": 0, "error": 0, "missing": 0}
    assert [r["run"] for r in summary["runs"]] == ["regulation/ideal/pid", "regulation/ideal/sfc"]
    assert ok_file.stat().st_mtime_ns == kept
    assert not list((out / "runs").rglob("*.tmp-*"))


def test_retry_failed_reruns_failed_runs(user_dir):
    (user_dir / "c.toml").write_text(
        'name = "f"\nproblems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = ["pid", "pid_unstable"]\n'
        'set = ["simulation.stop=0.02"]\n[controller.pid_unstable]\nfrom = "pid"\nset = ["controller.Kp1=-1e6"]\n')
    assert cli(user_dir, "campaign", "c.toml", "--out", "o", "--quiet").returncode == 1
    failed = user_dir / "o" / "runs" / "regulation" / "ideal" / "pid_unstable" / "kpis.json"
    t0 = failed.stat().st_mtime_ns
    res = cli(user_dir, "campaign", "c.toml", "--out", "o", "--resume", "--quiet")
    assert res.returncode == 1 and "0 run now" in res.stdout and failed.stat().st_mtime_ns == t0
    res = cli(user_dir, "campaign", "c.toml", "--out", "o", "--retry-failed", "--quiet")
    assert res.returncode == 1 and "1 run now" in res.stdout and failed.stat().st_mtime_ns != t0


def test_console_script_is_the_same_cli():
    script = Path(sys.executable).parent / "arm-cosim"
    if not script.is_file():
        pytest.skip("arm-cosim is not installed in this environment (pip install -e .)")
    a = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    b = subprocess.run([sys.executable, "-m", "harness", "--help"], capture_output=True, text=True, timeout=60)
    assert a.returncode == b.returncode == 0
    assert a.stdout.replace("arm-cosim", "python -m harness") == b.stdout
    assert build.fmu_dir().is_dir()


def test_an_fmu_folder_that_cannot_be_written_or_holds_no_fmus_is_one_line(tmp_path, monkeypatch, capsys):
    from harness import cli as harness_cli
    from harness.fmus import locations

    monkeypatch.setattr(locations, "_output", locations.output_root())   # build --out sets it for the process
    (tmp_path / "a file").write_text("")
    assert harness_cli.main(["build", "--out", str(tmp_path / "a file" / "fmus")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: cannot write the FMUs to %s (Not a directory): " % (tmp_path / "a file" / "fmus"))
    assert err.count("\n") == 1 and "python -m harness build --out DIR" in err
    assert harness_cli.main(["validate", "--dir", str(tmp_path)]) == 2
    assert capsys.readouterr().err == ("error: no FMUs in %s: build them there with `python -m harness build --out "
                                       "%s`\n" % (tmp_path, tmp_path))
    res = cli(tmp_path, "run", "thesis/regulation/ideal/pid", "--out", "o", env={locations.ENV: "none"})
    no_traceback(res)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert ("not found (looked in %s and %s): run `python -m harness build --out %s`, or set ARMCOSIM_FMUS"
            % (tmp_path, tmp_path / "none", tmp_path / "none")) in res.stderr

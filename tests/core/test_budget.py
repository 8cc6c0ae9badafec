"""A run's size estimated before it runs (harness.core.budget): exact record sizes, the refusals past each
limit in one line with exit code 2, and a write that finds no space left ending the run in one line."""

import errno
import os
import subprocess
import sys
from collections import namedtuple
from pathlib import Path

import pytest

from harness import cli
from harness.core import budget, run
from harness.cosim.model_info import ModelInfo
from harness.studies import campaign, worker
from support.small_campaign import small_campaign

ROOT = Path(__file__).resolve().parents[2]
CELL = "thesis/regulation/ideal/cv_smc"
Usage = namedtuple("Usage", "total used free")


def _cli(tmp_path, *args, env=None):
    """`python -m harness ARGS` as a user runs it, from tmp_path, importing this tree."""
    full_env = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    return subprocess.run([sys.executable, "-m", "harness", *args], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env=full_env)


def _one_line_refusal(res, *words):
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _infos(prepared):
    return {"plant": ModelInfo.of(prepared.plant_fmu), "controller": ModelInfo.of(prepared.ctrl_fmu)}


def test_a_stop_of_1e300_is_refused_in_one_line(tmp_path, fmu_dir):
    res = _cli(tmp_path, "run", CELL, "--out", "out", "--set", "simulation.stop=1e300")
    line = _one_line_refusal(res, "[simulation] stop = 1e+300", "1e+304 steps", "bytes of memory",
                             "a quarter of this machine's memory", budget.MEMORY_ENV, "shorten stop")
    assert "GiB" in line
    assert not (tmp_path / "out").exists()


def test_a_tiny_max_step_with_a_long_stop_is_refused_in_one_line(tmp_path, fmu_dir):
    res = _cli(tmp_path, "run", CELL, "--out", "out", "--set", "plant.max_step=1e-12",
               "--set", "simulation.stop=100.0")
    _one_line_refusal(res, "[plant] max_step = 1e-12", "1e+06 steps of 1e+08 RK4 substeps each",
                      "1e+14 substeps", "over the limit of 1e+10", budget.SUBSTEPS_ENV, "raise max_step")


def test_a_short_step_is_blamed_on_the_step(fmu_dir):
    with pytest.raises(run.RunError, match=r"^\[simulation\] step = 1e-300: the run would take 1e\+300 steps"):
        run.Prepared(CELL, ["simulation.step=1e-300"])


def test_a_span_too_long_for_a_float_is_inf_bytes_not_an_overflow(fmu_dir):
    with pytest.raises(run.RunError, match=r"stop = 1.7e\+308: .* needs inf bytes of memory"):
        run.Prepared(CELL, ["simulation.stop=1.7e308", "simulation.step=1.0"])


def test_decimation_1_of_a_long_run_is_refused_for_its_csv_text(fmu_dir):
    # 1e7 steps fit as a record; their every row as CSV text would not
    with pytest.raises(run.RunError, match=r"^\[simulation\] decimation = 1: .* raise decimation"):
        run.Prepared(CELL, ["simulation.stop=1000.0"])


@pytest.mark.parametrize("cell, sets", [
    (CELL, ["simulation.stop=0.05"]),
    (CELL, ["simulation.stop=0.05", "noise.theta1_deg=0.1", "noise.omega2=0.01", "simulation.decimation=3"]),
    (CELL, ["simulation.stop=0.05", "plant.links=3", "controller.d_null=1.0", "noise.theta3=0.001"]),
    (CELL, ["simulation.stop=0.05", "simulation.fmi=3"]),
    (CELL, ["simulation.stop=0.05", "hardware.preset=lab"]),
    # the UR5's 19 reference signals and its 7 written pose references, not the planar arm's 6 and 2
    ("spatial/tracking/ideal/cv_smc", ["simulation.stop=0.01"]),
])
def test_the_record_estimate_is_the_masters_record(fmu_dir, fmu3_dir, tmp_path, cell, sets):
    prepared = run.Prepared(cell, sets)
    est = budget.estimate(prepared.scenario, _infos(prepared))
    result, table = run.simulate(prepared)
    assert result.status == "ok"
    assert est.record_bytes == result.record.nbytes + result.bool_record.nbytes  # exact
    assert est.rows == len(result.time)
    run.execute(prepared, tmp_path)
    csv = tmp_path / "timeseries.csv"
    header, *rows = csv.read_text().splitlines()
    assert est.csv_columns >= len(header.split(","))   # an upper bound: the FMUs' outputs, all stored
    assert est.stored_rows == len(rows)
    assert est.csv_bytes >= csv.stat().st_size


def test_stored_rows_count_the_last_row_too():
    assert budget.stored_rows(10, 1) == 11
    assert budget.stored_rows(10, 5) == 3      # 0, 5, 10
    assert budget.stored_rows(10, 3) == 5      # 0, 3, 6, 9 and 10
    assert budget.stored_rows(10, 20) == 2     # 0 and 10


def test_the_memory_estimate_bounds_what_a_run_allocates(fmu_dir, tmp_path):
    import tracemalloc

    prepared = run.Prepared(CELL, ["simulation.stop=0.5", "noise.theta1_deg=0.1"])
    est = budget.estimate(prepared.scenario, _infos(prepared))
    tracemalloc.start()
    try:
        run.execute(prepared, tmp_path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= est.memory_bytes


def test_the_limits_come_from_the_environment(fmu_dir, monkeypatch):
    assert budget.memory_limit()[0] == budget.MEMORY_FRACTION * budget.physical_memory()
    assert budget.substep_limit()[0] == budget.MAX_SUBSTEPS
    monkeypatch.setenv(budget.MEMORY_ENV, "1e6")
    with pytest.raises(run.RunError, match=r"over the limit of 1e\+06 bytes \(set by ARMCOSIM_MAX_MEMORY\)"):
        run.Prepared(CELL)
    monkeypatch.setenv(budget.MEMORY_ENV, "lots")
    with pytest.raises(run.RunError, match=r"^ARMCOSIM_MAX_MEMORY = 'lots' must be a positive number"):
        run.Prepared(CELL)
    monkeypatch.delenv(budget.MEMORY_ENV)
    monkeypatch.setenv(budget.SUBSTEPS_ENV, "1000")
    with pytest.raises(run.RunError, match=r"^\[plant\] max_step = 0.0001: .* \(set by ARMCOSIM_MAX_SUBSTEPS\)"):
        run.Prepared(CELL)
    monkeypatch.setenv(budget.SUBSTEPS_ENV, "20000")
    run.Prepared(CELL)


def test_the_environment_limit_through_the_command_line(tmp_path, fmu_dir):
    res = _cli(tmp_path, "run", CELL, "--out", "out", env={budget.MEMORY_ENV: "1000"})
    _one_line_refusal(res, "set by ARMCOSIM_MAX_MEMORY")


def _little_free(free):
    def disk_usage(path):
        return Usage(10 ** 12, 10 ** 12 - free, free)
    return disk_usage


def test_a_csv_over_the_free_disk_is_refused_before_the_run(fmu_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(budget.shutil, "disk_usage", _little_free(10 ** 5))
    out = tmp_path / "new" / "out"
    code = cli.main(["run", CELL, "--out", str(out), "--set", "simulation.stop=0.1"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("error: [simulation] decimation = 1: the run would store 1e+03 rows")
    assert "of timeseries.csv, more than the 1e+05 bytes free in" in err[0] and "raise decimation" in err[0]
    assert not out.parent.exists()   # refused before anything is written
    prepared = run.Prepared(CELL, ["simulation.stop=0.1"])
    monkeypatch.setattr(budget.shutil, "disk_usage", _little_free(10 ** 4))
    with pytest.raises(run.RunError, match=r"^store_decimation = 10: .* raise store_decimation"):
        run.execute(prepared, out, store_decimation=10)


def _small(tmp_path, stop=0.02):
    path = tmp_path / "small.toml"
    path.write_text(small_campaign(stop))
    return path


def test_a_campaign_over_the_free_disk_is_refused_before_any_run(fmu_dir, tmp_path, monkeypatch, capsys):
    camp = campaign.load(_small(tmp_path))
    need = budget.campaign_bytes(camp.tasks, camp.blobs)
    monkeypatch.setattr(budget.shutil, "disk_usage", _little_free(int(need) - 1))
    out = tmp_path / "out"
    code = cli.main(["campaign", str(_small(tmp_path)), "--out", str(out), "--jobs", "1"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("error: the campaign's 5 run(s) to run would store up to ")
    assert "raise store_decimation" in err[0]
    assert not (out / "campaign.json").exists() and not (out / "runs").exists()
    monkeypatch.setattr(budget.shutil, "disk_usage", _little_free(int(need) + 1))
    assert budget.campaign_disk_problem(camp.tasks, camp.blobs, out) is None


@pytest.mark.parametrize("name", ["thesis", "thesis-tuned", "smoke", "robustness", "fronts", "redundant"])
def test_every_built_in_campaign_fits_this_machine(fmu_dir, name, tmp_path):
    camp = campaign.load(name)   # every run's scenario passes the memory and substep checks
    assert budget.campaign_disk_problem(camp.tasks, camp.blobs, tmp_path) is None


def _no_space_for(name, monkeypatch):
    """Make writing a file called name fail half-way with ENOSPC."""
    real = Path.write_text

    def write_text(self, text, *args, **kwargs):
        if self.name == name:
            real(self, text[:10], *args, **kwargs)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return real(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)


def test_no_space_left_ends_the_run_in_one_line(fmu_dir, tmp_path, monkeypatch, capsys):
    _no_space_for(".timeseries.csv.tmp", monkeypatch)
    prepared = run.Prepared(CELL, ["simulation.stop=0.02"])
    with pytest.raises(run.NoSpaceError, match=r"^no space left on device$"):
        run.execute(prepared, tmp_path / "api")
    assert not (tmp_path / "api" / ".timeseries.csv.tmp").exists()   # the cut file does not stay
    code = cli.main(["run", CELL, "--out", str(tmp_path / "cli"), "--set", "simulation.stop=0.02"])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.err == "error: no space left on device\n" and "Traceback" not in captured.out


def test_no_space_left_in_a_campaign_worker_is_the_runs_error(fmu_dir, tmp_path, monkeypatch):
    camp = campaign.load(_small(tmp_path))
    task = camp.tasks[0]
    _no_space_for(".timeseries.csv.tmp", monkeypatch)
    result = worker.run_task(task, camp.blobs)
    assert result["status"] == "error"
    assert result["reason"] == "no space left on device"
    assert b"no space left on device" in result["files"]["kpis.json"]


def test_a_campaign_folder_out_of_space_stops_the_campaign_in_one_line(fmu_dir, tmp_path, monkeypatch, capsys):
    """The client's own write of a run's files hits ENOSPC: one line, exit 1, what was written kept, resumable."""
    from harness.studies import campaign_run

    real, calls = campaign_run._write_file, []

    def write_file(path, data):
        calls.append(path)
        if len({p.parent for p in calls}) >= 2:   # the second run's first file
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr(campaign_run, "_write_file", write_file)
    out = tmp_path / "out"
    code = cli.main(["campaign", str(_small(tmp_path)), "--out", str(out), "--jobs", "1", "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert code == 1 and len(err) == 1, err
    assert err[0].startswith("error: no space left on device writing run ") and "--resume" in err[0]
    assert "the 1 run(s) written before it are kept" in err[0] and "Traceback" not in err[0]
    assert len(list(out.glob("runs/**/kpis.json"))) == 1 and not list(out.glob("runs/**/*.tmp-*"))
    monkeypatch.setattr(campaign_run, "_write_file", real)
    assert cli.main(["campaign", str(_small(tmp_path)), "--out", str(out), "--jobs", "1", "--quiet",
                     "--resume"]) in (0, 1)
    assert len(list(out.glob("runs/**/kpis.json"))) == 5

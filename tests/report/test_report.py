"""The report: Markdown + self-contained HTML; every embedded figure decodes; a real browser renders it."""

import base64
import hashlib
import io
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness import api
from harness.studies import campaign
from support.small_campaign import small_campaign

SMALL = small_campaign(0.05, problems=("regulation", "tracking"))
CHROMIUM = "/usr/bin/chromium"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def done(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("report")
    spec = tmp / "small.toml"
    spec.write_text(SMALL)
    out = tmp / "out"
    res = api.run_campaign(campaign.load(spec), out, jobs=2, progress=False)
    assert res["failed"] == 2
    return out


def _images(html):
    return re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)" alt="([^"]*)"', html)


def _check_png(data):
    from PIL import Image

    assert data[:8] == PNG
    img = Image.open(io.BytesIO(data))
    img.load()
    assert img.size[0] > 600 and img.size[1] > 300
    pixels = np.asarray(img.convert("L"), dtype=float)
    assert pixels.std() > 5, "a blank figure"
    return img.size


def test_report_files(done):
    md = (done / "report.md").read_text()
    html = (done / "report.html").read_text()
    figures = sorted((done / "figures").glob("*.png"))
    # per group (2 problems): response, inputs, surfaces, KPI curves; per problem: overview, the arm
    assert len(figures) == 2 * 4 + 2 + 2
    assert {p.name for p in figures} >= {"regulation-ideal-arm.png", "tracking-ideal-arm.png"}
    linked = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)", md)
    assert sorted(linked) == sorted("figures/" + p.name for p in figures)
    imgs = _images(html)
    assert len(imgs) == len(figures)
    assert "src=\"figures/" not in html and "<link" not in html and "<script" not in html  # self-contained
    for b64, alt in imgs:
        _check_png(base64.b64decode(b64, validate=True))
        assert alt
    import matplotlib.image as mpimg
    for p in figures:  # matplotlib reads them back too
        assert mpimg.imread(p).shape[2] in (3, 4)
    for text in (md, html):
        assert "Claims of the thesis" in text and "KPI tables" in text
        assert "regulation/ideal/pid_unstable" in text and "non-finite" in text  # failed run and its reason
    assert html.count("not evaluated") >= 2   # the short runs cannot speak for claims (e), (f)


def test_a_3_link_campaigns_report_states_what_the_redundant_arm_shows(tmp_path, fmu_dir):
    """The redundant campaign's own section, its statements from the runs (redundancy.json), the arm drawn;
    the thesis's four-controller claims are not evaluated on it."""
    spec = tmp_path / "r.toml"
    spec.write_text('name = "r"\nproblems = ["regulation", "tracking"]\nvariants = ["ideal", "disturbance"]\n'
                    'controllers = ["cv_smc", "rv_smc"]\nset = ["plant.links=3", "simulation.stop=1.2"]\n'
                    'store_decimation = 10\n[variant.disturbance]\nset = ["disturbance.tau3=0.25"]\n'
                    '[controller.cv_smc]\nset = ["controller.d_null=1.0"]\n'
                    '[controller.rv_smc]\nset = ["controller.d_null=20.0"]\n')
    out = tmp_path / "out"
    res = api.run_campaign(campaign.load(spec), out, jobs=2, progress=False)
    assert res["failed"] == 0 and res["ok"] == 8
    html = (out / "report.html").read_text()
    import json
    statements = json.loads((out / "redundancy.json").read_text())
    assert [s["id"] for s in statements] == ["tracking", "effort", "self-motion", "regulation"]
    assert "The redundant arm: what the runs show" in html and "Claims of the thesis" not in html
    import html as html_mod
    for s in statements:
        assert s["statement"] in html_mod.unescape(html) and "no variant" not in s["statement"]
    assert "theta3 over" in statements[2]["evidence"] and "|N w| mean" in statements[2]["evidence"]
    arm = out / "figures" / "tracking-ideal-arm.png"
    _check_png(arm.read_bytes())
    assert len(_images(html)) == len(list((out / "figures").glob("*.png")))


def test_report_command_rebuilds_without_simulating(done, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(done, copy)
    runs_before = {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in (copy / "runs").rglob("*")
                   if p.is_file()}
    for name in ("report.md", "report.html", "summary.csv", "summary.json", "claims.json"):
        (copy / name).unlink()
    shutil.rmtree(copy / "figures")
    res = subprocess.run([sys.executable, "-m", "harness", "report", str(copy)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    for name in ("report.md", "report.html", "summary.csv", "summary.json", "claims.json"):
        assert (copy / name).is_file()
    assert (copy / "summary.json").read_bytes() == (done / "summary.json").read_bytes()
    assert (copy / "claims.json").read_text() == (done / "claims.json").read_text()
    assert {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in (copy / "runs").rglob("*")
            if p.is_file()} == runs_before
    res = subprocess.run([sys.executable, "-m", "harness", "report", str(tmp_path / "nothing")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "not a campaign folder" in res.stderr


@pytest.mark.skipif(not Path(CHROMIUM).is_file(),
                    reason="needs Debian's headless Chromium at /usr/bin/chromium (apt-get install -y chromium)")
def test_report_in_headless_chromium(done, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    profile = tmp_path / "profile"
    profile.mkdir()
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-dev-shm-usage", "--hide-scrollbars", "--user-data-dir=%s" % profile,
           "--screenshot=%s" % shot, "--window-size=1400,3000", (done / "report.html").resolve().as_uri()]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    img = Image.open(shot)
    assert img.size == (1400, 3000)
    grey = np.asarray(img.convert("L"), dtype=float)
    assert grey.std() > 10, "blank screenshot"
    # the page renders text and figures all the way down, not just a header: every 500 px band has ink
    for top in range(0, 3000, 500):
        assert (grey[top:top + 500] < 128).mean() > 0.002, "empty band at y = %d px" % top
    # some figure pixels: colours of the controllers' lines (not only black text on white)
    rgb = np.asarray(img.convert("RGB"), dtype=int)
    colourful = (np.abs(rgb[..., 0] - rgb[..., 2]) > 60).mean()
    assert colourful > 1e-4


# --- campaigns whose runs failed, errored or were not run ----------------------------------------

import json  # noqa: E402
import math  # noqa: E402

from harness.core.kpis import NAMES as KPI_NAMES  # noqa: E402
from harness.core import series  # noqa: E402
from harness.report import page as report  # noqa: E402
from harness.report.sections import NO_VALUE  # noqa: E402
from harness.studies import results  # noqa: E402

AXES = ("problem", "variant", "controller")
UNREACHABLE = "the reference leaves the reachable annulus (plant l1 = 1e-09 m)"
MISSING = object()  # the KPI key is absent from kpis.json
KINDS = {"None": None, "zero": 0.0, "negative zero": -0.0, "nan": math.nan, "inf": math.inf,
         "-inf": -math.inf, "missing": MISSING}


def _kpis(value):
    return {} if value is MISSING else {k: value for k in KPI_NAMES}


def _write_run(out, run_id, status, reason="", value=None, table=None):
    """A run folder: kpis.json (NaN and inf as JSON's NaN / Infinity tokens), and the time series
    and envelope of `table` if given."""
    d = results.run_dir(out, run_id)
    d.mkdir(parents=True)
    kp = {"status": status, "reason": reason, "failed_at": None, "name": run_id, "steps": 0,
          "kpis": _kpis(value), "singular_fraction": None}
    (d / "kpis.json").write_text(json.dumps(kp))
    if table is not None:
        names = list(table)
        lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in zip(*table.values())]
        (d / "timeseries.csv").write_text("\n".join(lines) + "\n")
        (d / series.ENVELOPE_FILE).write_text(series.envelope_csv(series.envelope(table)))


def _write_meta(out, run_ids, name="edge"):
    runs = [{"id": rid, "axes": dict(zip(AXES, rid.split("/"))), "steps": 0} for rid in run_ids]
    meta = {"format": campaign.FORMAT, "name": name, "description": "synthetic runs", "fingerprint": None,
            "axes": list(AXES), "kpis": list(KPI_NAMES), "runs": runs, "spec": None}
    (out / "campaign.json").write_text(json.dumps(meta))


def _strict_json(text):
    """json.loads that refuses NaN and Infinity (the report's JSON must be standard JSON)."""
    def refuse(token):
        raise ValueError("non-standard JSON token %s" % token)
    return json.loads(text, parse_constant=refuse)


def _section(md, title):
    """The Markdown text of a `## title` section."""
    start = md.index("## " + title)
    end = md.find("\n## ", start + 1)
    return md[start:end if end >= 0 else None]


def _table_rows(section):
    return [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| status")]


def test_report_of_a_campaign_whose_runs_all_failed(tmp_path):
    out = tmp_path / "allfailed"
    ids = ["regulation/%s/%s" % (v, c) for v in ("ideal", "disturbance") for c in ("cv_smc", "rv_smc", "sfc", "pid")]
    ids.append("tracking/ideal/cv_smc")
    for rid in ids[:6]:
        _write_run(out, rid, "failed", UNREACHABLE)
    _write_run(out, ids[6], "error", "worker lost: the process pool broke")
    _write_run(out, ids[8], "error", "missing file: plant.fmu")
    # ids[7] was not run
    _write_meta(out, ids)
    summary = results.write_summary(out)
    assert summary["counts"]["ok"] == 0 and (out / "summary.csv").is_file()
    paths = report.build(out, jobs=2)
    md, page = paths["md"].read_text(), paths["html"].read_text()
    # no figure at all (no run has a time series or a KPI value), and the report says so
    assert paths["figures"] == [] and not list((out / "figures").glob("*.png"))
    assert "![" not in md and "<img" not in page and "No figures" in md
    # every run that is not ok is listed, each distinct reason once with its count
    section = _section(md, "Runs that are not ok")
    rows = _table_rows(section)
    assert len(rows) == 4
    assert section.count(UNREACHABLE) == 1
    assert any(r.startswith("| failed | 6 | %s |" % UNREACHABLE) for r in rows)
    assert any(r.startswith("| error | 1 | worker lost") for r in rows)
    assert any(r.startswith("| missing | 1 | not run |") for r in rows)
    assert any("missing file: plant.fmu" in r and ids[8] in r for r in rows)
    for rid in ids:
        assert rid in section
    assert "9 of 9 runs are not ok" in section
    for text in (md, page):
        assert "Claims of the thesis" in text and "KPI tables" in text and UNREACHABLE in text
    # the claims: none holds on failed runs; those needing runs that errored or were not run are not evaluated
    claims = {c["id"]: c for c in _strict_json((out / "claims.json").read_text())}
    assert {k: c["verdict"] for k, c in claims.items()} == dict.fromkeys("abc", "does not hold") | dict.fromkeys(
        "def", "not evaluated")
    assert "CV-SMC failed (%s); RV-SMC failed (same reason)" % UNREACHABLE in claims["a"]["evidence"]
    assert "tracking/ideal/cv_smc, which is error: missing file: plant.fmu" in claims["e"]["evidence"]


def _table(n=101, stop=0.1):
    """A run table [SI units]: the TCP approaching a fixed target, a decaying torque."""
    t = np.linspace(0.0, stop, n)
    x_ref, y_ref = np.full(n, 0.0866), np.full(n, 0.25)
    decay = np.exp(-t / 0.03)
    return {"time": t, "x": x_ref - 0.05 * decay, "y": y_ref - 0.03 * decay, "x_ref": x_ref, "y_ref": y_ref,
            "tau1": 20 * decay, "tau2": -10 * decay}


@pytest.mark.parametrize("kind", list(KINDS))
def test_report_over_kpi_values_that_are_not_numbers(kind, tmp_path):
    out = tmp_path / "edge"
    ids = ["regulation/ideal/pid", "regulation/ideal/sfc", "regulation/ideal/cv_smc"]
    _write_run(out, ids[0], "ok", value=KINDS[kind], table=_table())
    _write_run(out, ids[1], "ok", value=KINDS[kind])                        # no time series at all
    failed = {k: v[:40] for k, v in _table().items()}
    failed["x"][30:] = np.nan                                                # a non-finite state at the end
    _write_run(out, ids[2], "failed", "non-finite state at t = 0.03 s", value=KINDS[kind], table=failed)
    _write_meta(out, ids)
    paths = report.build(out, jobs=1)
    md, page = paths["md"].read_text(), paths["html"].read_text()
    # the KPI tables: a dash (explained) or 0 for the ok runs, the status for the failed one
    kpis = _section(md, "KPI tables")
    shown = "0" if KINDS[kind] == 0.0 else NO_VALUE
    assert "'%s' = no value" % NO_VALUE in kpis
    # a run without a saturated_time (None, or not recorded) had no actuator: said so, not a dash
    no_actuator = int(KINDS[kind] is None or KINDS[kind] is MISSING)
    for c in ("PID", "SFC"):
        assert kpis.count("| %s | %s |" % (c, shown)) == len(KPI_NAMES) - no_actuator
        assert kpis.count("| %s | no actuator |" % c) == no_actuator
    assert kpis.count("| CV-SMC | failed |") == len(KPI_NAMES)
    assert "nan" not in kpis.lower() and "inf |" not in kpis
    # no positive KPI value: no KPI overview, said; the time-series figures of the runs with data are drawn
    assert "No KPI overview" in md
    names = sorted(p.name for p in paths["figures"])
    assert names == ["regulation-ideal-%s.png" % k for k in ("inputs", "kpis", "response")]
    # the CV-SMC run asks for the sliding-surface figure, but no run stored its surfaces
    assert "surfaces figure: no run of this group has sliding-surface window statistics" in md
    linked = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)", md)
    assert sorted(linked) == ["figures/" + n for n in names] and len(_images(page)) == len(names)
    for p in paths["figures"]:
        _check_png(p.read_bytes())
    _strict_json((out / "claims.json").read_text())


def test_report_says_which_group_figures_it_left_out(tmp_path):
    out = tmp_path / "partial"
    ids = ["regulation/ideal/pid", "regulation/disturbance/pid"]
    _write_run(out, ids[0], "ok", value=1.0, table=_table())
    _write_run(out, ids[1], "failed", "diverged at t = 0 s")
    _write_meta(out, ids)
    paths = report.build(out, jobs=1)
    md = paths["md"].read_text()
    assert sorted(p.name for p in paths["figures"]) == [
        "regulation-ideal-%s.png" % k for k in ("inputs", "kpis", "response")] + ["regulation-overview.png"]
    group = md[md.index("### regulation, disturbance"):]
    assert "![" not in group
    assert "Not drawn, no data: response figure: no run of this group has a stored time series" in group
    assert "(runs: PID failed)" in group


FAILING = """
name = "failing"
description = "every run fails before its first step: the arm cannot reach the target"
problems = ["regulation"]
variants = ["ideal"]
controllers = ["cv_smc", "pid"]
set = ["simulation.stop=0.01", "plant.l1=1e-9"]
"""


def test_a_campaign_whose_runs_all_fail_writes_its_summary_and_report(tmp_path, fmu_dir):
    spec = tmp_path / "failing.toml"
    spec.write_text(FAILING)
    out = tmp_path / "out"
    res = api.run_campaign(campaign.load(spec), out, jobs=1, progress=False)
    assert res["ok"] == 0 and res["runs"] == 2
    for name in ("summary.csv", "summary.json", "report.md", "report.html", "claims.json"):
        assert (out / name).is_file()
    md = (out / "report.md").read_text()
    section = _section(md, "Runs that are not ok")
    assert "regulation/ideal/cv_smc" in section and "regulation/ideal/pid" in section
    assert "reachable annulus" in section
    assert not list((out / "figures").glob("*.png")) and "![" not in md


def test_report_compare_puts_both_verdicts_side_by_side(done, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(done, other)
    res = subprocess.run([sys.executable, "-m", "harness", "report", str(done), "--compare", str(other)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    md = (done / "report.md").read_text()
    assert "| verdict, the thesis's gains | verdict, the thesis's gains | what changed |" in md
    claims = md[md.index("## Claims of the thesis"):md.index("## Runs that are not ok")]
    rows = [line for line in claims.splitlines() if line.startswith("| (")]
    assert len(rows) == 6 and all("Unchanged" in r or "Not comparable" in r for r in rows)
    bad = subprocess.run([sys.executable, "-m", "harness", "report", str(done), "--compare", str(tmp_path / "none")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "not a campaign folder" in bad.stderr
    # the report without --compare has its single verdict column again
    assert subprocess.run([sys.executable, "-m", "harness", "report", str(done)], capture_output=True,
                          timeout=300).returncode == 0
    assert "| verdict |" in (done / "report.md").read_text()


def _strip_arm(folder):
    """A campaign folder as runs saved it before they recorded their arm: no [arm], no "arm"."""
    for path in folder.rglob("scenario.toml"):
        text = path.read_text()
        assert "\n[arm]\n" in text
        path.write_text(text[:text.index("\n[arm]\n")] + "\n")
    for path in folder.rglob("kpis.json"):
        report = json.loads(path.read_text())
        report.pop("arm", None)
        path.write_text(json.dumps(report, indent=2) + "\n")


def test_a_folder_saved_before_runs_recorded_their_arm_reports_and_compares_the_same(done, tmp_path):
    new, old = tmp_path / "new", tmp_path / "old"
    shutil.copytree(done, new)
    shutil.copytree(done, old)
    _strip_arm(old)
    for folder, other in ((new, None), (old, None), (new, old)):
        cmd = [sys.executable, "-m", "harness", "report", str(folder)] + (["--compare", str(other)] if other else [])
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        if other is None:
            (folder / "alone.md").write_text((folder / "report.md").read_text().replace(folder.name, "DIR"))
    assert (old / "alone.md").read_text() == (new / "alone.md").read_text()
    md = (new / "report.md").read_text()
    claims = md[md.index("## Claims of the thesis"):md.index("## Runs that are not ok")]
    rows = [line for line in claims.splitlines() if line.startswith("| (")]
    assert len(rows) == 6 and all("Unchanged" in r or "Not comparable" in r for r in rows)

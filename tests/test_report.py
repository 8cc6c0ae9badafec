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

from harness import campaign, campaign_run
from small_campaign import small_campaign

SMALL = small_campaign(0.05, problems=("regulation", "tracking"))
CHROMIUM = "/usr/bin/chromium"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def done(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("report")
    spec = tmp / "small.toml"
    spec.write_text(SMALL)
    out = tmp / "out"
    res = campaign_run.run_campaign(campaign.load(spec), out, jobs=2, progress=False, make_report=True)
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
    # per group (2 problems): response, inputs, surfaces, KPI curves; per problem: overview
    assert len(figures) == 2 * 4 + 2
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

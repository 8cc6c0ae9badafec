"""The report's document (harness.report.document): the same blocks as Markdown and as self-contained
HTML, text escaped, figures linked in one and embedded in the other."""

import base64
import re

from harness.report.document import Doc, inline

PNG = b"\x89PNG\r\n\x1a\nnot really an image"


def _doc(tmp_path):
    fig = tmp_path / "figures" / "a.png"
    fig.parent.mkdir()
    fig.write_bytes(PNG)
    doc = Doc()
    doc.h(1, "Campaign <x> & co")
    doc.h(2, "KPI tables", "kpis")
    doc.p("**bold** and `code`, a <tag>")
    doc.table(["name", "a|b"], [["pid", "1\n2"], ["sfc", "3"]], [["", "num"], ["", "failed"]])
    doc.grid([("left", ["k"], [["v"]], None), ("right", ["k"], [["w"]], [["num"]])])
    doc.fig(fig, "a caption <with> \"quotes\"")
    return doc


def test_markdown(tmp_path):
    md = _doc(tmp_path).markdown(tmp_path)
    assert md.startswith("# Campaign <x> & co\n\n## KPI tables\n\n**bold** and `code`, a <tag>\n")
    assert "| name | a\\|b |\n|---|---|\n| pid | 1 2 |\n| sfc | 3 |\n" in md   # pipes escaped, newlines folded
    assert "**left**\n\n| k |\n|---|\n| v |\n" in md and "**right**" in md
    assert '![a caption <with> "quotes"](figures/a.png)' in md    # linked relative to the report's folder


def test_html_is_self_contained_and_escaped(tmp_path):
    page = _doc(tmp_path).html("Campaign <x>")
    assert page.startswith("<!DOCTYPE html>") and page.endswith("</body></html>\n")
    assert "<title>Campaign &lt;x&gt;</title>" in page and "<style>" in page
    assert "<h1>Campaign &lt;x&gt; &amp; co</h1>" in page and '<h2 id="kpis">KPI tables</h2>' in page
    assert "<p><strong>bold</strong> and <code>code</code>, a &lt;tag&gt;</p>" in page
    assert '<td class="num">1\n2</td>' in page and '<td class="failed">3</td>' in page and "<td>pid</td>" in page
    assert page.count('<div class="cell"><h4>') == 2
    (data,) = re.findall(r'<img src="data:image/png;base64,([^"]+)" alt="([^"]*)"', page)
    assert base64.b64decode(data[0]) == PNG and data[1] == "a caption &lt;with&gt; &quot;quotes&quot;"
    assert "<figcaption>a caption &lt;with&gt; &quot;quotes&quot;</figcaption>" in page
    assert "figures/a.png" not in page and "<script" not in page


def test_inline_marks_bold_and_code_and_escapes_the_rest():
    assert inline("**a** `b<c>` d & e") == "<strong>a</strong> <code>b&lt;c&gt;</code> d &amp; e"
    assert inline("2 * 3 ** 4") == "2 * 3 ** 4"

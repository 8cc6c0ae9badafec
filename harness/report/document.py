"""The report's document: headings, paragraphs, tables, small side-by-side tables and figures, written
both as Markdown (figures linked) and as one self-contained HTML page (figures embedded as base64 PNG)."""

import base64
import html
import os
import re
from pathlib import Path


class Doc:
    """Blocks rendered both as Markdown and as HTML."""

    def __init__(self):
        self.blocks = []

    def h(self, level, text, anchor=None):
        self.blocks.append(("h", level, text, anchor))

    def p(self, text):
        self.blocks.append(("p", text))

    def table(self, header, rows, classes=None):
        self.blocks.append(("table", header, rows, classes))

    def fig(self, path, caption):
        self.blocks.append(("fig", path, caption))

    def grid(self, items):
        """Small titled tables side by side in HTML, one after another in Markdown: [(title, header, rows, classes)]."""
        self.blocks.append(("grid", items))

    def markdown(self, out_dir):
        lines = []
        for b in self.blocks:
            if b[0] == "h":
                lines += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                lines += [b[1], ""]
            elif b[0] == "table":
                lines += self._md_table(b[1], b[2])
            elif b[0] == "grid":
                for title, header, rows, _ in b[1]:
                    lines += ["**%s**" % title, ""]
                    lines += self._md_table(header, rows)
            elif b[0] == "fig":
                rel = os.path.relpath(b[1], out_dir)
                lines += ["![%s](%s)" % (b[2], rel), "", "*%s*" % b[2], ""]
        return "\n".join(lines)

    @staticmethod
    def _md_table(header, rows):
        def esc(s):
            return str(s).replace("|", "\\|").replace("\n", " ")
        lines = ["| " + " | ".join(esc(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
        return lines + [""]

    @staticmethod
    def _html_table(header, rows, classes):
        out = ["<table><thead><tr>%s</tr></thead><tbody>"
               % "".join("<th>%s</th>" % html.escape(str(h)) for h in header)]
        for i, r in enumerate(rows):
            cells = []
            for j, c in enumerate(r):
                cls = classes[i][j] if classes and classes[i] and classes[i][j] else ""
                cells.append("<td%s>%s</td>" % (' class="%s"' % cls if cls else "", inline(str(c))))
            out.append("<tr>%s</tr>" % "".join(cells))
        out.append("</tbody></table>")
        return out

    def html(self, title):
        out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
               "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
               "<title>%s</title>" % html.escape(title), "<style>", CSS, "</style></head><body>"]
        for b in self.blocks:
            if b[0] == "h":
                anchor = (' id="%s"' % html.escape(b[3])) if b[3] else ""
                out.append("<h%d%s>%s</h%d>" % (b[1], anchor, html.escape(b[2]), b[1]))
            elif b[0] == "p":
                out.append("<p>%s</p>" % inline(b[1]))
            elif b[0] == "table":
                out += self._html_table(b[1], b[2], b[3])
            elif b[0] == "grid":
                out.append('<div class="grid">')
                for t, header, rows, classes in b[1]:
                    out.append('<div class="cell"><h4>%s</h4>' % html.escape(t))
                    out += self._html_table(header, rows, classes)
                    out.append("</div>")
                out.append("</div>")
            elif b[0] == "fig":
                data = base64.b64encode(Path(b[1]).read_bytes()).decode("ascii")
                out.append('<figure><img src="data:image/png;base64,%s" alt="%s"><figcaption>%s</figcaption>'
                           '</figure>' % (data, html.escape(b[2], quote=True), html.escape(b[2])))
        out.append("</body></html>")
        return "\n".join(out) + "\n"


def inline(text):
    """Markdown-ish inline: **bold** and `code`, everything else escaped."""
    s = html.escape(text)
    s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
    s = re.sub(r"`(.+?)`", r"<code>\1</code>", s)
    return s


CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; max-width: 1500px; margin: 1.5em auto;
       padding: 0 1.5em; color: #111; line-height: 1.4; background: #fff; }
h1 { font-size: 1.7em; border-bottom: 2px solid #333; padding-bottom: .2em; }
h2 { font-size: 1.35em; border-bottom: 1px solid #999; margin-top: 1.8em; }
h3 { font-size: 1.12em; margin-top: 1.4em; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: .9em; }
th, td { border: 1px solid #bbb; padding: .25em .55em; vertical-align: top; text-align: left; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.holds { background: #d9f2d9; font-weight: bold; }
td.partly { background: #fff1c7; font-weight: bold; }
td.nothold { background: #f8d4d4; font-weight: bold; }
td.na { background: #eee; }
td.failed { color: #b00; font-weight: bold; }
figure { margin: 1em 0 2em; page-break-inside: avoid; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #333; margin-top: .3em; }
code { background: #f3f3f3; padding: 0 .2em; }
.grid { display: flex; flex-wrap: wrap; gap: 0 2em; }
.grid .cell h4 { margin: .8em 0 .2em; font-size: .95em; }
@media print { body { max-width: none; } h2 { page-break-before: auto; } }
"""

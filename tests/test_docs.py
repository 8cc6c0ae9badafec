"""README.md and docs/*.md as a reader follows them: links resolve, named files exist, the cheap examples run.

Conventions for the pages (what this module checks):

- Links. Every relative link, [text](path) or [text](path#anchor), names a file that exists
  (relative to the page) and, with an anchor, a heading of that file by its GitHub slug
  (lower case; punctuation other than - and _ dropped; spaces to -; a repeated heading gets
  -1, -2, ...). A bare (#anchor) is a heading of the page itself.
- Files. A name in backticks that starts with one of the repository's folders (ROOTS) or is one
  of its top-level files, e.g. `harness/cosim/master.py` or `fmus/fmi3/`, exists. Skipped: names
  with a placeholder (<, *, ..., $, {, a space), names under out/, and the build artefacts under
  fmus/ and build/ when nothing is built. A dotted module name, `harness.fmus.process.exit_process`,
  `plant_fmu.physics`, names a module of the tree and, after it, at most one name that module
  defines or imports.
- Examples. A line `<!-- test: run -->` (or `<!-- test: run, exit N -->`) just before an
  indented block runs the block's commands (its lines starting with `python`, or `$ python`),
  in page order, in one temporary folder per page, with this tree on PYTHONPATH and the FMUs
  built; each must exit 0 (or N). Where the block uses `$ ` prompts, the lines after a command,
  up to the next prompt, are its expected output (stdout, then stderr), line by line; `...` in
  an expected line stands for any text. `<!-- test: file -->` just before a ```python block
  whose first line is `# NAME.py` writes that block to NAME.py in the folder, for a later
  example to run. Mark only examples that take a few seconds: this module stays under ~30 s.
- Pages. Every docs/*.md is linked from the README's "## Docs" and starts, after its title,
  with one line saying what it covers that links back to the README.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
ROOTS = ("fmu_runtime", "plant_fmu", "controller_fmus", "harness", "tests", "docs", "fmus", "build", ".ci")
ROOT_FILES = ("README.md", "pyproject.toml")
ARTEFACTS = ("fmus", "build")
MODULE_ROOTS = ("harness", "fmu_runtime", "plant_fmu", "controller_fmus")
PLACEHOLDER = re.compile(r"[<>*${} ]|\.\.\.")
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")
CODE = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"^(?:%s)(?:\.[A-Za-z_][A-Za-z0-9_]*)+$" % "|".join(MODULE_ROOTS))
MARK = re.compile(r"^<!-- test: (run|file)(?:, exit (\d+))? -->$")


def _rel(page):
    return page.relative_to(ROOT).as_posix()


def _prose(text):
    """The page's lines outside fenced code blocks, as (line number, line)."""
    out, fenced = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            out.append((number, line))
    return out


def slug(heading):
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(path):
    """The anchors of a markdown file's headings, repeated ones numbered as GitHub does."""
    seen, out = {}, set()
    for _, line in _prose(path.read_text(encoding="utf-8")):
        match = re.match(r"^#{1,6} (.*)$", line)
        if match:
            base = slug(match.group(1))
            n = seen.get(base, 0)
            seen[base] = n + 1
            out.add(base if n == 0 else "%s-%d" % (base, n))
    return out


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_links_resolve(page):
    bad = []
    for number, line in _prose(page.read_text(encoding="utf-8")):
        for target in LINK.findall(line):
            if re.match(r"^[a-z]+:", target):
                continue  # http:, https:, mailto:
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.is_file():
                bad.append("line %d: %s: no file %s" % (number, target, dest))
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                bad.append("line %d: %s: %s has no heading with anchor #%s" % (number, target, dest.name, anchor))
    assert not bad, "\n".join(bad)


def _module_problem(name):
    """Why a dotted name does not name a module of the tree (and a name it defines), or None."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:i])
        module = base.with_suffix(".py") if base.with_suffix(".py").is_file() else base / "__init__.py"
        if module.is_file():
            break
    else:
        return "no module %s" % parts[0]
    rest = parts[i:]
    if len(rest) > 1:
        return "%s has no module %s" % (".".join(parts[:i]), rest[0])
    if rest and not re.search(r"\b%s\b" % re.escape(rest[0]), module.read_text(encoding="utf-8")):
        return "%s does not define %s" % (module.relative_to(ROOT), rest[0])
    return None


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_named_files_and_modules_exist(page):
    built = (ROOT / "fmus").is_dir()
    bad = []
    for number, line in _prose(page.read_text(encoding="utf-8")):
        for name in CODE.findall(line):
            if DOTTED.match(name):
                problem = _module_problem(name)
                if problem:
                    bad.append("line %d: `%s`: %s" % (number, name, problem))
                continue
            first = name.split("/", 1)[0]
            if PLACEHOLDER.search(name) or not (("/" in name and first in ROOTS) or name in ROOT_FILES):
                continue
            if first in ARTEFACTS and not built:
                continue
            if not (ROOT / name).exists():
                bad.append("line %d: `%s` does not exist" % (number, name))
    assert not bad, "\n".join(bad)


def test_every_page_is_in_the_readme_index_and_links_back():
    readme = PAGES[0].read_text(encoding="utf-8")
    start = readme.index("\n## Docs\n")
    end = readme.find("\n## ", start + 1)
    index = readme[start:end if end >= 0 else None]
    listed = {(ROOT / target).resolve() for target in LINK.findall(index)}
    for page in PAGES[1:]:
        assert page.resolve() in listed, "%s is not in the README's ## Docs" % _rel(page)
        lines = page.read_text(encoding="utf-8").splitlines()
        assert lines[0].startswith("# ") and lines[1] == "", _rel(page)
        assert "](../README.md)" in lines[2], "%s: the line after the title must link back to the README" % _rel(page)


# --- the examples -----------------------------------------------------------------

def examples(page):
    """The page's marked examples in order: ("file", name, text) or ("run", exit code, [(command, expected)])."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out = []
    for i, line in enumerate(lines):
        mark = MARK.match(line)
        if not mark:
            continue
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        if mark.group(1) == "file":
            assert lines[j] == "```python", "%s:%d: test: file must precede a ```python block" % (_rel(page), i + 1)
            end = lines.index("```", j + 1)
            name = re.match(r"^# (\S+\.py)$", lines[j + 1]).group(1)
            out.append(("file", name, "\n".join(lines[j + 1:end]) + "\n"))
            continue
        block = []
        while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
            block.append(lines[j][4:].rstrip())
            j += 1
        while block and not block[-1]:
            block.pop()
        prompts = any(b.startswith("$ ") for b in block)
        commands = []
        for b in block:
            if prompts and b.startswith("$ "):
                commands.append((b[2:], []))
            elif prompts and commands:
                commands[-1][1].append(b)
            elif not prompts and b.startswith("python"):
                commands.append((b, None))
        assert commands, "%s:%d: a test: run mark before no command" % (_rel(page), i + 1)
        out.append(("run", int(mark.group(2) or 0), commands))
    return out


def _matches(expected, line):
    return re.fullmatch(".*?".join(re.escape(part) for part in expected.split("...")), line) is not None


@pytest.mark.parametrize("page", [p for p in PAGES if examples(p)], ids=_rel)
def test_marked_examples_run_as_written(page, tmp_path, fmu_dir):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for kind, what, body in examples(page):
        if kind == "file":
            (tmp_path / what).write_text(body, encoding="utf-8")
            continue
        for command, expected in body:
            res = subprocess.run(re.sub(r"^python\b", lambda _: sys.executable, command), shell=True, cwd=tmp_path,
                                 capture_output=True, text=True, timeout=300, env=env)
            assert res.returncode == what, "%s: %s\nexit %d\n%s%s" % (_rel(page), command, res.returncode,
                                                                      res.stdout, res.stderr)
            if expected is not None:
                got = [line.rstrip() for line in (res.stdout + res.stderr).splitlines()]
                assert len(got) == len(expected) and all(map(_matches, expected, got)), \
                    "%s: %s\nexpected:\n%s\ngot:\n%s" % (_rel(page), command, "\n".join(expected), "\n".join(got))


# A citation of an equation's home in code or a campaign file: the page's name, a comma, then one of its
# headings, quoted or not, before a colon (a name the line wraps is not checked).
CITATION = re.compile(r'docs/models\.md, (?:"([^"\n]+)"|([A-Z][^:,;()"\n]*?)\s*(?=[:,;)(]))')


def test_code_cites_sections_that_docs_models_has():
    headings = {line.lstrip("#").strip() for line in (ROOT / "docs" / "models.md").read_text().splitlines()
                if line.startswith("#")}
    tracked = subprocess.run(["git", "ls-files", "*.py", "*.toml", "*.c"], cwd=ROOT, capture_output=True,
                             text=True).stdout.split()
    if not tracked:
        pytest.skip("not a git checkout: no list of tracked files")
    cited, unknown = 0, []
    for rel in tracked:
        for k, line in enumerate((ROOT / rel).read_text().splitlines(), 1):
            for m in CITATION.finditer(line):
                cited += 1
                name = (m.group(1) or m.group(2)).strip()
                if name not in headings:
                    unknown.append("%s:%d: %r" % (rel, k, name))
    assert cited > 50
    assert not unknown, "\n".join(unknown)

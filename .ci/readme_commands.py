"""Print one of README.md's two commands, as written there, for .ci/run to execute.

README.md's section "## Two commands" holds exactly two indented command
lines: the main job (it ends with `campaign thesis ...`) and the tests (it
ends with `pytest ...`). CI runs them from this one place, so what a
newcomer copies is what CI proves (tests/test_readme.py checks the section).

    python3 .ci/readme_commands.py main|tests
"""

import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"
SECTION = "## Two commands"


def commands(text=None):
    """{"main": command, "tests": command} from the README's section; ValueError if it is not as expected."""
    text = README.read_text(encoding="utf-8") if text is None else text
    lines = text.splitlines()
    try:
        start = lines.index(SECTION) + 1
    except ValueError:
        raise ValueError("README.md has no section %r" % SECTION) from None
    body = []
    for line in lines[start:]:
        if line.startswith("## "):
            break
        body.append(line)
    found = [line.strip() for line in body if line.startswith("    ") and line.strip()]
    if len(found) != 2:
        raise ValueError("README.md's %r holds %d indented command lines, expected 2" % (SECTION, len(found)))
    out = {}
    for command in found:
        last = command.rsplit("&&", 1)[-1].strip()
        kind = "tests" if last.startswith("python -m pytest") else "main" if " campaign " in last else None
        if kind is None or kind in out:
            raise ValueError("README.md's %r: cannot tell which command this is: %r" % (SECTION, command))
        out[kind] = command
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in ("main", "tests"):
        sys.exit("usage: python3 .ci/readme_commands.py main|tests")
    try:
        print(commands()[sys.argv[1]])
    except ValueError as exc:
        sys.exit("error: %s" % exc)

"""README.md as a newcomer reads it: its two commands are what CI runs, its Python example runs, it is short."""

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _readme_commands():
    spec = importlib.util.spec_from_file_location("readme_commands", ROOT / ".ci" / "readme_commands.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_two_commands_are_what_ci_runs():
    cmds = _readme_commands().commands()
    main, tests = cmds["main"], cmds["tests"]
    assert main.startswith("python3 -m venv .venv && . .venv/bin/activate && pip install -e . ")
    assert main.endswith("python -m harness campaign thesis --out out/thesis")  # what a newcomer types first
    assert tests.startswith("python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[test]' ")
    assert tests.endswith("python -m pytest -q")
    ci = (ROOT / ".ci" / "run").read_text()
    # CI takes both from the README (one place) and runs them; it runs no test command of its own
    assert '$(python3 .ci/readme_commands.py main)' in ci and '$(python3 .ci/readme_commands.py tests)' in ci
    assert 'eval "$MAIN_COMMAND"' in ci and 'eval "$TESTS_COMMAND"' in ci
    assert "pytest" not in ci.replace("$TESTS_COMMAND", "")
    assert "counts[\"ok\"] != 40" in ci and "report.html" in ci


def test_extractor_refuses_a_changed_section():
    mod = _readme_commands()
    with pytest.raises(ValueError, match="2"):
        mod.commands(README.replace("    python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[test]'",
                                    "python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[test]'"))
    with pytest.raises(ValueError, match="no section"):
        mod.commands(README.replace("## Two commands", "## Commands"))


def _section(title):
    start = README.index(title)
    end = README.find("\n## ", start + len(title))
    return README[start:end if end >= 0 else None]


def test_python_api_example_runs_as_written(tmp_path, fmu_dir):
    section = _section("## From Python")
    shell = re.findall(r"^    (python -m harness .*)$", section, re.M)
    code = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(shell) == 1 and len(code) == 1
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # this tree's harness, whatever is installed
    prep = subprocess.run(shell[0].replace("python", sys.executable, 1), shell=True, cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, env=env)
    assert prep.returncode in (0, 1), prep.stderr  # smoke holds a run that fails by design
    assert (tmp_path / "out" / "smoke" / "summary.json").is_file()
    script = tmp_path / "example.py"
    script.write_text(code[0])  # as written: it ends as any script
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    out = res.stdout.splitlines()
    assert out[0].startswith("ok settles in ") and "peak torque" in out[0]
    assert out[2].startswith("{'runs': 10, 'ok': 8, 'failed': 2, 'error': 0, 'missing': 0}")
    assert sum(" ok " in line for line in out[3:13]) == 8
    assert out[-1].startswith("ok ") and out[-1].endswith("stored samples")


def test_readme_is_the_front_door_not_the_manual():
    # the manual is docs/ (tests/test_docs.py checks its pages and the README's index of them)
    assert len(README.splitlines()) <= 260

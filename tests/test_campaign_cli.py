"""The campaign subcommand's help: the built-in campaigns under NAME, the built-in gains files under --gains;
--run-timeout of campaign and tune, and its refusals."""

import pytest

from harness import cli
from harness.studies import campaign_file


def _help(capsys, monkeypatch, *args):
    monkeypatch.setenv("COLUMNS", "1000")  # one line per paragraph: names are not wrapped at their hyphens
    with pytest.raises(SystemExit):
        cli.make_parser().parse_args([*args, "--help"])
    return capsys.readouterr().out


def test_campaign_help_lists_the_campaigns_and_gains_lists_the_gains_files(capsys, monkeypatch):
    text = _help(capsys, monkeypatch, "campaign")
    description = next(line for line in text.splitlines() if "Built-in campaigns: " in line)
    listed = description.split("Built-in campaigns: ", 1)[1].split(". ", 1)[0].split(", ")
    assert listed == campaign_file.builtin_names()
    gains = next(line for line in text.splitlines() if line.lstrip().startswith("--gains"))
    assert gains.endswith("a built-in gains file: %s" % ", ".join(campaign_file.builtin_gains()))
    for name in campaign_file.builtin_gains():
        assert name not in description
    assert "docs/campaigns.md" in description


@pytest.mark.parametrize("command", [["campaign", "smoke"], ["tune", "regulation"]])
@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_run_timeout_must_be_a_positive_number(command, value, tmp_path, capsys):
    code = cli.main([*command, "--out", str(tmp_path / "o"), "--run-timeout", value])
    assert code == 2
    assert capsys.readouterr().err == "error: --run-timeout must be a positive number of seconds\n"
    assert not (tmp_path / "o").exists()


def test_run_timeout_is_in_both_helps(capsys, monkeypatch):
    for command in ("campaign", "tune"):
        assert "--run-timeout SECONDS" in _help(capsys, monkeypatch, command)

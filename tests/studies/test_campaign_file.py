"""The campaign file format: the refusals of a malformed definition, the built-in campaigns and gains files."""

import tomllib

import pytest

from harness.studies import campaign, campaign_file


@pytest.mark.parametrize("text, message", [
    ('name = "x"\nfoo = 1\n', "unknown campaign key"),
    ('variants = ["windy"]\n', "not a thesis variant"),
    ('controllers = ["pid"]\n[controller.x]\nfrom = "pid"\n', "not listed"),
    ('set = ["plant"]\n', "section.key=value"),
    ('[monte_carlo]\nsamples = 2\n[[monte_carlo.draw]]\nkey = "plant.m1"\ndist = "beta"\n', "uniform, normal, seed"),
    ('problem = "p"\n', "'problem' labels a file base"),
    ('store_decimation = 0\n', "store_decimation = 0 must be a positive integer"),
    ('[[sweep]]\nkey = "controller"\nvalues = [1.0]\n', "sweep 1: key must be 'section.key'"),
    ('[[sweep]]\nkey = "controller.k"\nname = "sample"\nvalues = [1.0]\n[monte_carlo]\nsamples = 1\n',
     "axis names must be unique"),
    ('[monte_carlo]\nsamples = 1\nseed = -1\n', "monte_carlo.seed = -1 must be a non-negative integer"),
])
def test_a_malformed_definition_is_refused(tmp_path, text, message):
    with pytest.raises(campaign_file.CampaignError, match=message):
        campaign_file.normalize(tomllib.loads(text), tmp_path)


def test_the_built_in_campaigns_and_gains_files_are_apart():
    campaigns, gains = campaign_file.builtin_names(), campaign_file.builtin_gains()
    assert set(campaigns) >= {"thesis", "thesis-tuned", "fronts", "robustness", "smoke", "redundant", "spatial",
                              "spatial-tuned"}
    assert gains == ["hardware-industrial-gains", "hardware-lab-gains", "redundant-gains", "spatial-tuned-gains",
                     "thesis-tuned-gains"]
    assert not set(campaigns) & set(gains)
    with pytest.raises(campaign_file.CampaignError, match="nor a built-in campaign"):
        campaign_file.read_definition("thesis-tuned-gains")   # a gains file is not a campaign


def test_a_built_in_gains_file_by_name(tmp_path, fmu_dir):
    tuned = campaign.load("thesis-tuned")
    assert tuned.spec["gains"] == str(campaign_file.GAINS_DIR / "thesis-tuned-gains.toml")
    by_name = campaign.load("thesis", gains="thesis-tuned-gains")
    assert by_name.spec["gains"] == tuned.spec["gains"]
    assert [t["scenario"]["controller"] for t in by_name.tasks] == [t["scenario"]["controller"] for t in tuned.tasks]
    # a file of that name in the current folder is the file, not the built-in one
    assert campaign_file.gains_path(tmp_path / "thesis-tuned-gains") == str(tmp_path / "thesis-tuned-gains")


# --- matrix = "spatial": the UR5's built-in matrix -----------------------------------------------

def test_the_spatial_matrix_expands_the_ur5_cells_and_a_thesis_spec_stays_as_it_was(fmu_dir):
    from harness.core import ur5_study

    spec = campaign_file.normalize({"matrix": "spatial"}, ".")
    assert spec["matrix"] == "spatial" and spec["problems"] == list(ur5_study.PROBLEMS)
    assert [c["name"] for c in spec["controllers"]] == ["cv_smc", "rv_smc"]
    assert "matrix" not in campaign_file.normalize({}, ".")
    c = campaign.load("spatial")
    assert len(c.tasks) == 20
    task = next(t for t in c.tasks if t["id"] == "tracking/uncertainty/rv_smc")
    assert task["scenario"]["plant"]["payload"] == 2.0 and task["scenario"]["controller"]["fmu"] == "RvSmc6.fmu"


@pytest.mark.parametrize("raw, message", [
    ({"matrix": "ur5"}, "matrix = 'ur5' is not one of thesis, spatial"),
    ({"matrix": "spatial", "controllers": ["pid"]}, "controller 'pid' is not a thesis controller \\(cv_smc, rv_smc\\)"),
    ({"matrix": "spatial", "base": "x.toml"}, "names a built-in matrix; a file base has none"),
])
def test_a_bad_matrix_is_refused_in_one_line(raw, message):
    with pytest.raises(campaign_file.CampaignError, match=message):
        campaign_file.normalize(raw, ".")

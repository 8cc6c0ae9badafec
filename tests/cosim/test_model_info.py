"""harness.cosim.model_info: an FMU's model description, read once per file version per process, and its
parameters' types, choices and the problems of values they cannot take."""

import shutil

import pytest

from harness.cosim import model_info
from harness.core import run
from harness.cosim.model_info import ModelError, ModelInfo
from support.toml_text import toml_text


def test_read_once_per_file_version(fmu_dir, tmp_path):
    path = tmp_path / "CvSmc.fmu"
    shutil.copyfile(fmu_dir / "CvSmc.fmu", path)
    first = ModelInfo.of(path)
    assert ModelInfo.of(str(path)) is first and model_info.parameters(path) is first.parameters
    shutil.copyfile(fmu_dir / "RvSmc.fmu", path)   # rebuilt under the same name: read again
    again = ModelInfo.of(path)
    assert again is not first and "space" in again.parameters and "law" not in again.parameters


def test_what_it_reads(fmu_dir, fmu3_dir):
    for folder, version in ((fmu_dir, 2), (fmu3_dir, 3)):
        info = ModelInfo.of(folder / "CvSmc.fmu")
        assert info.version == version and info.co_simulation is not None
        law = info.parameters["law"]
        assert law.type == "String" and law.choices == ("simplified", "equivalent") and law.start == "simplified"
        assert info.parameters["k"].time_exponent is not None and info.parameters["k"].minimum == 0.0
        assert info.torques("output") == ("tau1", "tau2") and info.torques("input") == ()
        assert ModelInfo.of(folder / "Manipulator3.fmu").torques("input") == ("tau1", "tau2", "tau3")
        assert info.named("input", "Real")[:4] == ["theta1", "theta2", "omega1", "omega2"]


def test_not_an_fmu_is_one_error(tmp_path):
    (tmp_path / "x.fmu").write_bytes(b"PK\x05\x06" + bytes(18))  # an empty zip
    with pytest.raises(ModelError, match="x.fmu is not an FMU with a readable modelDescription.xml"):
        ModelInfo.of(tmp_path / "x.fmu")


def test_a_run_reads_each_model_description_once(fmu_dir, tmp_path, monkeypatch):
    """One fmpy parse per FMU file for checks, instances and the run alike (three before the ModelInfo)."""
    import fmpy

    for name in ("Manipulator.fmu", "Pid.fmu"):
        shutil.copyfile(fmu_dir / name, tmp_path / name)   # files this process has not read yet
    calls = []
    real = fmpy.read_model_description
    monkeypatch.setattr(fmpy, "read_model_description", lambda path, *a, **k: calls.append(path) or real(path, *a, **k))
    prepared = run.Prepared("thesis/regulation/ideal/pid", ["simulation.stop=0.01",
                                                           "plant.fmu=%s" % (tmp_path / "Manipulator.fmu"),
                                                           "controller.fmu=%s" % (tmp_path / "Pid.fmu")])
    result, _ = run.simulate(prepared)
    assert result.status == "ok"
    assert sorted(str(p).rsplit("/", 1)[-1] for p in calls) == ["Manipulator.fmu", "Pid.fmu"]


def test_model_descriptions_carry_the_choices(fmu_dir):
    from fmpy.validation import validate_fmu

    from controller_fmus import cv_smc, rv_smc, trajectory

    for fmu, name, choices in (("CvSmc.fmu", "law", cv_smc.LAWS), ("RvSmc.fmu", "space", rv_smc.SPACES),
                               ("Trajectory.fmu", "shape", trajectory.SHAPES)):
        declared = model_info.parameters(fmu_dir / fmu)
        assert declared[name].type == "String" and declared[name].choices == tuple(choices)
        assert validate_fmu(str(fmu_dir / fmu)) == []
    assert model_info.parameters(fmu_dir / "Pid.fmu")["Kp1"].choices is None


def test_integer_boolean_and_free_string_parameters(fmu_dir):
    seed = model_info.parameters(fmu_dir / "SensorNoise.fmu")["seed"]
    assert seed.type == "Integer" and seed.problem("noise", 7) is None
    for bad in (1.5, True, "7", 2 ** 31):
        assert seed.problem("noise", bad).startswith("[noise] seed = %s must be an integer" % toml_text(bad))
    table_file = model_info.parameters(fmu_dir / "Trajectory.fmu")["table_file"]
    assert table_file.problem("trajectory", "") is None
    assert "must be a string" in table_file.problem("trajectory", 3)
    flag = model_info.Parameter("flag", "Boolean", "X.fmu")
    assert flag.problem("plant", True) is None
    assert flag.problem("plant", 1) == "[plant] flag = 1 must be true or false (X.fmu: Boolean)"

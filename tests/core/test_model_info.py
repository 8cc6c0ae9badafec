"""harness.core.model_info: an FMU's model description, read once per file version per process."""

import shutil

import pytest

from harness.core import model_info, run
from harness.core.model_info import ModelError, ModelInfo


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

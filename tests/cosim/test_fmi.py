"""harness.cosim.fmi: FMU instances can be created and freed many times in one process."""

import pytest

from harness.cosim.fmi import FmuError, Instance

FMUS = ["Manipulator", "CvSmc", "RvSmc", "Sfc", "Pid"]


def test_instantiate_and_free_repeatedly_in_one_process(fmu_dir):
    # pythonfmu 0.7.0 crashed on the second instantiation of a class without its
    # own __init__ (see harness.fmus.build.STUB): a campaign worker does this per run.
    for _ in range(12):
        instances = [Instance(fmu_dir / (name + ".fmu"), name.lower()) for name in FMUS]
        for inst in instances:
            inst.initialize(0.0)
            inst.exit_initialization()
        for inst in instances:
            inst.close()
            inst.close()  # idempotent


def test_set_up_errors_carry_the_fmu_log(fmu_dir):
    with Instance(fmu_dir / "Manipulator.fmu", "arm") as arm:
        arm.initialize(0.0)
        arm.set_values({"m1": -1.0})
        with pytest.raises(FmuError) as info:
            arm.exit_initialization()
            arm.check(arm.do_step_raw(arm.component, 0.0, 1e-3, 1), "fmi2DoStep")
        assert "m1 = -1.0" in str(info.value)


def test_unknown_variable_names_the_fmu(fmu_dir):
    with Instance(fmu_dir / "Pid.fmu", "pid") as pid:
        with pytest.raises(KeyError, match="no variable 'lam'"):
            pid.vr("lam")


def test_log_messages_reach_the_instance_that_wrote_them(fmu_dir):
    # pythonfmu 0.7.0 calls one instance's logger for all; harness.cosim.fmi routes by instance name.
    first = Instance(fmu_dir / "Pid.fmu", "first")
    second = Instance(fmu_dir / "Manipulator.fmu", "second")
    try:
        first.initialize(0.0)
        second.initialize(0.0)
        first.set_values({"Kp1": float("nan")})
        assert any("Kp1" in text for _, text in first.messages)
        assert not any("Kp1" in text for _, text in second.messages)
    finally:
        first.close()
        second.close()

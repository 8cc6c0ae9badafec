"""harness.cosim.diagram: the one wiring check, made from the model descriptions before anything is instantiated."""

import numpy as np
import pytest

from harness.cosim.diagram import Component, ConfigError, Connection, Diagram, n_steps, split
from harness.cosim.master import Master


def _diagram(fmu_dir, connections=(), external=None, parameters=None, step=1e-3):
    plant = Component("plant", fmu_dir / "Manipulator.fmu", parameters or {})
    ctrl = Component("controller", fmu_dir / "Pid.fmu")
    return Diagram("t", [ctrl, plant], list(connections), 0.0, 0.01, step, external or {})


@pytest.mark.parametrize("connection, message", [
    (Connection("plant.theta1", "plant.nope"), "plant (Manipulator.fmu) has no variable 'nope'"),
    (Connection("plant.theta1", "plant.x"), "plant.x is an output, not an input"),
    (Connection("plant.tau1", "controller.tau1"), "plant.tau1 is an input, not an output"),
    (Connection("ghost.theta1", "plant.tau1"), "unknown component 'ghost' in 'ghost.theta1' (have controller, plant)"),
    (Connection("plant.m1", "controller.theta1"), "plant.m1 is a parameter, not an output"),
    (Connection("plant", "controller.theta1"), "'plant' is not of the form component.variable"),
])
def test_a_wrong_wire_is_one_line_naming_it(fmu_dir, connection, message):
    with pytest.raises(ConfigError) as info:
        _diagram(fmu_dir, [connection]).check()
    assert str(info.value) == message


def test_wires_signals_and_start_values_are_checked(fmu_dir):
    wire = Connection("controller.tau1", "plant.tau1")
    with pytest.raises(ConfigError, match="input plant.tau1 is driven twice"):
        _diagram(fmu_dir, [wire, Connection("controller.tau2", "plant.tau1")]).check()
    with pytest.raises(ConfigError, match="input plant.tau1 is both connected and driven by a signal"):
        _diagram(fmu_dir, [wire], {"plant.tau1": np.zeros(11)}).check()
    with pytest.raises(ConfigError, match=r"signal for plant.tau2 has shape \(3,\), expected \(11,\)"):
        _diagram(fmu_dir, [wire], {"plant.tau2": np.zeros(3)}).check()
    with pytest.raises(ConfigError, match="signal for plant.tau2 is not finite everywhere"):
        _diagram(fmu_dir, [wire], {"plant.tau2": np.full(11, np.nan)}).check()
    with pytest.raises(ConfigError, match=r"noise for controller.theta1 has shape \(2,\), expected \(11,\)"):
        _diagram(fmu_dir, [Connection("plant.theta1", "controller.theta1", [0.0, 0.0])]).check()
    with pytest.raises(ConfigError, match="plant.x is an output; only parameters and inputs take start values"):
        _diagram(fmu_dir, parameters={"x": 0.1}).check()
    with pytest.raises(ConfigError, match="plant .Manipulator.fmu. has no variable 'mass'"):
        _diagram(fmu_dir, parameters={"mass": 0.1}).check()
    with pytest.raises(ConfigError, match="step must be positive"):
        _diagram(fmu_dir, step=0.0).check()
    _diagram(fmu_dir, [wire], {"plant.tau2": np.zeros(11)}, {"m1": 2.0}).check()  # all well


def test_names_and_files(fmu_dir, tmp_path):
    twice = Diagram("t", [Component("a", fmu_dir / "Pid.fmu"), Component("a", fmu_dir / "Sfc.fmu")], [], 0, 1, 0.1)
    with pytest.raises(ConfigError, match="component names must be unique: a, a"):
        twice.check()
    gone = Diagram("t", [Component("a", tmp_path / "Gone.fmu")], [], 0, 1, 0.1)
    with pytest.raises(ConfigError, match="a: FMU file not found"):
        gone.check()
    (tmp_path / "Bad.fmu").write_text("not a zip")
    with pytest.raises(ConfigError, match="a: .*Bad.fmu is not an FMU with a readable modelDescription.xml"):
        Diagram("t", [Component("a", tmp_path / "Bad.fmu")], [], 0, 1, 0.1).check()


def test_the_master_checks_before_it_instantiates(fmu_dir, monkeypatch):
    from harness.cosim import master

    made = []
    monkeypatch.setattr(master, "Instance", lambda *a: made.append(a))
    with pytest.raises(ConfigError, match="no variable 'nope'"):
        Master(_diagram(fmu_dir, [Connection("plant.theta1", "plant.nope")])).load()
    assert made == []


def test_steps_and_references():
    assert n_steps(0.0, 7.5, 1e-4) == 75000 and n_steps(0.5, 0.6, 1e-4) == 1000
    assert Diagram("t", [], [], 0.1, 0.3, 0.1).n_steps == 2
    assert split("plant.theta1") == ("plant", "theta1") and split("a.b.c") == ("a", "b.c")

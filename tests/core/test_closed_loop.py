"""harness.core.closed_loop: one scenario, one loop, its signals as arrays (harness run) or as FMUs (SSP, engines)."""

import numpy as np
import pytest

from harness.core import closed_loop, run

SHORT = ["simulation.stop=0.01"]


def _names(diagram):
    return [c.name for c in diagram.components]


def test_the_same_loop_in_both_forms():
    prepared = run.Prepared("thesis/tracking/noise/cv_smc", SHORT)
    arrays, fmus = prepared.diagram("arrays"), closed_loop.diagram(prepared, "fmus")
    assert _names(arrays) == ["controller", "plant"]
    assert _names(fmus) == ["noise", "controller", "plant", "trajectory"]
    for name in ("controller", "plant"):
        assert arrays.component(name).path == fmus.component(name).path
        assert arrays.component(name).parameters == fmus.component(name).parameters
    feedback = [(c.src, c.dst) for c in arrays.connections if c.dst.startswith("plant.")]
    assert feedback == [("controller.tau1", "plant.tau1"), ("controller.tau2", "plant.tau2")]
    assert feedback == [(c.src, c.dst) for c in fmus.connections if c.dst.startswith("plant.")]
    # arrays: the measured signals ride on the wires with their noise, the reference and tau_d are signals
    noisy = {c.dst: c.noise for c in arrays.connections if c.noise is not None}
    assert sorted(noisy) == ["controller.theta1", "controller.theta2"]   # the thesis's noise: on the angles
    assert sorted(arrays.external) == sorted(["controller.%s" % r for r in closed_loop.REFERENCE]
                                             + ["plant.tau_d1", "plant.tau_d2"])
    assert np.array_equal(arrays.external["controller.x_ref"], prepared.ref.x)
    # fmus: no signals; the noise FMU between plant and controller
    assert fmus.external == {} and all(c.noise is None for c in fmus.connections)
    assert ("noise.theta1_meas", "controller.theta1") in [(c.src, c.dst) for c in fmus.connections]
    for d in (arrays, fmus):
        d.check()
        assert (d.start, d.stop, d.step, d.n_steps) == (0.0, 0.01, 1e-4, 100)


def test_what_fmus_cannot_carry_is_one_line():
    prepared = run.Prepared("thesis/regulation/ideal/pid", SHORT + ["disturbance.type=sine",
                                                                     "disturbance.frequency=1.0"])
    with pytest.raises(closed_loop.LoopError, match="disturbance.type = 'sine' cannot be expressed with FMUs"):
        prepared.diagram("fmus")
    constant = run.Prepared("thesis/regulation/disturbance/pid", SHORT).diagram("fmus")
    assert constant.component("plant").parameters["tau_d1"] == 0.5
    with pytest.raises(ValueError, match="sources 'wires' is not one of arrays, fmus"):
        prepared.diagram("wires")


def test_names_of_the_loop():
    assert closed_loop.measured(3) == ("theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
    assert closed_loop.torques(2) == ("tau1", "tau2")


def test_the_controller_step_is_its_factor_in_both_forms():
    prepared = run.Prepared("thesis/tracking/noise/cv_smc", SHORT + ["controller.step=2e-3"])
    for sources in closed_loop.SOURCES:
        d = closed_loop.diagram(prepared, sources)
        assert {c.name: c.factor for c in d.components}["controller"] == 20
        assert all(c.factor == 1 for c in d.components if c.name != "controller")
        assert "step" not in d.component("controller").parameters   # not an FMU parameter


DEVICES = ["sensor.counts=4096", "sensor.rate=difference", "sensor.delay=1", "actuator.tau_max=5.0",
           "actuator.tau_a=1e-3"]


@pytest.mark.parametrize("cell, sets, links", [("thesis/tracking/noise/cv_smc", [], 2),
                                               ("thesis/tracking/ideal/cv_smc", ["plant.links=3"], 3)])
def test_the_devices_sit_in_the_same_place_in_both_forms(cell, sets, links):
    prepared = run.Prepared(cell, SHORT + ["controller.step=1e-3", "actuator.step=2e-4"] + sets + DEVICES)
    arrays, fmus = prepared.diagram("arrays"), closed_loop.diagram(prepared, "fmus")
    assert _names(arrays) == ["sensor", "controller", "actuator", "plant"]
    noise = ["noise"] if links == 2 else []
    if links == 3:   # no noise FMU for 3 links: run the 3-link cell without noise
        assert not prepared.noise
    assert _names(fmus) == noise + ["sensor", "controller", "actuator", "plant", "trajectory"]
    factors = {c.name: c.factor for c in arrays.components}
    assert factors == {"sensor": 10, "controller": 10, "actuator": 2, "plant": 1}
    assert factors == {c.name: c.factor for c in fmus.components if c.name in factors}
    wires = {(c.src, c.dst) for c in arrays.connections}
    assert wires == {(c.src, c.dst) for c in fmus.connections if not c.src.startswith(("noise.", "trajectory."))
                     and not c.dst.startswith("noise.")} | ({("plant.%s" % m, "sensor.%s" % m) for m in
                                                             closed_loop.measured(links)} if noise else set())
    for m in closed_loop.measured(links):
        assert ("sensor.%s_meas" % m, "controller.%s" % m) in wires
    for i in range(1, links + 1):
        assert {("controller.tau%d" % i, "actuator.tau_cmd%d" % i), ("actuator.tau%d" % i, "plant.tau%d" % i)} <= wires
        assert ("controller.tau%d" % i, "plant.tau%d" % i) not in wires
    if noise:   # the harness noise rides on the plant -> sensor wires; the noise FMU feeds the sensor
        assert sorted(c.dst for c in arrays.connections if c.noise is not None) == ["sensor.theta1", "sensor.theta2"]
        assert ("noise.theta1_meas", "sensor.theta1") in [(c.src, c.dst) for c in fmus.connections]
    assert fmus.component("sensor").parameters == arrays.component("sensor").parameters
    assert arrays.component("actuator").parameters["tau_max"] == 5.0
    for d in (arrays, fmus):
        d.check()

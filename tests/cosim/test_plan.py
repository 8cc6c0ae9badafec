"""harness.cosim.plan: where the master puts every signal in the record row."""

import numpy as np

from harness.core import run
from harness.cosim.master import Master
from harness.cosim.plan import Column, Source


def _plan(scenario, sets=(), ordering="gauss-seidel"):
    prepared = run.Prepared(scenario, ["simulation.stop=0.01", "simulation.ordering=%s" % ordering] + list(sets))
    with Master(prepared.diagram(), ordering) as m:
        m.load()
        return m.plan()


def test_the_thesis_loop_reads_its_inputs_in_place():
    plan = _plan("thesis/tracking/ideal/cv_smc")
    ctrl, plant = plan.components
    assert (ctrl.name, ctrl.shift, plant.name, plant.shift) == ("controller", 0, "plant", 1)
    # the controller's inputs: the plant's measured outputs, then the reference signals, one contiguous run
    assert ctrl.direct and [i.var for i in ctrl.inputs][:4] == ["theta1", "theta2", "omega1", "omega2"]
    assert [i.source for i in ctrl.inputs] == [Source.WIRE] * 4 + [Source.SIGNAL] * 6
    assert [i.column for i in ctrl.inputs] == list(range(ctrl.inputs[0].column, ctrl.inputs[0].column + 10))
    assert plan.columns[ctrl.inputs[0].column] == "plant.theta1"
    assert plan.kinds[plan.index["controller.x_ref"]] is Column.SIGNAL
    assert plan.columns[plant.inputs[0].column] == "controller.tau1" and plant.direct
    assert all(i.row_offset == 0 for p in plan.components for i in p.inputs)
    assert len(set(plan.columns)) == len(plan.columns) == len(plan.kinds)


def test_noise_has_columns_of_its_own():
    plan = _plan("thesis/regulation/noise/cv_smc")
    ctrl = plan.of("controller")
    # the thesis's noise variant: on the angles only; the rates are read from the plant's columns
    assert [n.column for n in ctrl.noise] == [plan.index["controller.theta1"], plan.index["controller.theta2"]]
    assert "controller.omega1" not in plan.index
    assert all(plan.kinds[n.column] is Column.NOISY for n in ctrl.noise)
    assert [plan.columns[n.source] for n in ctrl.noise] == ["plant.theta1", "plant.theta2"]
    assert all(n.values.shape == (101,) and np.isfinite(n.values).all() for n in ctrl.noise)


def test_jacobi_shifts_every_component():
    plan = _plan("thesis/regulation/ideal/pid", ordering="jacobi")
    assert [p.shift for p in plan.components] == [1, 1]


def test_factors_and_where_a_jacobi_input_of_non_harmonic_factors_reads():
    from harness.cosim.plan import layout
    from harness.cosim.diagram import Component, Connection

    def plan_of(ordering, plant, ctrl):
        parts = [Component("controller", None, factor=ctrl), Component("plant", None, factor=plant)]
        wires = [Connection("plant.theta1", "controller.theta1"), Connection("controller.tau1", "plant.tau1")]
        return layout(parts, wires, {}, ordering, lambda name: [])

    plan = plan_of("jacobi", 2, 3)
    assert [p.factor for p in plan.components] == [3, 2]
    assert [i.align for p in plan.components for i in p.inputs] == [6, 6]
    assert not any(p.direct for p in plan.components)   # an aligned input is gathered
    assert [i.align for p in plan_of("jacobi", 1, 10).components for i in p.inputs] == [1, 1]
    assert [i.align for p in plan_of("gauss-seidel", 2, 3).components for i in p.inputs] == [1, 1]


def test_a_controller_step_holds_its_columns(fmu_dir):
    prepared = run.Prepared("thesis/regulation/noise/cv_smc", ["simulation.stop=0.01", "controller.step=1e-3"])
    with Master(prepared.diagram()) as m:
        m.load()
        plan = m.plan()
        s = m.stepping(plan)
    ctrl, plant = s.wirings
    assert (ctrl.factor, ctrl.lead, plant.factor, plant.lead) == (10, 0, 1, 1) and s.multirate
    held = [plan.columns[j] for j in ctrl.hold]
    assert held == ["controller.%s" % o for o in plan.of("controller").outputs] + \
        ["controller.theta1", "controller.theta2"]
    assert plant.hold == []

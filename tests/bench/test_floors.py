"""harness.bench.floors: the C floor makes the master's calls on the master's layout, and the Python
floors point where the master's plan puts each signal.

Structure only: the machine is shared, so no timing is asserted beyond being positive.
"""

import pytest

from harness.fmus import locations
from harness.bench import floors
from harness.bench.timing import SCENARIO
from harness.cosim import native
from harness.core import run


def test_the_c_floor_makes_the_masters_calls_on_its_layout(fmu_dir):
    if native.library(locations.native_dir()) is None:
        pytest.skip("the native loop is not built here")
    prepared = run.Prepared(SCENARIO, ["simulation.stop=0.3"])
    with prepared.master() as master:
        blocks = floors.native_floor(master, decimation=10, block=1000)
        x = master.instances["plant"].get_reals(["x"])[0]
    assert len(blocks) == 3 and all(b > 0 for b in blocks)
    _, table = run.simulate(prepared)
    assert x == pytest.approx(table["x"][-1], abs=1e-12)   # the floor drove the same loop to the same place


@pytest.mark.parametrize("kind", floors.FLOORS)
def test_the_python_floors_read_and_write_the_plans_columns(fmu_dir, kind):
    prepared = run.Prepared(SCENARIO, ["simulation.stop=0.3"])
    with prepared.master() as master:
        master.load()
        plan = master.plan()
        s = master.stepping(plan, 10)
        wirings = {w.inst.name: w for w in s.wirings}
        ctrl, plant = (floors._calls(s, wirings[name], kind) for name in ("controller", "plant"))
        row = s.rec.ctypes.data

        def column(ptr):
            return ((ptr.value if kind == floors.READY else ptr) - row) // s.rec.itemsize

        col = plan.index
        assert column(ctrl.in_ptr) == col["plant.theta1"] == col["plant.x"] + 2   # the joint state, then the reference
        assert column(ctrl.out_ptr) == col["controller.sigma_re"]
        assert column(plant.in_ptr) == col["controller.tau1"]                      # the torques straight from the row
        assert column(plant.out_ptr) == col["plant.x"] == 0                        # into the same row: it is stepped over
        assert list(ctrl.in_vrs) == [master.instances["controller"].vr(i.var) for i in plan.of("controller").inputs]
        assert list(plant.out_vrs) == [master.instances["plant"].vr(v) for v in plan.of("plant").outputs]
        assert int(getattr(plant.n_in, "value", plant.n_in)) == 2                  # tau_d is constant: set once
    blocks = floors.python_floor_blocks(2000, kind)
    assert len(blocks) == 2 and all(b > 0 for b in blocks)

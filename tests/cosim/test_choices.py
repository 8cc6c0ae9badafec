"""harness.cosim.choices: each set of choices has one home, which the checks, the master and the loops use."""

import pytest

from harness.fmus import build, locations
from harness.cosim import choices, native
from harness.core import schema
from harness.cosim.diagram import ConfigError, Diagram
from harness.cosim.master import Master


def test_the_scenario_checks_take_the_choices_from_their_home():
    sim = schema.SIMULATION
    assert sim["ordering"].options == choices.ORDERINGS and sim["loop"].options == choices.LOOPS
    assert sim["on_singular"].options == choices.ON_SINGULAR
    assert [v for v in (1, 2, 3, 4) if sim["fmi"].test(v)] == list(choices.FMI_VERSIONS)
    assert build.FMI_VERSIONS == ("2.0", "3.0") == tuple(choices.fmi_label(v) for v in choices.FMI_VERSIONS)
    assert choices.STEPPING_LOOPS == ("native", "python")


def test_the_master_and_the_loop_choice_refuse_the_same_way(monkeypatch):
    empty = Diagram("t", [], [], 0.0, 1.0, 0.1)
    with pytest.raises(ConfigError, match="ordering 'zigzag' is not one of gauss-seidel, jacobi"):
        Master(empty, ordering="zigzag")
    with pytest.raises(ConfigError, match="loop 'fast' is not one of auto, native, python"):
        Master(empty, loop="fast")
    monkeypatch.setenv(native.ENV, "fast")
    with pytest.raises(native.NativeError, match="ARMCOSIM_LOOP = 'fast' is not one of auto, native, python"):
        native.choose("auto", locations.native_dir())

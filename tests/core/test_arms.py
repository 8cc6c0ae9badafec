"""The arms' one description (harness/core/arms.py): resolved once, recorded, read back, and what it says
of a run's table equal to what the run writes."""

import tomllib

import numpy as np
import pytest

from harness.core import arms, run, scenario as scn, series, thesis, ur5_study

# every built-in scenario, and the thesis's sliding-mode cells on the 3-link arm
NAMES = ([(n, ()) for n in thesis.names()] + [(n, ()) for n in ur5_study.names()]
         + [(n, ("plant.links=3",)) for n in thesis.names() if n.endswith("_smc")])


@pytest.mark.parametrize("name, sets", NAMES, ids=["%s%s" % (n, "".join(" " + s for s in sets)) for n, sets in NAMES])
def test_the_resolved_scenario_records_its_arm_and_reads_back_without_it(fmu_dir, name, sets):
    raw, base = scn.load(name)
    sc = scn.resolve(scn.apply_sets(raw, list(sets)), base)
    arm = arms.describe(sc)
    assert sc["arm"] == {"name": arm.name} and arms.ARMS[arm.name] is arm
    # a run folder saved before runs recorded their arm: the same arm, from its [plant]
    old = tomllib.loads(scn.dump({k: v for k, v in sc.items() if k != "arm"}))
    assert arms.describe(old) is arm and arms.describe(tomllib.loads(scn.dump(sc))) is arm
    assert arm.joints == (6 if name.startswith("spatial/") else 3 if sets else 2)
    assert sc["plant"]["fmu"] == arm.plant_fmu and sc["controller"]["fmu"] == arm.controller_fmus[sc["controller"]["type"]]


def test_an_arm_that_disagrees_with_plant_or_is_not_one_is_refused_in_one_line():
    raw, base = scn.load("thesis/regulation/ideal/cv_smc")
    for value, message in (("ur5", r'^\[arm\] name = "ur5", but \[plant\] gives the planar2 arm'),
                           ("planar9", r'^\[arm\] name = "planar9" is not one of planar2, planar3, ur5, ur3, ur10, panda$'),
                           (3, r"^\[arm\] name = 3 is not one of")):
        with pytest.raises(scn.ScenarioError, match=message):
            scn.resolve(dict(raw, arm={"name": value}), base)
    with pytest.raises(scn.ScenarioError, match=r"^\[arm\] has one key, name"):
        scn.resolve(dict(raw, arm={"name": "planar2", "joints": 2}), base)


def test_every_arm_refuses_the_controllers_it_has_not_with_the_reason():
    for arm in arms.ARMS.values():
        for kind in arms.CONTROLLER_TYPES:
            reason = arm.refusal(kind)
            assert (reason is None) == (kind in arm.controller_fmus), (arm.name, kind)
            if reason is not None:
                assert reason.startswith("[controller] type = \"%s\" has no" % kind) and "\n" not in reason


CASES = [("thesis/tracking/ideal/cv_smc", ["simulation.stop=0.01"]),
         ("thesis/tracking/ideal/rv_smc", ["simulation.stop=0.01", "plant.links=3"]),
         ("thesis/tracking/ideal/sfc", ["simulation.stop=0.01", "hardware.preset=lab"]),
         ("spatial/tracking/ideal/cv_smc", ["simulation.stop=0.01"])]


@pytest.fixture(scope="module", params=CASES, ids=[" ".join([n] + s) for n, s in CASES])
def ran(request, fmu_dir, tmp_path_factory):
    name, sets = request.param
    prepared = run.prepare(name, sets)
    return prepared, run.execute(prepared, tmp_path_factory.mktemp("arm"))


def test_the_arms_columns_are_the_runs_table(ran):
    prepared, result = ran
    arm, names = prepared.arm, list(result.series)
    base = arm.base_columns()
    assert names[:len(base)] == list(base)
    fixed = [c for c in names if c in set(arm.columns(tuple(prepared.device_fmus)))]
    assert fixed == list(arm.columns(tuple(prepared.device_fmus)))   # all there, in the arm's order
    assert result.arm is arm and result.report["arm"] == arm.name
    assert set(result.kpis) == set(arm.kpi_names("actuator" in prepared.device_fmus))


def test_the_envelope_has_self_motion_only_for_a_redundant_arm(ran):
    prepared, result = ran
    env = series.envelope(result.series, prepared.arm)
    assert ("theta3_min" in env) == (prepared.arm.self_motion == "theta3")   # the UR5 has a theta3 too
    if "theta3_min" in env:
        assert env["theta3_min"].min() == np.min(result.series["theta3"])


def test_a_saved_runs_envelope_is_its_arms(ran):
    prepared, result = ran
    saved = series.load_run(result.out, "r", {})
    assert ("theta3_min" in saved.envelope) == (prepared.arm.self_motion is not None)

"""Scenarios: built-in matrix, --set parsing, resolution and the exact TOML round trip."""

import math
import tomllib

import pytest

from harness.core import arms, scenario as scn, thesis


def test_the_thesis_matrix_has_40_resolvable_cells(fmu_dir):
    names = scn.builtin_names()
    assert len(names) == 40 == len(set(names))
    for name in names:
        raw, base = scn.load(name)
        resolved = scn.resolve(raw, base)
        assert resolved["controller"]["type"] == name.split("/")[-1]


def test_matrix_values_follow_the_thesis():
    reg = thesis.scenario("regulation", "ideal", "cv_smc")
    assert (reg["controller"]["lam"], reg["controller"]["k"]) == (0.05, 750.0)
    assert reg["plant"]["theta1_0"] == 8 * math.pi / 9 and reg["plant"]["theta2_0"] == math.pi / 12
    assert reg["reference"]["x"] == pytest.approx(0.1 * math.cos(math.pi / 6), abs=1e-15)
    assert reg["reference"]["y"] == pytest.approx(0.25, abs=1e-15)
    trk = thesis.scenario("tracking", "ideal", "sfc")
    assert trk["simulation"]["stop"] == 7.5 and trk["controller"]["Ki1"] == -5000.0
    assert thesis.scenario("tracking", "disturbance", "pid")["disturbance"] == {
        "type": "constant", "tau1": 0.5, "tau2": -0.5}
    unc = thesis.scenario("regulation", "uncertainty", "rv_smc")
    assert unc["plant"]["m1"] == 2.25 and unc["plant"]["m2"] == 1.0 and "m1" not in unc["controller"]
    assert thesis.scenario("regulation", "noise", "pid")["noise"]["theta2_deg"] == 0.0286
    ini = thesis.scenario("tracking", "initial", "cv_smc")["plant"]
    assert (ini["theta1_0"], ini["theta2_0"]) == (3 * math.pi / 4, math.pi / 6)


@pytest.mark.parametrize("text, expected", [
    ("plant.m1=2.25", ("plant", "m1", 2.25)),
    ("controller.law=equivalent", ("controller", "law", "equivalent")),
    ("controller.law='equivalent'", ("controller", "law", "equivalent")),
    ("simulation.decimation=10", ("simulation", "decimation", 10)),
    ("noise.seed = 3", ("noise", "seed", 3)),
    ("reference.path=/tmp/a b.csv", ("reference", "path", "/tmp/a b.csv")),
])
def test_parse_set(text, expected):
    assert scn.parse_set(text) == expected


def test_changing_a_signal_type_drops_its_old_keys():
    raw = thesis.scenario("regulation", "disturbance", "pid")
    out = scn.apply_sets(raw, ["disturbance.type=sine", "disturbance.tau1=1.0", "disturbance.frequency=2"])
    assert out["disturbance"] == {"type": "sine", "tau1": 1.0, "frequency": 2}
    assert raw["disturbance"]["type"] == "constant"  # the input is not modified


def test_dump_round_trips_exactly(fmu_dir):
    resolved = scn.resolve(thesis.scenario("regulation", "initial", "cv_smc"))
    again = tomllib.loads(scn.dump(resolved))
    assert again == resolved


@pytest.mark.parametrize("sets, message", [
    (["simulation.stop=1.00005"], "not a whole number of steps"),
    (["simulation.decimation=0"], "positive integer"),
    (["simulation.ordering=parallel"], "gauss-seidel or jacobi"),
    (["simulation.start=nan"], "finite number"),
])
def test_resolve_rejects(fmu_dir, sets, message):
    with pytest.raises(scn.ScenarioError, match=message):
        scn.resolve(scn.apply_sets(thesis.scenario("regulation", "ideal", "pid"), sets))


def test_unknown_section():
    with pytest.raises(scn.ScenarioError, match="unknown section"):
        scn.resolve({"plnt": {}})
    with pytest.raises(scn.ScenarioError, match="unknown section"):
        scn.apply_sets({}, ["plnt.m1=1"])


def test_devices_are_optional_and_resolve_with_their_fmu_and_step(fmu_dir):
    raw = thesis.scenario("regulation", "ideal", "cv_smc")
    plain = scn.resolve(raw)
    assert "sensor" not in plain and "actuator" not in plain
    assert "[sensor]" not in scn.dump(plain) and "[actuator]" not in scn.dump(plain)
    with_devices = scn.resolve(scn.apply_sets(raw, ["controller.step=1e-3", "sensor.counts=4096",
                                                    "actuator.tau_max=5.0"]))
    assert with_devices["sensor"] == {"fmu": "Encoder.fmu", "step": 1e-3, "counts": 4096}
    assert with_devices["actuator"] == {"fmu": "Actuator.fmu", "step": 1e-4, "tau_max": 5.0}
    three = scn.resolve(scn.apply_sets(raw, ["plant.links=3", "sensor.step=2e-4", "actuator.fmu=Actuator3.fmu"]))
    assert three["sensor"] == {"fmu": "Encoder3.fmu", "step": 2e-4}
    assert scn.factor(three, "sensor") == 2 and scn.factor(three, "actuator") == 1
    with pytest.raises(scn.ScenarioError, match=r"^\[sensor\] must be a table$"):
        scn.resolve(dict(raw, sensor=3))


def _preset(name, *sets, controller="cv_smc"):
    sc = scn.apply_sets(thesis.scenario("regulation", "ideal", controller), ["hardware.preset=" + name] + list(sets))
    return scn.resolve(sc)


@pytest.mark.parametrize("name, counts", [("lab", 4096), ("industrial", 2 ** 17)])
def test_a_hardware_preset_expands_to_devices_and_a_1khz_loop(fmu_dir, name, counts):
    sc = _preset(name)
    assert sc["hardware"] == {"preset": name}
    assert sc["sensor"] == {"fmu": "Encoder.fmu", "step": 1e-3, "counts": counts, "rate": "difference",
                            "cutoff": 200.0, "delay": 1}
    assert sc["actuator"] == {"fmu": "Actuator.fmu", "step": 1e-4, "tau_max": 5.0, "tau_a": 1e-3}
    assert sc["controller"]["step"] == 1e-3 and sc["controller"]["delay"] == 1
    again = scn.resolve(tomllib.loads(scn.dump(sc)))
    assert again == sc


def test_the_exact_preset_is_the_scenario_without_hardware(fmu_dir):
    for controller in ("cv_smc", "pid"):
        sc = _preset("exact", controller=controller)
        plain = scn.resolve(thesis.scenario("regulation", "ideal", controller))
        assert sc["hardware"] == {"preset": "exact"}
        assert {k: v for k, v in sc.items() if k != "hardware"} == plain


def test_a_preset_key_is_overridden_by_the_scenario(fmu_dir):
    sc = _preset("lab", "sensor.counts=1024", "actuator.tau_max=2.0", "controller.step=2e-3", "sensor.step=1e-3")
    assert sc["sensor"]["counts"] == 1024 and sc["actuator"]["tau_max"] == 2.0
    assert sc["controller"]["step"] == 2e-3
    assert sc["controller"]["delay"] == 0  # one 1 ms encoder sample is half a 2 ms controller sample: rounded
    assert _preset("lab", "controller.delay=3")["controller"]["delay"] == 3


def test_the_pid_and_sfc_get_no_delay(fmu_dir):
    for controller in ("pid", "sfc"):
        assert "delay" not in _preset("lab", controller=controller)["controller"]


@pytest.mark.parametrize("sets, message", [
    (["hardware.preset=nope"], '[hardware] preset = "nope" is not one of lab, industrial, exact'),
    (["hardware.counts=3"], "[hardware] unknown key(s) counts (keys: preset)"),
])
def test_a_bad_hardware_table_is_refused_in_one_line(fmu_dir, sets, message):
    with pytest.raises(scn.ScenarioError) as exc:
        scn.resolve(scn.apply_sets(thesis.scenario("regulation", "ideal", "pid"), sets))
    assert str(exc.value) == message


# --- the UR5 ([plant] model = "ur5") ---------------------------------------------------------------

def _ur5(*sets, controller="cv_smc"):
    from harness.core import ur5_study
    return scn.apply_sets(ur5_study.scenario("regulation", "ideal", controller), list(sets))


@pytest.mark.parametrize("sets, controller, message", [
    (["plant.links=3"], "cv_smc", r"^\[plant\] links = 3: `links` is the planar arm's; the UR5 .* has 6 joints$"),
    (["plant.theta7_0=0.1"], "cv_smc", r"^\[plant\] theta7_0: the UR5 has no joint 7 \(joints: 1 to 6\)$"),
    (["disturbance.type=constant", "disturbance.tau7=1.0"], "rv_smc", r"^\[disturbance\] tau7: the UR5 has no joint 7"),
    (["plant.m1=2.0"], "cv_smc", r"^\[plant\] m1: a planar arm's parameter; the UR5's masses"),
    (["plant.l2=0.3"], "cv_smc", r"^\[plant\] l2: a planar arm's parameter"),
    (["plant.model=spatial"], "cv_smc", r'^\[plant\] model = "spatial" is not planar or ur5$'),
    ([], "sfc", r"^\[controller\] type = \"sfc\" has no UR5 FMU: it feedback-linearises .* up to eight branches.*"
                r"\(UR5 controllers: cv_smc, rv_smc\)$"),
    ([], "pid", r"^\[controller\] type = \"pid\" has no UR5 FMU: it controls joint angles .* eight branches"),
    (["sensor.step=1.5e-3"], "cv_smc", r"^\[sensor\] step = 0.0015 is not a whole multiple"),
])
def test_a_ur5_scenario_is_refused_in_one_line_naming_the_key(sets, controller, message):
    from harness.core import ur5_study
    sc = scn.apply_sets(ur5_study.scenario("regulation", "ideal", "cv_smc"), sets)
    sc["controller"]["type"] = controller
    with pytest.raises(scn.ScenarioError, match=message) as info:
        scn.resolve(sc)
    assert "\n" not in str(info.value)


def test_a_ur5_scenario_resolves_to_its_fmus_and_a_planar_one_as_before(fmu_dir):
    for controller, fmu in (("cv_smc", "QuatSmc.fmu"), ("rv_smc", "RvSmc6.fmu")):
        resolved = scn.resolve(_ur5(controller=controller))
        assert list(resolved["plant"])[:2] == ["fmu", "model"] and resolved["plant"]["fmu"] == "Ur5.fmu"
        assert resolved["controller"]["fmu"] == fmu and arms.describe(resolved).joints == 6
    planar = scn.resolve(thesis.scenario("regulation", "ideal", "cv_smc"))
    assert list(planar["plant"])[:2] == ["fmu", "links"] and "model" not in planar["plant"]
    explicit = scn.resolve(scn.apply_sets(thesis.scenario("regulation", "ideal", "cv_smc"), ["plant.model=planar"]))
    assert explicit["plant"]["model"] == "planar" and arms.describe(explicit).joints == 2

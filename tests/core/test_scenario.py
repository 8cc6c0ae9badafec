"""Scenarios: built-in matrix, --set parsing, resolution and the exact TOML round trip."""

import math
import tomllib

import pytest

from harness.core import scenario as scn, thesis


def test_the_thesis_matrix_has_40_resolvable_cells(fmu_dir):
    names = scn.builtin_names()
    assert len(names) == 40 == len(set(names))
    for name in names:
        raw, base = scn.load(name)
        resolved = scn.resolve(raw, base)
        assert resolved["controller"]["type"] == name.split("/")[-1]


def test_matrix_values_follow_the_notes():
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

"""Malformed values are refused before anything runs: one line naming key and value, exit 2.

Table-driven: the keys are those of resolved scenarios (every thesis cell,
so all four controllers' parameters, plus a scenario of every other
reference, disturbance and noise kind), each with the malformed values of
its type. The type of a [plant] / [controller] key is read here from the
FMU's model description with FMPy and its allowed values from the FMU
class; the harness's own keys have the expectations in HARNESS_KINDS. Each
case goes through `harness run` (--set, and a scenario file), and one
malformed value per key through `export-ssp` and `campaign` (--set, a
campaign file's set and a sweep); the commands' work (run.execute,
ssp.export, campaign_run.run_campaign) is replaced by a failure, so a
value that slipped through fails its case instead of simulating.
"""

import functools
import importlib
import math
import re
import subprocess
import sys

import pytest
import tomli_w

from harness.fmus import build
from harness.cosim import model_info
from harness.core import run, scenario as scn, schema, thesis
from harness.studies import campaign, campaign_run
from harness import cli
from harness.interop import ssp
from support.toml_text import toml_text as _toml

NAN, INF = math.nan, math.inf
ROOT = build.ROOT
SHIPPED_TABLE = ROOT / "controller_fmus" / "reference_table.csv"

# Scenarios beyond the thesis cells, so every signal kind is covered: (thesis cell, --set).
EXTRA_HOSTS = {
    "circle": ("thesis/regulation/ideal/pid", ["reference.type=circle", "reference.center_x=0.2",
                                                "reference.center_y=0.0", "reference.radius=0.05",
                                                "reference.period=2.0", "reference.phase=0.0"]),
    "csv": ("thesis/tracking/ideal/pid", ["reference.type=csv", "reference.path=%s" % SHIPPED_TABLE]),
    "step": ("thesis/regulation/ideal/pid", ["disturbance.type=step", "disturbance.tau1=0.5",
                                             "disturbance.tau2=-0.5", "disturbance.time=0.5"]),
    "sine": ("thesis/regulation/ideal/pid", ["disturbance.type=sine", "disturbance.tau1=0.5",
                                             "disturbance.tau2=0.5", "disturbance.frequency=2.0",
                                             "disturbance.phase=0.1"]),
    "white": ("thesis/regulation/ideal/pid", ["disturbance.type=white", "disturbance.std1=0.1",
                                              "disturbance.std2=0.1", "disturbance.seed=3"]),
    "noise in SI": ("thesis/regulation/ideal/pid", ["noise.theta1=0.0005", "noise.theta2=0.0005",
                                                    "noise.omega1=0.01", "noise.omega2_deg=0.5"]),
    "noise, rates": ("thesis/regulation/ideal/pid", ["noise.omega1_deg=0.5", "noise.omega2=0.01"]),
    # the 3-link arm: its plant and both its controllers, joint 3's disturbance and noise keys
    "3-link cv_smc": ("thesis/regulation/ideal/cv_smc", ["plant.links=3", "disturbance.type=white",
                                                         "disturbance.std3=0.1", "noise.theta3=0.0005",
                                                         "noise.omega3_deg=0.5"]),
    "3-link rv_smc": ("thesis/regulation/ideal/rv_smc", ["plant.links=3", "disturbance.type=constant",
                                                         "disturbance.tau3=0.25", "noise.theta3_deg=0.03",
                                                         "noise.omega3=0.01"]),
    # the devices: every parameter of the encoder and the actuator FMUs, and their own keys
    "devices": ("thesis/regulation/ideal/cv_smc", ["sensor.step=1e-3", "sensor.counts=4096",
                                                   "sensor.rate=difference", "sensor.cutoff=200.0",
                                                   "sensor.delay=1", "actuator.tau_max=5.0", "actuator.bits=8",
                                                   "actuator.slew=100.0", "actuator.tau_a=1e-3",
                                                   "actuator.delay=1"]),
}

# What the harness's own keys must be (an independent statement of harness.core.values' tables).
HARNESS_KINDS = {
    (None, "name"): ("text",),
    ("arm", "name"): ("choice", ("planar2", "planar3", "ur5")),
    ("simulation", "start"): ("number",), ("simulation", "stop"): ("number",),
    ("simulation", "step"): ("positive",), ("simulation", "decimation"): ("count",),
    ("simulation", "ordering"): ("choice", ("gauss-seidel", "jacobi")),
    ("simulation", "on_singular"): ("choice", ("fail", "warn")),
    ("simulation", "loop"): ("choice", ("auto", "native", "python")),
    ("simulation", "fmi"): ("fmi",),
    ("plant", "fmu"): ("path",), ("controller", "fmu"): ("path",),
    ("controller", "type"): ("choice", ("cv_smc", "rv_smc", "sfc", "pid")),
    ("reference", "type"): ("choice", ("point", "thesis_tracking", "circle", "csv")),
    ("reference", "x"): ("number",), ("reference", "y"): ("number",),
    ("reference", "center_x"): ("number",), ("reference", "center_y"): ("number",),
    ("reference", "radius"): ("non-negative",), ("reference", "period"): ("positive",),
    ("reference", "phase"): ("number",), ("reference", "path"): ("path",),
    ("disturbance", "type"): ("choice", ("none", "constant", "step", "sine", "white")),
    ("disturbance", "tau1"): ("number",), ("disturbance", "tau2"): ("number",),
    ("disturbance", "time"): ("number",), ("disturbance", "frequency"): ("number",),
    ("disturbance", "phase"): ("number",), ("disturbance", "std1"): ("non-negative",),
    ("disturbance", "std2"): ("non-negative",), ("disturbance", "seed"): ("seed",),
    ("disturbance", "tau3"): ("number",), ("disturbance", "std3"): ("non-negative",),
    ("noise", "seed"): ("seed",),
    **{("noise", c + unit): ("non-negative",) for c in ("theta1", "theta2", "omega1", "omega2", "theta3", "omega3")
       for unit in ("", "_deg")},
    ("plant", "links"): ("links",),
    ("sensor", "fmu"): ("path",), ("sensor", "step"): ("positive",),
    ("actuator", "fmu"): ("path",), ("actuator", "step"): ("positive",),
}

NOT_A_NUMBER = ["abc", True, [1.0], "", {"a": 1}, NAN, INF, -INF]
MALFORMED = {
    "number": NOT_A_NUMBER,
    "positive": NOT_A_NUMBER + [0, -1e-4],
    "non-negative": NOT_A_NUMBER + [-0.1],
    "count": [0, -1, 1.5, 1.0, "x", True, "", [1]],
    "seed": [1.5, 1.0, -1, NAN, "x", True, "", [1]],
    "path": [3, True, "", ["a.fmu"]],
    "text": [3, True, ["x"]],
    "links": [1, 4, 2.0, 3.0, "3", True, "", [3]],
    "fmi": [1, 4, 2.0, 3.0, "3", True, "", [3]],
}


def _malformed(kind):
    """The malformed values of a kind: ("number",), ("choice", options), ("Real", min, max), ..."""
    name = kind[0]
    if name == "choice":
        return [3, "nonsense", "", True, [kind[1][0]]]
    if name == "Real":
        lo, hi = kind[1], kind[2]
        return (NOT_A_NUMBER + ([math.nextafter(lo, -INF)] if lo is not None else [])
                + ([math.nextafter(hi, INF)] if hi is not None else []))
    if name == "Integer":
        lo = kind[1] if kind[1] is not None else -2 ** 31
        return [1.5, "x", True, "", [1], lo - 1, 2 ** 31]
    if name == "Boolean":
        return [1, "true", "", [True]]
    if name == "String":
        return [3, True, ["x"]]
    return MALFORMED[name]


@functools.lru_cache(maxsize=None)
def _fmu_kinds(fmu):
    """{parameter: kind} of a built FMU, from FMPy's reading of its model description and its class."""
    from fmpy import read_model_description

    spec = next(s for s in build.SPECS if s.identifier + ".fmu" == fmu)
    cls = getattr(importlib.import_module(spec.module), spec.identifier)
    options = {name: tuple(choices) for name, _, choices, _ in getattr(cls, "OPTIONS", ())}
    out = {}
    for v in read_model_description(str(build.fmu_dir() / fmu)).modelVariables:
        if v.causality != "parameter":
            continue
        bounds = [None if b is None else float(b) for b in (v.min, v.max)]
        if v.name in options:
            out[v.name] = ("choice", options[v.name])
        elif v.type in ("Real", "Integer"):
            out[v.name] = (v.type, *bounds)
        else:
            out[v.name] = (v.type,)
    return out


def _hosts():
    """{label: (thesis cell, sets)}: every thesis cell and EXTRA_HOSTS."""
    out = {name: (name, []) for name in thesis.names()}
    out.update(EXTRA_HOSTS)
    return out


def _key_id(sc, section, key):
    """A key as the table counts it: the FMU's parameter, or the signal type's key."""
    if section in ("plant", "controller") + schema.DEVICES:
        return (section, sc[section]["fmu"], key)
    if section in ("reference", "disturbance"):
        return (section, sc[section]["type"], key)
    return (section, None, key)


def _cases():
    """[(host label, key id, section, key, kind, value)]: every key of every host, each malformed value."""
    build.build_all(out=lambda *_: None)  # parametrization needs the FMUs' declarations at collection
    seen = {}
    for label, (name, sets) in _hosts().items():
        sc = run.Prepared(name, sets).scenario
        entries = [(None, k) for k in scn.TOP_KEYS if k in sc]
        entries += [(section, k) for section in scn.SECTIONS for k in sc.get(section, {})]
        for section, key in entries:
            key_id = _key_id(sc, section, key) if section else (None, None, key)
            if key_id in seen:
                continue
            if section in ("plant", "controller") + schema.DEVICES and key not in ("fmu", "type", "links", "step"):
                kind = _fmu_kinds(sc[section]["fmu"])[key]
            else:
                kind = HARNESS_KINDS[(section, key)]
            seen[key_id] = (label, section, key, kind)
    return [(label, key_id, section, key, kind, value) for key_id, (label, section, key, kind) in seen.items()
            for value in _malformed(kind)]


CASES = _cases()
N_CASES = len(CASES)  # the closing note quotes it; test_the_table_covers_every_key prints it
FIRST = {}  # one malformed value per key, for the paths that repeat the same check
for _case in CASES:
    FIRST.setdefault(_case[1], _case)


def _case_id(case):
    label, _, section, key, _, value = case
    return "%s:%s.%s=%s" % (label, section or "", key, _toml(value))


def _set(section, key, value):
    """The --set text of a value: a bare word as such, an empty value as nothing after '='."""
    if value == "" and isinstance(value, str):
        text = ""
    elif isinstance(value, str) and re.fullmatch(r"[A-Za-z]+", value):
        text = value
    else:
        text = _toml(value)
    return "%s.%s=%s" % (section, key, text)


def _named(section, key, value):
    return ("[%s] " % section if section else "") + "%s = %s" % (key, _toml(value))


def _refused(capsys, argv, section, key, value):
    """Run the CLI in-process; assert exit 2 and one stderr line naming key and value."""
    code = cli.main([str(a) for a in argv])
    captured = capsys.readouterr()
    err = captured.err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert _named(section, key, value) in err, err
    assert "Traceback" not in err and captured.out == ""


@pytest.fixture
def nothing_runs(monkeypatch):
    """A command that gets past the checks fails its case instead of doing its work."""
    def ran(*args, **kwargs):
        raise AssertionError("a malformed value got through: the command started its work")

    monkeypatch.setattr(run, "execute", ran)
    monkeypatch.setattr(ssp, "export", ran)
    monkeypatch.setattr(campaign_run, "run_campaign", ran)


def test_the_table_covers_every_key():
    keys = {case[1] for case in CASES}
    print("\n%d malformed-value cases over %d keys" % (N_CASES, len(keys)))
    assert N_CASES >= 700 and len(keys) >= 95, (N_CASES, len(keys))
    # every parameter of every controller and of the plant, as its FMU declares them
    for fmu in ("Manipulator.fmu", "CvSmc.fmu", "RvSmc.fmu", "Sfc.fmu", "Pid.fmu",
                "Manipulator3.fmu", "CvSmc3.fmu", "RvSmc3.fmu", "Encoder.fmu", "Actuator.fmu"):
        structural = ({"fmu", "links"} if fmu.startswith("Manipulator") else
                      {"fmu", "step"} if fmu in ("Encoder.fmu", "Actuator.fmu") else {"fmu", "type"})
        assert {k for _, f, k in keys if f == fmu} == set(_fmu_kinds(fmu)) | structural, fmu
    # every signal kind's keys, as a host scenario of each has them
    assert {(s, f) for s, f, _ in keys if s in ("reference", "disturbance")} == {
        ("reference", t) for t in ("point", "thesis_tracking", "circle", "csv")} | {
        ("disturbance", t) for t in ("none", "constant", "step", "sine", "white")}
    channels = ("theta1", "theta2", "omega1", "omega2", "theta3", "omega3")
    assert {k for s, _, k in keys if s == "noise"} == {"seed"} | {c + u for c in channels for u in ("", "_deg")}


# a top-level key (name, description) has no --set and is no campaign override: the
# scenario-file test covers it
SECTIONED = [c for c in CASES if c[2] is not None]


@pytest.mark.parametrize("case", SECTIONED, ids=_case_id)
def test_run_set_refuses(case, capsys, tmp_path, nothing_runs):
    label, _, section, key, _, value = case
    name, sets = _hosts()[label]
    argv = ["run", name, "--out", tmp_path / "r"]
    for s in sets + [_set(section, key, value)]:
        argv += ["--set", s]
    _refused(capsys, argv, section, key, value)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("case", CASES, ids=_case_id)
def test_run_scenario_file_refuses(case, capsys, tmp_path, nothing_runs):
    label, _, section, key, _, value = case
    name, sets = _hosts()[label]
    raw = scn.apply_sets(scn.load(name)[0], sets)
    (raw if section is None else raw.setdefault(section, {}))[key] = value
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(raw))
    _refused(capsys, ["run", path, "--out", tmp_path / "r"], section, key, value)


@pytest.mark.parametrize("case", [c for c in FIRST.values() if c[2] is not None], ids=_case_id)
def test_export_ssp_refuses(case, capsys, tmp_path, nothing_runs):
    label, _, section, key, _, value = case
    name, sets = _hosts()[label]
    argv = ["export-ssp", name, tmp_path / "x.ssp"]
    for s in sets + [_set(section, key, value)]:
        argv += ["--set", s]
    _refused(capsys, argv, section, key, value)
    assert not (tmp_path / "x.ssp").exists()


def _campaign_file(tmp_path, label, extra):
    """A campaign of one host scenario; extra: more `set` strings and other campaign tables."""
    name, sets = _hosts()[label]
    _, problem, variant, controller = name.split("/")
    spec = {"name": "c", "problems": [problem], "variants": [variant], "controllers": [controller]}
    spec.update(extra, set=sets + extra.get("set", []))
    path = tmp_path / "campaign.toml"
    path.write_text(tomli_w.dumps(spec))
    return path


@pytest.mark.parametrize("where", ["--set", "set", "sweep"])
@pytest.mark.parametrize("case", [c for c in FIRST.values() if c[2] is not None], ids=_case_id)
def test_campaign_refuses(case, where, capsys, tmp_path, nothing_runs):
    label, _, section, key, _, value = case
    assignment = _set(section, key, value)
    extra = {"set": [assignment]} if where == "set" else {}
    if where == "sweep":
        extra = {"sweep": [{"key": "%s.%s" % (section, key), "name": "swept", "values": [value]}]}
    argv = ["campaign", _campaign_file(tmp_path, label, extra), "--out", tmp_path / "out"]
    if where == "--set":
        argv += ["--set", assignment]
    _refused(capsys, argv, section, key, value)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("draw, section, key, value", [
    ({"key": "plant.m1", "dist": "normal", "mean": -1.0, "std": 0.0}, "plant", "m1", -1.0),
    ({"key": "controller.tau_max", "dist": "uniform", "low": -2.0, "high": -2.0}, "controller", "tau_max", -2.0),
    ({"key": "noise.seed", "dist": "normal", "mean": 0.5, "std": 0.0}, "noise", "seed", 0.5),
    ({"key": "simulation.step", "dist": "normal", "mean": 0.0, "std": 0.0}, "simulation", "step", 0.0),
])
def test_campaign_refuses_malformed_draws(draw, section, key, value, capsys, tmp_path, nothing_runs):
    path = _campaign_file(tmp_path, "thesis/regulation/ideal/cv_smc",
                          {"monte_carlo": {"samples": 2, "seed": 1, "draw": [draw]}})
    _refused(capsys, ["campaign", path, "--out", tmp_path / "out"], section, key, value)


@pytest.mark.parametrize("name", thesis.names())
def test_every_thesis_cell_is_well_formed(name):
    prepared = run.Prepared(name)
    declared = {s: model_info.parameters(getattr(prepared, f)) for s, f in (("plant", "plant_fmu"),
                                                                       ("controller", "ctrl_fmu"))}
    assert schema.scenario_problem(prepared.scenario, declared) is None


@pytest.mark.parametrize("label", list(EXTRA_HOSTS))
def test_every_other_signal_kind_is_well_formed(label):
    name, sets = EXTRA_HOSTS[label]
    assert run.Prepared(name, sets).scenario


def test_well_formed_edge_values_are_taken():
    sc = run.Prepared("thesis/regulation/ideal/cv_smc",
                      ["plant.m1=2", "plant.b1=0.0", "controller.eps=0", "noise.seed=0",
                       "controller.law=equivalent", "simulation.decimation=1"]).scenario
    assert sc["plant"]["m1"] == 2 and sc["plant"]["b1"] == 0.0 and sc["controller"]["law"] == "equivalent"
    assert campaign.load("thesis").tasks  # the built-in campaigns still expand
    assert campaign.load("robustness").tasks and campaign.load("smoke").tasks


def test_export_ssp_refuses_a_seed_its_fmu_cannot_take(capsys, tmp_path, nothing_runs):
    # a valid seed for the harness's generator, not for the SensorNoise FMU's 32-bit Integer
    _refused(capsys, ["export-ssp", "thesis/tracking/noise/cv_smc", tmp_path / "x.ssp",
                      "--set", "noise.seed=3000000000"], "noise", "seed", 3000000000)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], capture_output=True, text=True)


@pytest.mark.parametrize("args, named", [
    (["run", "thesis/regulation/ideal/pid", "--out", "{out}", "--set", "plant.m1=abc"], '[plant] m1 = "abc"'),
    (["run", "thesis/tracking/noise/cv_smc", "--out", "{out}", "--set", "controller.law=nonsense"],
     '[controller] law = "nonsense" is not simplified or equivalent'),
    (["run", "thesis/tracking/noise/cv_smc", "--out", "{out}", "--set", "noise.seed=1.5"], "[noise] seed = 1.5"),
    (["run", "thesis/regulation/ideal/rv_smc", "--out", "{out}", "--set", "controller.k=inf"],
     "[controller] k = inf"),
    (["export-ssp", "thesis/regulation/ideal/sfc", "{out}", "--set", "controller.K11=true"],
     "[controller] K11 = true"),
    (["campaign", "smoke", "--out", "{out}", "--set", "noise.theta1=-0.1"], "[noise] theta1 = -0.1"),
])
def test_subprocess_exit_2_one_line(args, named, tmp_path, fmu_dir):
    out = tmp_path / "out"
    proc = _cli(*[str(out) if a == "{out}" else a for a in args])
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and named in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_an_int_for_a_real_still_runs(tmp_path, fmu_dir):
    proc = _cli("run", "thesis/regulation/ideal/pid", "--out", tmp_path / "r", "--set", "plant.m1=2",
                "--set", "simulation.stop=0.01")
    assert proc.returncode == 0, proc.stderr


def test_what_the_device_fmus_cannot_declare_is_refused_before_the_run():
    sc = {"simulation": {"step": 1e-4}, "controller": {"step": 1e-3}}
    assert schema.devices_problem(dict(sc, sensor={"cutoff": 500.0, "rate": "difference"})) is None
    assert "1 / (2 step) = 500.0 Hz" in schema.devices_problem(dict(sc, sensor={"cutoff": 501.0,
                                                                               "rate": "difference"}))
    assert schema.devices_problem(dict(sc, sensor={"cutoff": 5.0})).startswith("[sensor] cutoff = 5.0 must be 0")
    assert schema.devices_problem(dict(sc, actuator={"bits": 2, "tau_max": 1.0})) is None
    assert schema.devices_problem(dict(sc, actuator={"bits": 1, "tau_max": 1.0})).startswith("[actuator] bits = 1")
    assert "needs tau_max > 0" in schema.devices_problem(dict(sc, actuator={"bits": 8}))

"""harness.interop.ssp: a scenario as an SSP 1.0 archive, valid against the SSP schemas, faithful to its diagram."""

import subprocess
import sys
import zipfile

import pytest
from lxml import etree

from harness.fmus import build
from harness import cli
from harness.interop import ssp, system as hs
from harness.cosim.diagram import Component, Connection, Diagram

SHORT = ["simulation.step=1e-3", "simulation.stop=0.2"]
NS = ssp.NS


@pytest.fixture(scope="module")
def noise_system(fmu_dir):
    """Trajectory (String parameter), SensorNoise (Integer seed), CV-SMC (String law), plant."""
    return hs.from_scenario("thesis/tracking/noise/cv_smc", SHORT)


@pytest.fixture(scope="module")
def disturbance_system(fmu_dir):
    """A constant disturbance: start values of the plant's unconnected tau_d inputs."""
    return hs.from_scenario("thesis/regulation/disturbance/pid", SHORT)


def _ssd(path):
    with zipfile.ZipFile(path) as z:
        return etree.fromstring(z.read(ssp.SSD_NAME))


def _ssv(path, member):
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read(member))
    out = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(p)
        out[p.get("name")] = (etree.QName(typed).localname, typed.get("value"))
    return root, out


def test_archive_holds_ssd_ssv_and_fmus_and_validates(noise_system, tmp_path):
    path = ssp.export(noise_system, tmp_path / "noise.ssp")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    comps = noise_system.components
    assert names == ({ssp.SSD_NAME} | {"resources/%s.ssv" % c.name for c in comps}
                     | {"resources/%s" % c.path.name for c in comps})
    assert ssp.validate(path) == []
    from fmpy.ssp.ssd import read_ssd  # FMPy's reader validates the .ssd and every bound .ssv too

    read = read_ssd(str(path), validate=True)
    assert sorted(e.name for e in read.system.elements) == sorted(c.name for c in comps)


def test_ssd_matches_the_system(noise_system, tmp_path):
    path = ssp.export(noise_system, tmp_path / "noise.ssp")
    root = _ssd(path)
    elements = {e.get("name"): e for e in root.findall("ssd:System/ssd:Elements/ssd:Component", NS)}
    assert set(elements) == {"noise", "controller", "plant", "trajectory"}
    for c in noise_system.components:
        e = elements[c.name]
        assert e.get("source") == "resources/" + c.path.name
        assert e.get("type") == "application/x-fmu-sharedlibrary"
        (binding,) = e.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert binding.get("source") == "resources/%s.ssv" % c.name
    conns = {("%s.%s" % (x.get("startElement"), x.get("startConnector")),
              "%s.%s" % (x.get("endElement"), x.get("endConnector")))
             for x in root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert conns == {(c.src, c.dst) for c in noise_system.connections}
    assert len(conns) == len(noise_system.connections) == 16  # 6 references, 4 + 4 measured, 2 torques
    kinds = {(comp, x.get("name")): (x.get("kind"), etree.QName(x[0]).localname, x[0].get("unit"))
             for comp, e in elements.items() for x in e.findall("ssd:Connectors/ssd:Connector", NS)}
    assert kinds[("plant", "tau1")] == ("input", "Real", "N.m")
    assert kinds[("plant", "x")] == ("output", "Real", "m")
    assert kinds[("controller", "singular")] == ("output", "Boolean", None)
    assert kinds[("controller", "law")] == ("parameter", "String", None)
    assert kinds[("noise", "seed")] == ("parameter", "Integer", None)
    assert ("plant", "tau_d1") not in kinds  # undriven input: only its .ssv start value
    for comp, con in [(c.dst.split(".")) for c in noise_system.connections]:
        assert kinds[(comp, con)][0] == "input"
    units = {u.get("name") for u in root.findall("ssd:Units/ssc:Unit", NS)}
    assert {u for _, _, u in kinds.values() if u} <= units
    exp = root.find("ssd:DefaultExperiment", NS)
    assert float(exp.get("startTime")) == noise_system.start and float(exp.get("stopTime")) == noise_system.stop
    algo = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(algo.get("baseStepSize")) == noise_system.step == 1e-3
    assert ssp.experiment(path) == (noise_system.start, noise_system.stop, noise_system.step)


def test_ssv_carries_every_start_value_typed(noise_system, disturbance_system, tmp_path):
    for system in (noise_system, disturbance_system):
        path = ssp.export(system, tmp_path / "x.ssp")
        for c in system.components:
            root, values = _ssv(path, "resources/%s.ssv" % c.name)
            assert root.get("name") == ssp.PARAMETER_SET
            assert set(values) == set(c.parameters)
            for name, value in c.parameters.items():
                kind, text = values[name]
                if kind == "Real":
                    assert float(text) == value
                elif kind == "Integer":
                    assert int(text) == value
                elif kind == "Boolean":
                    assert text == ("true" if value else "false")
                else:
                    assert kind == "String" and text == value
    _, plant = _ssv(ssp.export(disturbance_system, tmp_path / "d.ssp"), "resources/plant.ssv")
    assert plant["tau_d1"] == ("Real", "0.5") and plant["tau_d2"] == ("Real", "-0.5")
    _, noise = _ssv(ssp.export(noise_system, tmp_path / "n.ssp"), "resources/noise.ssv")
    assert noise["seed"][0] == "Integer"
    _, traj = _ssv(ssp.export(noise_system, tmp_path / "n.ssp"), "resources/trajectory.ssv")
    assert traj["shape"] == ("String", "thesis_tracking")


def test_export_is_reproducible(disturbance_system, tmp_path):
    a = ssp.export(disturbance_system, tmp_path / "a.ssp").read_bytes()
    b = ssp.export(disturbance_system, tmp_path / "b.ssp").read_bytes()
    assert a == b


def _rewrite(path, member, edit):
    with zipfile.ZipFile(path) as z:
        items = [(i, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w") as z:
        for info, data in items:
            z.writestr(info, edit(data) if info.filename == member else data)


def test_validate_finds_schema_errors(disturbance_system, tmp_path):
    path = ssp.export(disturbance_system, tmp_path / "bad.ssp")
    _rewrite(path, ssp.SSD_NAME, lambda d: d.replace(b'kind="output"', b'kind="sideways"', 1))
    problems = ssp.validate(path)
    assert len(problems) == 1 and problems[0].startswith(ssp.SSD_NAME + ":") and "sideways" in problems[0]
    path = ssp.export(disturbance_system, tmp_path / "bad2.ssp")
    _rewrite(path, "resources/plant.ssv", lambda d: d.replace(b'value="0.5"', b'value="half"', 1))
    problems = ssp.validate(path)
    assert len(problems) == 1 and problems[0].startswith("resources/plant.ssv:") and "half" in problems[0]
    (tmp_path / "notzip.ssp").write_text("no")
    assert "cannot read" in ssp.validate(tmp_path / "notzip.ssp")[0]


def test_what_an_ssp_cannot_carry_is_refused(fmu_dir, tmp_path):
    plant = build.fmu_dir() / "Manipulator.fmu"
    ctrl = build.fmu_dir() / "Pid.fmu"

    def system(components, connections=()):
        return Diagram("t", components, list(connections), 0.0, 0.1, 1e-3)

    with pytest.raises(ssp.SspError, match="missing"):
        ssp.export(system([Component("plant", tmp_path / "Gone.fmu")]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="no variable 'mass'"):
        ssp.export(system([Component("plant", plant, {"mass": 1.0})]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="plant.m1 .Real.: value 'heavy'"):
        ssp.export(system([Component("plant", plant, {"m1": "heavy"})]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="output"):
        ssp.export(system([Component("plant", plant, {"x": 0.1})]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="noise"):
        ssp.export(system([Component("plant", plant), Component("controller", ctrl)],
                          [Connection("plant.theta1", "controller.theta1", noise=[0.0])]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="plant.tau1 is an input, not an output"):
        ssp.export(system([Component("plant", plant), Component("controller", ctrl)],
                          [Connection("plant.tau1", "controller.tau1")]), tmp_path / "x.ssp")
    with pytest.raises(ssp.SspError, match="is a folder"):
        ssp.export(system([Component("plant", plant)]), tmp_path)
    assert not list(tmp_path.glob("*.ssp")) and not list(tmp_path.glob(".*part"))


def test_stale_fmu_is_refused(fmu_dir, tmp_path, monkeypatch, capsys):
    system = Diagram("t", [Component("plant", build.fmu_dir() / "Manipulator.fmu")], [], 0.0, 0.1, 1e-3)
    monkeypatch.setattr(build, "is_current", lambda spec, fmi="2.0": False)
    with pytest.raises(ssp.SspError, match="stale"):
        ssp.export(system, tmp_path / "x.ssp")
    assert cli.main(["export-ssp", "thesis/tracking/ideal/pid", str(tmp_path / "y.ssp")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "stale" in err and "Traceback" not in err
    assert not (tmp_path / "y.ssp").exists()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "harness", "export-ssp", *args], capture_output=True,
                          text=True, cwd=str(build.ROOT))


def test_cli_writes_a_valid_archive(fmu_dir, tmp_path):
    out = tmp_path / "sub" / "pid.ssp"
    proc = _cli("thesis/tracking/ideal/pid", str(out), "--set", "simulation.stop=0.25")
    assert proc.returncode == 0, proc.stderr
    assert "controller, plant, trajectory" in proc.stdout and str(out) in proc.stdout
    assert ssp.validate(out) == [] and ssp.experiment(out) == (0.0, 0.25, 1e-4)


def test_cli_missing_fmu_is_one_line(fmu_dir, tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text('[controller]\ntype = "pid"\nfmu = "NoSuch.fmu"\n')
    proc = _cli(str(scenario), str(tmp_path / "x.ssp"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error: ") and "NoSuch.fmu" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "x.ssp").exists()


def test_a_3_link_scenario_exports_valid_and_with_every_joint(fmu_dir, tmp_path):
    out = tmp_path / "r3.ssp"
    proc = _cli("thesis/tracking/disturbance/rv_smc", str(out), "--set", "plant.links=3",
                "--set", "disturbance.tau3=0.25", "--set", "controller.d_null=20", "--set", "simulation.stop=0.1")
    assert proc.returncode == 0, proc.stderr
    assert ssp.validate(out) == []
    with zipfile.ZipFile(out) as z:
        names = set(z.namelist())
    assert {"resources/Manipulator3.fmu", "resources/RvSmc3.fmu"} <= names
    ssd = etree.tostring(_ssd(out)).decode()
    assert 'startConnector="tau3"' in ssd and 'startConnector="theta3"' in ssd

"""Multi-rate systems in SSP: the step size hints of `harness.interop.ssp`, run by libcosim, Ecos and fmpy.ssp.

A component of factor d (harness.cosim.diagram.Component.factor) is exported
with an OSP StepSizeHint of d h. libcosim runs it with the harness's
multi-rate Jacobi (docs/models.md, "Multi-rate co-simulation") to round-off;
Ecos makes a decimated component's outputs visible right after its step
(docs/interop.md, "Multi-rate systems"), which is pinned here; fmpy.ssp
ignores the hint and steps every component at h.
"""

import dataclasses
import zipfile

import numpy as np
import pytest
from lxml import etree

from harness.core import kpis
from harness.interop import engines, harness_engine, ssp, system as hs

SHORT = ["simulation.stop=0.3"]              # 3000 base steps of 1e-4 s
CONTROLLER_MS = ["controller.step=1e-3"]     # factor 10
TOL = 1e-12                                   # m, on plant x, y
KPI_RTOL = 1e-9                               # relative, on int_avg_error and max_uinf
SIGNALS = ("plant.x", "plant.y", "trajectory.x_ref", "trajectory.y_ref", "controller.tau1", "controller.tau2")
CASES = {   # name -> (scenario, --set, factors set on the diagram)
    "pid regulation, controller 1 ms": ("thesis/regulation/ideal/pid", SHORT + CONTROLLER_MS, None),
    "sfc tracking, controller 1 ms": ("thesis/tracking/ideal/sfc", SHORT + CONTROLLER_MS, None),
    "pid tracking, factor 1": ("thesis/tracking/ideal/pid", SHORT, None),
    "pid tracking, controller 2, trajectory 3": ("thesis/tracking/ideal/pid", SHORT,
                                                 {"controller": 2, "trajectory": 3}),
    "cv_smc tracking 1 s, controller 1 ms": ("thesis/tracking/ideal/cv_smc",
                                             ["simulation.stop=1"] + CONTROLLER_MS, None),
}


def _with_factors(system, factors):
    if not factors:
        return system
    return dataclasses.replace(system, components=[dataclasses.replace(c, factor=factors.get(c.name, c.factor))
                                                   for c in system.components])


def _kpis(run):
    ex, ey = run["plant.x"] - run["trajectory.x_ref"], run["plant.y"] - run["trajectory.y_ref"]
    return {"int_avg_error": kpis.int_avg_error(run["time"], ex, ey),
            "max_uinf": kpis.max_uinf(run["controller.tau1"], run["controller.tau2"])}


class Case:
    def __init__(self, name, folder):
        scenario, sets, factors = CASES[name]
        self.system = _with_factors(hs.from_scenario(scenario, sets), factors)
        self.ssp = ssp.export(self.system, folder / (name.replace(", ", "_").replace(" ", "_") + ".ssp"))
        self.jacobi = hs.run(self.system, "jacobi")


@pytest.fixture(scope="module")
def cases(fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp-rates")
    return {name: Case(name, folder) for name in CASES}


def _needs(engine):
    why = engines.missing(engine)
    if why:
        pytest.skip(why)


def _component_hints(path):
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read(ssp.SSD_NAME))
    return {c.get("name"): c.find("ssd:Annotations", ssp.NS) is not None
            for c in root.findall("ssd:System/ssd:Elements/ssd:Component", ssp.NS)}


def test_export_writes_a_step_size_hint_per_component_not_at_the_base_step(cases):
    for name, c in cases.items():
        assert ssp.validate(c.ssp) == [], name
        want = {x.name: x.factor * c.system.step for x in c.system.components if x.factor != 1}
        assert ssp.step_hints(c.ssp) == want, name
        assert {k for k, has in _component_hints(c.ssp).items() if has} == set(want), name
    assert ssp.step_hints(cases["pid regulation, controller 1 ms"].ssp) == {"controller": 1e-3}
    assert ssp.step_hints(cases["pid tracking, factor 1"].ssp) == {}


def test_the_harness_reads_the_hints_back_as_factors(cases):
    c = cases["pid tracking, controller 2, trajectory 3"]
    diagram = harness_engine._diagram_of_archive(c.ssp, str(c.ssp.parent / "x"), 0.0, c.system.step, 10)
    assert {x.name: x.factor for x in diagram.components} == {"controller": 2, "plant": 1, "trajectory": 3}


@pytest.mark.parametrize("case", list(CASES))
def test_libcosim_runs_the_multirate_archive_as_the_harness(case, cases):
    _needs("libcosim")
    c = cases[case]
    out = engines.run("libcosim", c.ssp, outputs=SIGNALS)
    n = c.system.n_steps
    assert (out["step"] == np.arange(n + 1)).all()
    assert np.max(np.abs(out["time"] - c.jacobi["time"])) < 1e-12
    for v in ("plant.x", "plant.y"):
        assert np.max(np.abs(out[v] - c.jacobi[v])) <= TOL, (case, v)
    out["time"] = c.jacobi["time"]
    mine, theirs = _kpis(c.jacobi), _kpis(out)
    for k in mine:
        assert abs(theirs[k] - mine[k]) <= KPI_RTOL * abs(mine[k]), (case, k, mine[k], theirs[k])


def test_libcosim_runs_the_controller_at_its_own_rate(cases):
    """The comparison can tell: the same loop with the controller at the base step is far away."""
    _needs("libcosim")
    c = cases["pid regulation, controller 1 ms"]
    base = hs.run(_with_factors(c.system, {"controller": 1}), "jacobi")
    assert np.max(np.abs(base["plant.x"] - c.jacobi["plant.x"])) > 1e-5
    torque = c.jacobi["controller.tau1"]
    k = np.arange(len(torque))
    assert (torque == torque[k - k % 10]).all() and np.ptp(torque) > 1.0   # held between its steps


def test_ecos_shows_a_decimated_output_from_the_base_step_after_its_step(fmu_dir, tmp_path):
    """Ecos: a component of factor d stepping at t_m (m % d == 0) publishes ref(t_m + d h) at row m + 1;
    the harness and libcosim hold ref(t_m) until row m + d."""
    _needs("ecos")
    d = 10
    single = hs.from_scenario("thesis/tracking/ideal/pid", ["simulation.stop=0.05"])
    system = _with_factors(single, {"trajectory": d})
    path = ssp.export(system, tmp_path / "trajectory10.ssp")
    out = engines.run("ecos", path, outputs=("trajectory.x_ref", "trajectory.y_ref"))
    every_step, held = hs.run(single, "jacobi"), hs.run(system, "jacobi")
    n = system.n_steps
    k = np.arange(1, n + 1)
    ahead = np.minimum((k - 1) // d * d + d, n)           # the end of the last step begun before row k
    for v in ("trajectory.x_ref", "trajectory.y_ref"):
        assert out[v][0] == every_step[v][0]
        assert np.max(np.abs(out[v][1:] - every_step[v][ahead])) < 1e-15, v
        assert np.max(np.abs(out[v] - held[v])) > 1e-5, v


def test_ecos_differs_from_the_harness_on_a_multirate_loop(cases):
    """The early outputs change the loop: measured 3.4e-3 m on PID regulation, controller at 1 ms."""
    _needs("ecos")
    c = cases["pid regulation, controller 1 ms"]
    out = engines.run("ecos", c.ssp)
    assert max(float(np.max(np.abs(out[v] - c.jacobi[v]))) for v in engines.OBSERVED) > 1e-4


def test_fmpy_ssp_ignores_the_hint_and_steps_every_component_at_h(cases):
    _needs("fmpy.ssp")
    c = cases["pid regulation, controller 1 ms"]
    out = engines.run("fmpy.ssp", c.ssp)
    reference = harness_engine.harness_fmpy_convention(_with_factors(c.system, {"controller": 1}))
    for v in engines.OBSERVED:
        assert np.max(np.abs(out[v] - reference[v][out["step"]])) < 1e-12, v

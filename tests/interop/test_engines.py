"""Independent engines run our exported SSP archives and agree with the harness's Jacobi run.

libcosim (libcosimpy), Ecos (ecospy) and FMPy's fmpy.ssp load the archive
of `harness.interop.ssp` with their own FMI code; the TCP trajectory (plant x, y)
must equal the harness's run of the same FMUs with the same scheme
(`harness.cosim.master`, ordering "jacobi") to 1e-9 m. fmpy.ssp starts every
connection at 0 (see harness.interop.engines): it is compared with the harness run
configured so (`harness.interop.harness_engine`), and its difference from the
plain Jacobi run is shown too. Short runs: 0.3 s at h = 1e-3 s.

The figures are printed at the end of the session (a terminal summary
section, also under `pytest -q`), with the reason of any engine skipped.
"""

import numpy as np
import pytest

from harness.interop import engines, harness_engine, ssp, system as hs

SHORT = ["simulation.step=1e-3", "simulation.stop=0.3"]
TOL = 1e-9  # m
CASES = {
    "cv_smc": "thesis/tracking/ideal/cv_smc",
    "rv_smc": "thesis/tracking/ideal/rv_smc",
    "sfc": "thesis/tracking/ideal/sfc",
    "pid": "thesis/tracking/ideal/pid",
    "cv_smc, sensor noise": "thesis/tracking/noise/cv_smc",        # + the SensorNoise FMU
    "pid, disturbance": "thesis/regulation/disturbance/pid",       # + tau_d start values, point reference
}
OBSERVED = engines.OBSERVED
_FIGURES = {}   # (engine, case) -> dict of figures, or the skip reason
_SCHEME = {}    # case -> max |Gauss-Seidel - Jacobi| in the harness


def _max_diff(a, b, rows):
    return max(float(np.max(np.abs(a[v] - b[v][rows]))) for v in OBSERVED)


class _Summary:
    """Prints the agreement table at the end of the session (pytest_terminal_summary)."""

    def pytest_terminal_summary(self, terminalreporter):
        if not _FIGURES:
            return
        tr = terminalreporter
        tr.write_sep("=", "engines vs the harness: max |TCP difference| over plant x, y [m], 0.3 s at h = 1e-3 s")
        tr.write_line("%-22s %-9s %14s %20s" % ("case", "engine", "vs reference", "vs harness Jacobi"))
        for case in CASES:
            for engine in engines.ENGINES:
                f = _FIGURES.get((engine, case))
                if f is None:
                    continue
                if isinstance(f, str):
                    tr.write_line("%-22s %-9s SKIPPED: %s" % (case, engine, f))
                    continue
                tr.write_line("%-22s %-9s %14.3g %20.3g%s" % (case, engine, f["error"], f["vs_jacobi"],
                                                             "" if f["ok"] else "   > %g: FAILED" % TOL))
            if case in _SCHEME:
                tr.write_line("%-22s %-9s %14s %20.3g   (harness Gauss-Seidel: another scheme)"
                              % (case, "", "", _SCHEME[case]))
        tr.write_line("reference: the harness's Jacobi run; for fmpy.ssp the harness's Jacobi run with every "
                      "connection at 0 for the first step, as fmpy.ssp starts.")


@pytest.fixture(scope="module", autouse=True)
def _summary(request):
    manager = request.config.pluginmanager
    if not manager.has_plugin("armcosim-engine-agreement"):
        manager.register(_Summary(), "armcosim-engine-agreement")


class Case:
    def __init__(self, name, scenario, folder):
        self.system = hs.from_scenario(scenario, SHORT)
        self.ssp = ssp.export(self.system, folder / (name.replace(", ", "_").replace(" ", "_") + ".ssp"))
        self.jacobi = hs.run(self.system, "jacobi")
        self._fmpy = None

    @property
    def fmpy_convention(self):
        if self._fmpy is None:
            self._fmpy = harness_engine.harness_fmpy_convention(self.system)
        return self._fmpy


@pytest.fixture(scope="module")
def cases(fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp")
    return {name: Case(name, scenario, folder) for name, scenario in CASES.items()}


def test_cases_move_and_schemes_differ(cases):
    """The comparison can tell: the arm moves, and another scheme is far more than 1e-9 m away."""
    for name, c in cases.items():
        assert c.system.n_steps == 300 and len(c.jacobi["time"]) == 301
        for v in OBSERVED:
            assert np.ptp(c.jacobi[v]) > 1e-3, (name, v)
        gs = hs.run(c.system, "gauss-seidel")
        _SCHEME[name] = _max_diff(gs, c.jacobi, np.arange(301))
        assert _SCHEME[name] > 1e-5, name


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("engine", engines.ENGINES)
def test_engine_agrees_with_harness(engine, case, cases):
    why = engines.missing(engine)
    if why:
        _FIGURES[(engine, case)] = why
        pytest.skip(why)
    c = cases[case]
    out = engines.run(engine, c.ssp)
    n = c.system.n_steps
    steps = out["step"]
    if engine == "fmpy.ssp":  # records after each step: t_1 .. t_N
        assert (steps == np.arange(1, n + 1)).all()
        reference = c.fmpy_convention
    else:
        assert (steps == np.arange(n + 1)).all()
        reference = c.jacobi
    # Each engine's own clock is the harness's grid to round-off (libcosim: ns / 1e9; Ecos and
    # fmpy.ssp: accumulated sums).
    assert np.max(np.abs(out["time"] - c.jacobi["time"][steps])) < 1e-12
    error = _max_diff(out, reference, steps)
    vs_jacobi = _max_diff(out, c.jacobi, steps)
    _FIGURES[(engine, case)] = {"error": error, "vs_jacobi": vs_jacobi, "ok": error <= TOL}
    assert error <= TOL, "%s on %s: %.3g m from the harness" % (engine, case, error)
    if engine == "fmpy.ssp":
        # Its zero start is a real difference, which the configured reference accounts for.
        assert vs_jacobi > 1e-5


def test_an_engine_not_installed_is_named_with_its_package(monkeypatch):
    monkeypatch.setitem(engines.MODULES, "libcosim", "no_such_libcosimpy")
    assert engines.missing("libcosim") == ("libcosim needs the Python package no_such_libcosimpy "
                                           "(pip install -e '.[test]')")
    monkeypatch.setitem(engines.MODULES, "fmpy.ssp", "no_such_fmpy.ssp")
    assert "no_such_fmpy" in engines.missing("fmpy.ssp")


# --- FMI 3.0 archives (export-ssp --fmi 3) ------------------------------------------------------------

FMI3_ENGINES = ("ecos",)            # those that load FMI 3.0 FMUs (README, "SSP export")


@pytest.fixture(scope="module")
def cases3(fmu_dir, fmu3_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp3")
    out = {}
    for name, scenario in CASES.items():
        c = Case.__new__(Case)
        c.system = hs.from_scenario(scenario, SHORT + ["simulation.fmi=3"])
        c.ssp = ssp.export(c.system, folder / (name.replace(", ", "_").replace(" ", "_") + "-fmi3.ssp"))
        c.jacobi = hs.run(c.system, "jacobi")
        out[name] = c
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_fmi3_archives_run_in_the_harness_as_fmi2_ones(case, cases, cases3):
    """The harness's Jacobi run of the FMI 3.0 system is the FMI 2.0 one, bit for bit."""
    assert all(c.path.parent.name == "fmi3" for c in cases3[case].system.components)
    for v in OBSERVED:
        assert cases3[case].jacobi[v].tobytes() == cases[case].jacobi[v].tobytes(), v


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("engine", FMI3_ENGINES)
def test_engine_runs_the_fmi3_archive_as_the_harness(engine, case, cases3):
    why = engines.missing(engine)
    if why:
        pytest.skip(why)
    c = cases3[case]
    out = engines.run(engine, c.ssp)
    steps = out["step"]
    assert (steps == np.arange(c.system.n_steps + 1)).all()
    error = _max_diff(out, c.jacobi, steps)
    assert error <= TOL, "%s on the FMI 3.0 %s: %.3g m from the harness" % (engine, case, error)


@pytest.mark.parametrize("engine", [e for e in engines.ENGINES if e not in FMI3_ENGINES])
def test_the_other_engines_do_not_load_fmi3(engine, cases3):
    """libcosim 0.0.6 and fmpy.ssp load FMI 2.0 only; the day one loads 3.0 this test says so."""
    why = engines.missing(engine)
    if why:
        pytest.skip(why)
    with pytest.raises(engines.EngineError):
        engines.run(engine, cases3["pid"].ssp)


# --- the UR5 (PoseTrajectory.fmu as the reference source) ---------------------------------------------

UR5 = "spatial/tracking/ideal/cv_smc"
UR5_OBSERVED = ("plant.x", "plant.y", "plant.z", "plant.qw", "plant.qx", "plant.qy", "plant.qz")
# fmpy.ssp starts every connection at 0: the controller's first q_ref is the zero quaternion, which it refuses
UR5_ENGINES = ("libcosim", "ecos")


# an arm of its chain table (its FMUs in fmus/arms/, a problem relative to its home), 7 joints
PANDA = "arms/panda-tracking/ideal/rv_smc"


def _spatial_case(name, tmp_path_factory):
    c = Case.__new__(Case)
    c.system = hs.from_scenario(name, ["simulation.stop=0.3"])
    c.ssp = ssp.export(c.system, tmp_path_factory.mktemp("ssp_spatial") / (name.replace("/", "_") + ".ssp"))
    c.jacobi = hs.run(c.system, "jacobi")
    return c


@pytest.fixture(scope="module")
def ur5_case(fmu_dir, tmp_path_factory):
    return _spatial_case(UR5, tmp_path_factory)


@pytest.fixture(scope="module")
def panda_case(fmu_dir, tmp_path_factory):
    return _spatial_case(PANDA, tmp_path_factory)


@pytest.mark.parametrize("arm", ["ur5", "panda"])
@pytest.mark.parametrize("engine", UR5_ENGINES)
def test_engine_runs_the_ur5_archive_as_the_harness(engine, arm, request):
    why = engines.missing(engine)
    if why:
        pytest.skip(why)
    c = request.getfixturevalue(arm + "_case")
    out = engines.run(engine, c.ssp, outputs=UR5_OBSERVED)
    steps = out["step"]
    assert (steps == np.arange(c.system.n_steps + 1)).all()
    error = max(float(np.max(np.abs(out[v] - c.jacobi[v][steps]))) for v in UR5_OBSERVED)
    assert error <= TOL, "%s on the %s: %.3g from the harness" % (engine, arm, error)
    # the comparison can tell: the tool moves, and the other scheme is far away
    gs = hs.run(c.system, "gauss-seidel")
    assert np.ptp(c.jacobi["plant.z"]) > 1e-3
    # (the other scheme at least a hundred times the tolerance away)
    assert max(float(np.max(np.abs(gs[v] - out[v]))) for v in UR5_OBSERVED) > 100 * TOL


def test_ecos_runs_the_fmi3_ur5_archive_as_the_harness(ur5_case, fmu3_dir, tmp_path):
    why = engines.missing("ecos")
    if why:
        pytest.skip(why)
    s3 = hs.from_scenario(UR5, ["simulation.stop=0.3", "simulation.fmi=3"])
    jacobi = hs.run(s3, "jacobi")
    for v in UR5_OBSERVED:   # the FMI 3.0 loop in the harness is the FMI 2.0 one, bit for bit
        assert jacobi[v].tobytes() == ur5_case.jacobi[v].tobytes(), v
    out = engines.run("ecos", ssp.export(s3, tmp_path / "ur5-fmi3.ssp"), outputs=UR5_OBSERVED)
    assert (out["step"] == np.arange(s3.n_steps + 1)).all()
    assert max(float(np.max(np.abs(out[v] - jacobi[v]))) for v in UR5_OBSERVED) <= TOL


def test_fmpy_ssp_cannot_start_the_ur5_loop(ur5_case):
    """fmpy.ssp starts every connection at 0: the controller's first reference quaternion is 0, no
    rotation, and the controller refuses it (docs/interop.md, "The UR5")."""
    why = engines.missing("fmpy.ssp")
    if why:
        pytest.skip(why)
    with pytest.raises(engines.EngineError, match="discard"):
        engines.run("fmpy.ssp", ur5_case.ssp, outputs=UR5_OBSERVED)

"""The master against an in-test monolithic simulation of the same sampled-data loop.

The reference: physics.forward_dynamics integrated over each communication
interval by scipy's solve_ivp (DOP853, rtol 1e-10) with the torque of an
independent numpy implementation of each law (tests/support/reference_model.py).
"""

import numpy as np
import pytest

from support import reference_model as R
from harness.core import arms
from harness.core import kpis, run
from harness.cosim.diagram import Component, Diagram
from harness.cosim.master import Master

THESIS_KPIS = ("int_avg_error", "int_einf", "max_uinf", "int_uinf")
CASES = {  # (problem, stop) -> scenario overrides
    "regulation": ["simulation.stop=1.0"],
    "tracking": ["simulation.stop=1.0"],  # a 1 s slice of the 7.5 s run
}


def harness_and_reference(problem, controller, sets=(), delay=False, hold=1, rk4=False):
    prepared = run.Prepared("thesis/%s/ideal/%s" % (problem, controller), list(CASES[problem]) + list(sets))
    result, table = run.simulate(prepared)
    assert result.status == "ok", result.reason
    sc = prepared.scenario
    ref = prepared.ref

    def at(k):
        return (np.array([ref.x[k], ref.y[k]]), np.array([ref.vx[k], ref.vy[k]]),
                np.array([ref.ax[k], ref.ay[k]]))

    x, y, u1, u2 = R.closed_loop(controller, sc["controller"], (sc["plant"]["theta1_0"], sc["plant"]["theta2_0"]),
                                 at, prepared.t, delay=delay, hold=hold, rk4=rk4)
    return table, {"time": prepared.t, "x": x, "y": y, "tau1": u1, "tau2": u2,
                   "x_ref": ref.x, "y_ref": ref.y}


_cache = {}


def pair(problem, controller, eps=None):
    key = (problem, controller, eps)
    if key not in _cache:
        sets = [] if eps is None else ["controller.eps=%r" % eps]
        _cache[key] = harness_and_reference(problem, controller, sets)
    return _cache[key]


def max_position_gap(a, b, rows=None):
    sl = slice(None) if rows is None else slice(0, rows)
    return float(np.max(np.hypot(a["x"][sl] - b["x"][sl], a["y"][sl] - b["y"][sl])))


@pytest.mark.parametrize("problem", ["regulation", "tracking"])
@pytest.mark.parametrize("controller", ["pid", "sfc"])
def test_linear_controllers_match_monolithic_loop(fmu_dir, problem, controller):
    table, ref = pair(problem, controller)
    assert len(table["time"]) == len(ref["time"]) == 10001
    assert max_position_gap(table, ref) < 1e-6


@pytest.mark.parametrize("problem", ["regulation", "tracking"])
@pytest.mark.parametrize("controller", ["cv_smc", "rv_smc"])
def test_smc_with_boundary_layer_matches_monolithic_loop(fmu_dir, problem, controller):
    table, ref = pair(problem, controller, eps=0.01)
    assert max_position_gap(table, ref) < 1e-6


@pytest.mark.parametrize("problem", ["regulation", "tracking"])
@pytest.mark.parametrize("controller", ["cv_smc", "rv_smc"])
def test_discontinuous_smc_matches_early_and_in_kpis(fmu_dir, problem, controller):
    table, ref = pair(problem, controller)
    assert max_position_gap(table, ref, rows=201) < 1e-6  # the first 0.02 s
    ours = run.compute_kpis(table, arms.planar(2))
    theirs = kpis.compute(ref["time"], ref["x"], ref["y"], ref["x_ref"], ref["y_ref"], ref["tau1"], ref["tau2"])
    for name in THESIS_KPIS:
        assert ours[name] == pytest.approx(theirs[name], rel=0.05), name


@pytest.mark.parametrize("problem", ["regulation", "tracking"])
def test_pid_at_1_ms_matches_the_monolithic_loop_with_the_torque_held(fmu_dir, problem):
    """The controller at 1e-3 s, the plant at 1e-4 s: the same sampled-data loop integrated
    monolithically by the plant's own scheme (one RK4 step per 1e-4 s), the torque held 1e-3 s."""
    table, ref = harness_and_reference(problem, "pid", ["controller.step=1e-3"], hold=10, rk4=True)
    assert len(table["time"]) == 10001
    assert max_position_gap(table, ref) < 1e-12
    assert np.max(np.abs(table["tau1"] - ref["tau1"])) < 1e-9
    assert np.all(table["tau1"][1:10] == table["tau1"][0])   # held between samples
    assert table["tau1"][10] != table["tau1"][0]


def test_jacobi_ordering_applies_the_previous_torque(fmu_dir):
    prepared = run.Prepared("thesis/regulation/ideal/pid", ["simulation.stop=0.05", "simulation.ordering=jacobi"])
    result, table = run.simulate(prepared)
    assert result.status == "ok"
    sc, r = prepared.scenario, prepared.ref

    def at(k):
        return (np.array([r.x[k], r.y[k]]), np.zeros(2), np.zeros(2))

    x, y, u1, u2 = R.closed_loop("pid", sc["controller"], (sc["plant"]["theta1_0"], sc["plant"]["theta2_0"]),
                                 at, prepared.t, delay=True)
    assert np.max(np.hypot(x - table["x"], y - table["y"])) < 1e-9
    assert np.max(np.abs(u1 - table["tau1"])) < 1e-6
    gs, gs_table = run.simulate(run.Prepared("thesis/regulation/ideal/pid", ["simulation.stop=0.05"]))
    assert np.max(np.abs(gs_table["x"] - table["x"])) > 1e-9  # the orderings really differ


def test_rows_hold_the_torque_applied_over_the_following_step(fmu_dir):
    """Row k: plant state at t_k and the torque computed from it (Gauss-Seidel)."""
    prepared = run.Prepared("thesis/regulation/ideal/pid", ["simulation.stop=0.002"])
    _, table = run.simulate(prepared)
    sc = prepared.scenario
    for k in (0, 5, 20):
        q = np.array([table["theta1"][k], table["theta2"][k]])
        w = np.array([table["omega1"][k], table["omega2"][k]])
        p = np.array([table["x_ref"][k], table["y_ref"][k]])
        integral = 0.0
        for j in range(k):  # the joint-2 integral, forward Euler from the recorded states
            qd = R.ik(p[0], p[1], 0.1, 0.2)
            integral += (qd[1] - table["theta2"][j]) * 1e-4
        tau, _ = R.pid(q, w, p, np.zeros(2), np.zeros(2), integral, sc["controller"])
        assert tau == pytest.approx([table["tau1"][k], table["tau2"][k]], abs=1e-9)


def test_generic_master_runs_a_single_open_loop_plant(fmu_dir):
    n = 100
    arm = Component("arm", fmu_dir / "Manipulator.fmu", {"theta1_0": 0.3, "g": 0.0})
    with Master(Diagram("open loop", [arm], [], 0.0, n * 1e-3, 1e-3,
                        {"arm.tau1": np.zeros(n + 1), "arm.tau2": np.zeros(n + 1)})) as m:
        result = m.run()
    assert result.status == "ok"
    theta1 = result.record[:, result.columns.index("arm.theta1")]
    assert np.allclose(theta1, 0.3, atol=1e-15)  # no gravity, no torque: at rest

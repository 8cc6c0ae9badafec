"""harness.core.series: envelopes of every sample, for the 2- and the 3-link arm, against direct computations."""

import numpy as np
import pytest

from harness.core import arms, kpis, series


def _table(links, n=2001, seed=3):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n)
    table = {"time": t, "x": 0.1 + 1e-3 * rng.standard_normal(n), "y": 0.2 + 1e-3 * rng.standard_normal(n),
             "x_ref": np.full(n, 0.1), "y_ref": np.full(n, 0.2)}
    for i in range(1, links + 1):
        table["tau%d" % i] = rng.standard_normal(n) * 10 * i
    if links == 3:
        table["theta3"] = np.sin(3 * t)
        table["null_speed"] = np.abs(rng.standard_normal(n))
    return table


@pytest.mark.parametrize("links", [2, 3])
def test_the_envelope_aggregates_every_torque_and_ends_on_the_kpis(links):
    table = _table(links)
    env = series.envelope(table, arms.planar(links), window=100)
    taus = [table["tau%d" % i] for i in range(1, links + 1)]
    k = kpis.compute(table["time"], table["x"], table["y"], table["x_ref"], table["y_ref"], *taus)
    # the running integral of ||u||_inf = max_i |tau_i| ends on the KPI; its window max is the peak
    assert env["cum_uinf"][-1] == pytest.approx(k["int_uinf"], rel=1e-12)
    assert env["uinf_max"].max() == k["max_uinf"] == max(np.abs(u).max() for u in taus)
    for i, u in enumerate(taus, start=1):
        assert env["tau%d_max" % i][0] == u[:100].max() and env["tau%d_min" % i][3] == u[300:400].min()
    assert ("tau3_mean" in env) == (links == 3) and ("theta3_min" in env) == (links == 3)
    if links == 3:
        assert env["theta3_max"].max() == table["theta3"].max() and env["theta3_min"].min() == table["theta3"].min()
        assert env["null_speed_mean"][2] == pytest.approx(table["null_speed"][200:300].mean(), rel=1e-12)
        assert env["null_speed_max"][-1] == table["null_speed"][-1]  # the last row: the last sample alone


def test_a_3_link_run_read_back_without_an_envelope_gets_one_from_its_time_series():
    table = _table(3, n=11)
    run = series.RunData("r", {}, {"status": "ok"}, timeseries=table, scenario={"plant": {"links": 3}})
    assert run.envelope["tau3_max"].tolist() == table["tau3"].tolist()  # window 1: every row
    assert run.envelope["theta3_min"].tolist() == table["theta3"].tolist()   # its arm's self-motion


def test_a_ur5_run_s_envelope_has_all_six_torques_and_the_error_along_z():
    table = _table(6)
    n = len(table["time"])
    table["z"], table["z_ref"] = np.full(n, 0.3 + 4e-3), np.full(n, 0.3)   # 4 mm off along z only
    table["theta3"] = np.sin(table["time"])                                # the UR5 has a joint 3 too
    env = series.envelope(table, arms.UR5, window=100)
    assert "theta3_min" not in env   # a self-motion only a redundant arm has
    taus = np.abs([table["tau%d" % i] for i in range(1, 7)])
    assert all("tau%d_max" % i in env for i in range(1, 7))
    assert env["uinf_max"].max() == taus.max()            # the wrists' torques count in ||u||_inf
    ex, ey = np.abs(table["x"] - 0.1), np.abs(table["y"] - 0.2)
    e2 = ex * ex + ey * ey + (4e-3) ** 2
    assert env["e2_mean"][0] == pytest.approx(e2[:100].mean(), rel=1e-12)
    assert env["eavg_max"][0] == pytest.approx(((ex + ey + 4e-3) / 3)[:100].max(), rel=1e-12)

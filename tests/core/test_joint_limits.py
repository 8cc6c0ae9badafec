"""harness.core.joint_limits: the flag and the KPIs against a hand-made table whose crossings are known."""

import numpy as np

from harness.core import joint_limits


def _chain(limits):
    return {"joints": [{"name": "j%d" % k, "lower": lo, "upper": hi, "velocity": v}
                       for k, (lo, hi, v) in enumerate(limits, 1)]}


def test_time_beyond_a_limit_is_the_steps_that_begin_beyond_it():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 1001))
    t -= t[0]
    n = len(t)
    q1 = np.zeros(n)
    q1[100:200] = 2.0          # beyond upper 1.5
    w2 = np.zeros(n)
    w2[150:400] = -4.0         # beyond |w| <= 3
    q2 = np.zeros(n)
    table = {"time": t, "theta1": q1, "omega1": np.zeros(n), "theta2": q2, "omega2": w2}
    chain = _chain([(-1.5, 1.5, 3.0), (None, None, 3.0)])
    dt = np.diff(t)
    k = joint_limits.kpis(table, chain)
    assert np.isclose(k["limit_time"], dt[100:400].sum(), rtol=1e-15)
    assert k["limit_joint"] == 2                       # 250 samples against 100
    flag = joint_limits.flag_column(table, chain)["beyond_limit"]
    assert flag.dtype.kind == "i" and flag.sum() == 300 and flag[100] == 1 and flag[400] == 0
    assert joint_limits.joint_name(chain, 2) == "theta2 (j2)"
    assert "beyond a joint limit for" in joint_limits.line(k, chain)


def test_a_run_within_its_limits_spends_no_time_beyond_them():
    t = np.linspace(0.0, 1.0, 101)
    table = {"time": t, "theta1": np.sin(t), "omega1": np.cos(t)}
    k = joint_limits.kpis(table, _chain([(-1.0, 1.0, 1.0)]))   # |cos| reaches 1, not beyond it
    assert k == {"limit_time": 0.0, "limit_joint": None}
    assert joint_limits.line(k, _chain([(-1.0, 1.0, 1.0)])) == ""


def test_a_side_without_a_limit_is_not_checked():
    t = np.linspace(0.0, 1.0, 11)
    table = {"time": t, "theta1": np.full(11, 1e9), "omega1": np.full(11, 1e9)}
    assert joint_limits.kpis(table, _chain([(None, None, None)]))["limit_time"] == 0.0

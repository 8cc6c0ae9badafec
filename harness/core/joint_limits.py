"""Joint limits in the study: when a spatial arm's joints were beyond their position or velocity limit.

A simulated arm has no hard stops, so a run goes on past a limit; what it did there is measured
(docs/scenarios.md, "Joint limits"): per sample the flag `beyond_limit` (1 where any joint
is beyond its URDF position limit or its velocity limit, else 0), and the KPIs

* `limit_time` [s]: the time any joint spent beyond a limit, sum of the steps t_k+1 - t_k
  that begin at a flagged sample;
* `limit_joint`: the joint k (1 to n) that spent the longest time beyond its limits, None where
  none did (a number, as every KPI; `joint_name` names it).

The limits are the arm's chain table's (plant_fmu/chain_table.py); a side without one is not checked.
"""

import numpy as np

NAMES = ("limit_time", "limit_joint")
COLUMNS = ("beyond_limit",)


def _beyond(table, chain_table):
    """Per joint, a boolean array: the joint beyond its position or velocity limit at each sample."""
    out = []
    for k, joint in enumerate(chain_table["joints"], 1):
        q, w = np.asarray(table["theta%d" % k]), np.asarray(table["omega%d" % k])
        flag = np.zeros(q.shape, bool)
        with np.errstate(invalid="ignore"):
            if joint["lower"] is not None:
                flag |= q < joint["lower"]
            if joint["upper"] is not None:
                flag |= q > joint["upper"]
            if joint["velocity"] is not None:
                flag |= np.abs(w) > joint["velocity"]
        out.append(flag)
    return out


def flag_column(table, chain_table):
    """{"beyond_limit": int array}: 1 where any joint is beyond a limit."""
    per_joint = _beyond(table, chain_table)
    return {COLUMNS[0]: np.logical_or.reduce(per_joint).astype(np.int8)}


def kpis(table, chain_table):
    """limit_time [s] and limit_joint of a full-rate table (see the module docstring)."""
    t = np.asarray(table["time"], float)
    dt = np.diff(t)
    per_joint = _beyond(table, chain_table)
    spent = [float(np.sum(dt[f[:-1]])) for f in per_joint]
    any_joint = np.logical_or.reduce(per_joint)
    total = float(np.sum(dt[any_joint[:-1]]))
    worst = int(np.argmax(spent))
    return {"limit_time": total, "limit_joint": worst + 1 if spent[worst] > 0.0 else None}


def joint_name(chain_table, k):
    """'theta<k> (<URDF joint name>)' of joint k (1 to n)."""
    return "theta%d (%s)" % (k, chain_table["joints"][k - 1]["name"])


def line(k, chain_table):
    """The `run` summary's addition: the time beyond a joint limit, where there was any."""
    if k.get("limit_time"):
        return ", beyond a joint limit for %.3g s (most: %s)" % (k["limit_time"],
                                                                 joint_name(chain_table, k["limit_joint"]))
    return ""

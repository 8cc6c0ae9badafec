"""Synthetic time-series tables of the UR5 for the report's tests: the columns a spatial run's
timeseries.csv has, from the physics module's kinematics (plant_fmu.spatial.frames) on a smooth joint
path, and a reference pose at a known distance and angle from the tool's, so the errors are known."""

import math

import numpy as np

from plant_fmu import spatial
from plant_fmu.ur5_model import UR5

Q0 = (0.3, -1.2, 1.5, -1.9, -1.5, 0.2)   # [rad]: the arm bent over the table, the tool pointing down


def joint_path(t, amplitude=0.4):
    """q_i(t) = Q0_i + amplitude sin((i + 1) t / 2) [rad], one row per time [s]."""
    return np.array([[q0 + amplitude * math.sin((i + 1) * s / 2) for i, q0 in enumerate(Q0)] for s in t])


def _axis_angle(axis, angle):
    """The unit quaternion (w, x, y, z) of a turn by angle [rad] about a unit axis."""
    return (math.cos(angle / 2),) + tuple(a * math.sin(angle / 2) for a in axis)


def _mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def table(stop=2.0, step=4e-3, distance=None, angle=None):
    """A UR5 table (dict column -> array) over [0, stop] s: theta1..6, joint{i}_x/y/z, x, y, z, qw..qz
    from spatial.frames; the reference the tool's pose moved by distance(t) [m] along +z and turned
    by angle(t) [rad] about the tool's x axis (defaults: 20 mm e^-2t + 0.1 mm, 5 deg e^-2t + 0.01 deg),
    so |p - p_d| = distance and the orientation error is angle; tau1..6 a few N.m."""
    t = np.arange(0.0, stop + step / 2, step)
    distance = distance or (lambda s: 0.02 * math.exp(-2 * s) + 1e-4)
    angle = angle or (lambda s: math.radians(5 * math.exp(-2 * s) + 0.01))
    q = joint_path(t)
    out = {"time": t}
    rows = {name: [] for name in ["x", "y", "z", "qw", "qx", "qy", "qz", "x_ref", "y_ref", "z_ref",
                                  "qw_ref", "qx_ref", "qy_ref", "qz_ref"] +
            ["joint%d_%s" % (i, c) for i in range(1, 7) for c in "xyz"]}
    for s, qs in zip(t, q):
        frames = spatial.frames(UR5, tuple(qs))
        for i, (origin, _) in enumerate(frames[:6], 1):
            for c, v in zip("xyz", origin):
                rows["joint%d_%s" % (i, c)].append(v)
        p, quat = frames[-1]
        ref = _mul(quat, _axis_angle((1.0, 0.0, 0.0), angle(s)))
        for c, v, vr in zip("xyz", p, (p[0], p[1], p[2] + distance(s))):
            rows[c].append(v)
            rows[c + "_ref"].append(vr)
        for c, v, vr in zip(("qw", "qx", "qy", "qz"), quat, ref):
            rows[c].append(v)
            rows[c + "_ref"].append(vr)
    out.update({k: np.array(v) for k, v in rows.items()})
    for i in range(6):
        out["theta%d" % (i + 1)] = q[:, i]
        out["omega%d" % (i + 1)] = np.gradient(q[:, i], t)
        out["tau%d" % (i + 1)] = (i + 1) * np.cos(t) + 0.1 * np.sign(np.sin(200 * t))
    return out


def save_run(folder, table, status="ok", reason="", kpis=None):
    """A run folder as a campaign writes it (kpis.json, scenario.toml of the UR5, timeseries.csv)."""
    import json

    folder.mkdir(parents=True)
    (folder / "kpis.json").write_text(json.dumps({"status": status, "reason": reason, "kpis": kpis or {},
                                                  "steps": len(table["time"]) - 1}))
    (folder / "scenario.toml").write_text('[plant]\nmodel = "ur5"\n')
    columns = list(table)
    rows = np.column_stack([table[c] for c in columns])
    (folder / "timeseries.csv").write_text(",".join(columns) + "\n" + "\n".join(
        ",".join(repr(float(v)) for v in row) for row in rows) + "\n")
    return folder

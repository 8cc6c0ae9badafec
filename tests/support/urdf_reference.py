"""Pinocchio's reading of a URDF, the independent model the tests compare chain tables against.

Pinocchio loads the same file (pin.buildModelFromUrdf) and locks, with
pin.buildReducedModel, every joint that is not one of the table's at its locked value or 0:
the reduced model is then the serial chain the table describes, its world frame the root
link's (the tables' base). Pinocchio and example-robot-data are test-only; a test needing
them skips, saying which is missing.
"""

import math

import numpy as np
import pytest

from plant_fmu import chain_table, spatial
from plant_fmu import quaternion as qt


def rel(a, b, floor=1e-8):
    """max |a - b| / max(max |b|, floor): the error relative to the reference's size."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), floor))


class Reference:
    """Pinocchio's reduced model of a URDF for a chain table: its joints, in the table's order, and the
    tool frame; `q_of` maps the table's joint positions to Pinocchio's configuration."""

    def __init__(self, path, table, locked=None):
        pin = self.pin = pytest.importorskip("pinocchio")
        full = pin.buildModelFromUrdf(str(path))
        locked = dict(locked or {})
        names = chain_table.joint_names(table)
        q_ref = pin.neutral(full)
        lock_ids = []
        for jid in range(1, full.njoints):
            name = full.names[jid]
            if name in names:
                continue
            lock_ids.append(jid)
            _set(full, q_ref, jid, locked.get(name, 0.0))
        self.model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
        self.data = self.model.createData()
        assert tuple(self.model.names[1:]) == names, (tuple(self.model.names[1:]), names)
        self.frame = self.model.getFrameId(table["tool"]["name"], pin.BODY)
        assert self.frame < len(self.model.frames), table["tool"]["name"]

    def q_of(self, theta):
        q = self.pin.neutral(self.model)
        for k, value in enumerate(theta):
            _set(self.model, q, k + 1, value)
        return q


def _set(model, q, jid, value):
    i, nq = model.idx_qs[jid], model.nqs[jid]
    if nq == 1:
        q[i] = value
    elif nq == 2:  # a continuous joint: (cos, sin)
        q[i], q[i + 1] = math.cos(value), math.sin(value)
    else:
        raise AssertionError("joint %s has nq = %d" % (model.names[jid], nq))


def random_state(rng, table):
    """(theta, w, tau): positions within the limits (+-pi rad or +-0.5 m where unlimited, +-pi at most),
    rates up to 2 rad/s (0.5 m/s) and torques up to the effort limit (50 where none)."""
    theta, w, tau = [], [], []
    for j in table["joints"]:
        slides = j["type"] == "prismatic"
        span = 0.5 if slides else math.pi
        lo = -span if j["lower"] is None else max(j["lower"], -span)
        hi = span if j["upper"] is None else min(j["upper"], span)
        theta.append(rng.uniform(lo, hi))
        w.append(rng.uniform(-0.5, 0.5) if slides else rng.uniform(-2.0, 2.0))
        limit = j["effort"] or 50.0
        tau.append(rng.uniform(-limit, limit))
    return np.array(theta), np.array(w), np.array(tau)


def worst_errors(path, table, states, seed, locked=None, chain=None, jdot=False):
    """The worst relative errors, over `states` seeded random states, of the table's chain against
    Pinocchio: M (crba), C w + G (rnea at qdd = 0), qdd (aba), the tool pose (position and rotation
    matrix), the LOCAL_WORLD_ALIGNED frame Jacobian (Pinocchio's rows are (linear; angular), ours too)
    and, with jdot, Jdot w (the frame's classical acceleration at qdd = 0, g = 0)."""
    ref = Reference(path, table, locked)
    pin, model, data, fid = ref.pin, ref.model, ref.data, ref.frame
    chain = chain or chain_table.chain(table)
    rng = np.random.default_rng(seed)
    worst = dict(M=0.0, bias=0.0, fd=0.0, p=0.0, R=0.0, J=0.0)
    if jdot:
        worst["jdot_w"] = 0.0
    zero = np.zeros(model.nv)
    for _ in range(states):
        theta, w, tau = random_state(rng, table)
        q = ref.q_of(theta)
        got = spatial.forward(chain, theta, w)
        m, b = got.model_terms()
        m_ref = pin.crba(model, data, q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        worst["M"] = max(worst["M"], rel(m, m_ref))
        worst["bias"] = max(worst["bias"], rel(b, pin.rnea(model, data, q, w, zero)))
        worst["fd"] = max(worst["fd"], rel(spatial.forward_dynamics(chain, theta, w, tau), pin.aba(model, data, q, w, tau)))
        pin.framesForwardKinematics(model, data, q)
        worst["p"] = max(worst["p"], rel(got.p, data.oMf[fid].translation, 1e-3))
        worst["R"] = max(worst["R"], rel(qt.to_matrix(got.quat), data.oMf[fid].rotation))
        jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        worst["J"] = max(worst["J"], rel(got.jacobian(), jac))
        if jdot:
            gravity = model.gravity.linear.copy()
            pin.forwardKinematics(model, data, q, w, zero)
            pin.updateFramePlacements(model, data)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            model.gravity.linear = gravity
            worst["jdot_w"] = max(worst["jdot_w"], rel(got.jdot_w(), np.concatenate([acc.linear, acc.angular])))
    return worst

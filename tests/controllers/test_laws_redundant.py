"""The redundant RV-SMC (controller_fmus.laws_spatial.rv_smc_redundant) as a plain function, against
docs/models.md ("The redundant RV-SMC"), on the 7-joint test arm (tests/support/chain_tables.py) and
checked with numpy's pseudo-inverse: pseudo_solve is J+ b while well conditioned and damped least squares
near a singularity; with the exact model the tool's surfaces move as sigma' = -k sgn(sigma) (central
differences along the motion) while the self-motion's acceleration is N qdd = -d_null N w."""

import math
import random

import numpy as np

from controller_fmus import laws
from controller_fmus import laws_spatial as ls
from controller_fmus.arm_smc import D_NULL
from controller_fmus.pose_references import PoseReference
from plant_fmu import chain_table, spatial
from plant_fmu import quaternion as qt
from support import chain_tables

RV_GAINS = (0.05, 0.5, 0.05, 0.5, 0.005, 0.005, 0.1)
POSE7 = (0.3, 0.2, -1.2, 1.4, -1.7, -1.5708, 0.4)


def _vec(rnd, scale):
    return tuple(rnd.uniform(-scale, scale) for _ in range(3))


def test_pseudo_solve_is_the_pseudo_inverse_and_damped_near_singular():
    rnd = random.Random(11)
    for _ in range(100):
        a = np.array([[rnd.uniform(-1.0, 1.0) for _ in range(7)] for _ in range(6)])
        b = [rnd.uniform(-1.0, 1.0) for _ in range(6)]
        sv = np.linalg.svd(a, compute_uv=False)
        x, guarded = ls.pseudo_solve(tuple(map(tuple, a.tolist())), b)
        assert guarded == (sv[-1] / sv[0] < laws.RHO_MIN)
        if not guarded:
            assert np.allclose(x, np.linalg.pinv(a) @ b, rtol=1e-9, atol=1e-10)
    u, _, vt = np.linalg.svd(np.array([[rnd.uniform(-1.0, 1.0) for _ in range(7)] for _ in range(6)]))
    for smin in (1e-3, 1e-8, 0.0):
        a = u @ np.diag([2.0, 1.5, 1.0, 0.8, 0.5, smin]) @ vt[:6]
        b = u[:, -1]
        x, guarded = ls.pseudo_solve(tuple(map(tuple, a.tolist())), b.tolist())
        mu2 = (laws.RHO_MIN * 2.0) ** 2 - smin ** 2
        assert guarded
        assert np.allclose(x, a.T @ np.linalg.solve(a @ a.T + mu2 * np.eye(6), b), rtol=1e-8, atol=1e-10)


def _sigma(chain, q, w, ref, s, lam_p, lam_o):
    p, tool = spatial.tcp_pose(chain, q)
    return ls.surfaces(lam_p, lam_o, 0.1, p, tool, spatial.jacobian(chain, q), w, ref, s)[0:2]


def test_with_the_exact_model_the_task_slides_and_the_self_motion_decays_at_d_null():
    chain = chain_table.chain(chain_tables.seven())
    rnd = random.Random(12)
    lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta = RV_GAINS
    for case in range(6):
        q = tuple(a + rnd.uniform(-0.3, 0.3) for a in POSE7)
        w = tuple(rnd.uniform(-1.0, 1.0) for _ in range(7))
        p, tool = spatial.tcp_pose(chain, q)
        ref = PoseReference(qt.add(p, _vec(rnd, 0.05)), _vec(rnd, 0.3), _vec(rnd, 1.0),
                            qt.mul(qt.exp(_vec(rnd, 0.5)), tool), _vec(rnd, 0.5), _vec(rnd, 1.0))
        d_null = (D_NULL, 0.0, 3.0)[case % 3]
        gains = (RV_GAINS if case % 2 else (lam_p, k_p, lam_o, k_o, 0.0, 0.0, delta)) + (d_null,)
        tau, s, _, flags = ls.rv_smc_redundant(chain, gains, q, w, ref, None)
        assert flags == 0
        qdd = spatial.forward_dynamics(chain, q, w, tau)
        jac = np.array(spatial.jacobian(chain, q))
        null = np.eye(7) - np.linalg.pinv(jac) @ jac
        assert np.allclose(null @ qdd, -d_null * (null @ w), atol=1e-8)
        dt = 1e-5

        def along(sign):
            qq = tuple(a + sign * dt * b + 0.5 * dt * dt * c for a, b, c in zip(q, w, qdd))
            ww = tuple(b + sign * dt * c for b, c in zip(w, qdd))
            rq = qt.mul(qt.exp(qt.scale(sign * dt, ref.w)), ref.q)
            rr = PoseReference(qt.add(ref.p, qt.scale(sign * dt, ref.v)), qt.add(ref.v, qt.scale(sign * dt, ref.a)),
                               ref.a, rq, qt.add(ref.w, qt.scale(sign * dt, ref.aw)), ref.aw)
            return _sigma(chain, qq, ww, rr, s, lam_p, lam_o)
        (sp1, so1), (sp0, so0) = along(1.0), along(-1.0)
        sp, so = _sigma(chain, q, w, ref, s, lam_p, lam_o)
        rate = [(a - b) / (2 * dt) for a, b in zip(sp1 + so1, sp0 + so0)]
        expected = [-k_p * laws.sgn(v, gains[4]) for v in sp] + [-k_o * laws.sgn(v, gains[5]) for v in so]
        assert np.allclose(rate, expected, atol=1e-6)


def test_the_redundant_law_is_finite_and_flagged_at_a_singular_pose():
    chain = chain_table.chain(chain_tables.seven())
    # the elbow stretched and the UR5's wrist singularity (its theta5 = 0, joint 6 here): the shoulder roll
    # does not make up for both
    q = (0.3, 0.0, -1.2, 0.0, -1.7, 0.0, 0.4)
    p, tool = spatial.tcp_pose(chain, q)
    ref = PoseReference(qt.add(p, (0.02, 0.0, 0.0)), (0.0,) * 3, (0.0,) * 3, tool, (0.0,) * 3, (0.0,) * 3)
    tau, _, _, flags = ls.rv_smc_redundant(chain, RV_GAINS + (D_NULL,), q, (0.1,) * 7, ref, None)
    assert all(math.isfinite(v) for v in tau)
    sv = np.linalg.svd(np.array(spatial.jacobian(chain, q)), compute_uv=False)
    assert sv[-1] / sv[0] < laws.RHO_MIN and flags == laws.GUARD_JACOBIAN

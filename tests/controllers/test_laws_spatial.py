"""The spatial sliding-mode laws (controller_fmus.laws_spatial) as plain functions, against
docs/models.md ("The quaternion CV-SMC", "The 6-joint RV-SMC").

On random model terms: q and -q (and q_d and -q_d) give the same torque, exactly; the
orientation sign's hysteresis on a noisy eta; the surface's attitude dynamics integrated
from random starts (|v| decays at the derived rate, the shorter way round); the guarded
inverse against numpy. On the UR5 model (plant_fmu.spatial): the RV-SMC's sliding
dynamics with an exact model, sigma' = -k sgn(sigma) by finite differences along the
motion; the CV-SMC's torque is J^T f + G. The PoseReference groups SPATIAL_SIGNALS in their order.
"""

import math
import random

import numpy as np
import pytest

from controller_fmus import laws, laws_spatial as ls
from controller_fmus.pose_references import LAYOUT, SPATIAL_SIGNALS, PoseReference
from plant_fmu import quaternion as qt
from plant_fmu import spatial, ur5_model
from support import rotations

UR5 = ur5_model.UR5
QUAT_GAINS = (0.03, 400.0, 0.03, 20.0, 0.006, 0.05, 0.1)
RV_GAINS = (0.05, 0.5, 0.05, 0.5, 0.005, 0.005, 0.1)
# away from the UR5's singularities: elbow bent, wrist 5 at -pi/2, wrist off joint 1's axis
POSE = (0.3, -1.2, 1.4, -1.7, -1.5708, 0.4)


def _unit(rnd):
    return qt.normalize(tuple(rnd.gauss(0.0, 1.0) for _ in range(4)))


def _vec(rnd, scale=1.0):
    return tuple(rnd.uniform(-scale, scale) for _ in range(3))


def _direction(v):
    return qt.scale(1.0 / qt.norm(v), v)


def _reference(rnd, q_d=None):
    """A random pose reference."""
    return PoseReference(_vec(rnd, 0.6), _vec(rnd, 0.5), _vec(rnd, 2.0), q_d or _unit(rnd),
                         _vec(rnd, 1.0), _vec(rnd, 3.0))


def _terms(rnd, n=6):
    jac = tuple(tuple(rnd.uniform(-1.0, 1.0) for _ in range(n)) for _ in range(6))
    a = np.array([[rnd.uniform(-1.0, 1.0) for _ in range(n)] for _ in range(n)])
    mass = tuple(map(tuple, (a @ a.T + n * np.eye(n)).tolist()))
    return dict(p=_vec(rnd, 0.8), jac=jac, grav=_vec(rnd, 50.0) + _vec(rnd, 5.0), w=_vec(rnd, 2.0) + _vec(rnd, 2.0),
                jdot_w=_vec(rnd, 3.0) + _vec(rnd, 3.0), mass=mass, bias=_vec(rnd, 40.0) + _vec(rnd, 4.0))


def _neg(q):
    return tuple(-c for c in q)


def _both_laws(t, q, ref, s):
    cv = ls.quat_smc_terms(QUAT_GAINS, t["p"], q, t["jac"], t["grav"], t["w"], ref, s)
    rv = ls.rv_smc6_terms(RV_GAINS, t["p"], q, t["jac"], t["jdot_w"], t["mass"], t["bias"], t["w"], ref, s)
    return cv, rv


def test_q_and_minus_q_give_the_same_torque_exactly():
    rnd = random.Random(1)
    for case in range(300):
        t = _terms(rnd)
        q, ref = _unit(rnd), _reference(rnd)
        if case % 3 == 0:      # eta = 0 exactly: q_d = 1 and q a pure quaternion
            q, ref = (0.0,) + q[1:], ref._replace(q=rotations.IDENTITY)
        flipped_ref = ref._replace(q=_neg(ref.q))
        for s in (None, 1.0, -1.0):
            base = _both_laws(t, q, ref, s)
            for q2, ref2, s2 in ((_neg(q), ref, s), (q, flipped_ref, s), (_neg(q), flipped_ref, s)):
                # -q turns the sign a carried s was set for: the mirrored state carries -s
                mirrored = s if (q2 == q) == (ref2 == ref) or s is None else -s
                for (tau, s_out, diag, _), (tau2, s_out2, diag2, _) in zip(base, _both_laws(t, q2, ref2, mirrored)):
                    assert tau == tau2
                    assert diag[:4] == diag2[:4]
                    assert s_out2 == (s_out if (q2 == q) == (ref2 == ref) else -s_out)


def test_the_hysteresis_keeps_s_from_chattering_in_noise_about_eta_0():
    rnd = random.Random(2)
    t = _terms(rnd)
    axis = _direction(_vec(rnd))
    # eta drifts from 0.3 to -0.3 through 0 under noise bounded by 0.06: one true crossing
    etas = [0.3 - 0.6 * k / 2000 + max(-0.06, min(0.06, rnd.gauss(0.0, 0.03))) for k in range(2000)]
    switches = {}
    for delta in (0.1, 0.0):
        gains = QUAT_GAINS[:6] + (delta,)
        s, count = None, 0
        for eta in etas:
            r = math.sqrt(1.0 - eta * eta)
            q = (eta, r * axis[0], r * axis[1], r * axis[2])
            ref = PoseReference.of((0.0,) * 9 + rotations.IDENTITY + (0.0,) * 6)
            _, s_new, diag, _ = ls.quat_smc_terms(gains, t["p"], q, t["jac"], t["grav"], t["w"], ref, s)
            assert diag[5] == s_new
            count += s is not None and s_new != s
            s = s_new
        switches[delta] = count
    assert switches[0.1] == 1
    assert switches[0.0] > 100


def test_hysteresis_sign_initialises_from_eta_and_switches_past_delta():
    assert ls.hysteresis_sign(0.05, (0.0, 0.0, 1.0), None, 0.1) == 1.0
    assert ls.hysteresis_sign(-0.05, (0.0, 0.0, 1.0), None, 0.1) == -1.0
    assert ls.hysteresis_sign(0.0, (0.0, -0.3, 1.0), None, 0.1) == -1.0
    assert ls.hysteresis_sign(-0.0, (0.0, 0.0, 0.0), None, 0.1) == 1.0
    assert ls.hysteresis_sign(-0.09, (1.0, 0.0, 0.0), 1.0, 0.1) == 1.0
    assert ls.hysteresis_sign(-0.11, (1.0, 0.0, 0.0), 1.0, 0.1) == -1.0
    assert ls.hysteresis_sign(0.11, (1.0, 0.0, 0.0), -1.0, 0.1) == 1.0


def _attitude_run(q0, q_d0, omega_d, lam, steps=4000, h=1e-3):
    """Integrate q' = omega q / 2 and q_d' = omega_d q_d / 2 (RK4 on both quaternions) with omega
    on the surface sigma_o = lam (omega - omega_d) + s v = 0; returns s and the (eta, |v|, q) samples."""
    eta, v = ls.orientation_error(q0, q_d0)
    s = ls.hysteresis_sign(eta, v, None, 0.1)

    def rates(x):
        q, q_d = x[:4], x[4:]
        omega = qt.sub(omega_d, qt.scale(s / lam, ls.orientation_error(q, q_d)[1]))
        return tuple(0.5 * c for c in qt.mul((0.0,) + omega, q) + qt.mul((0.0,) + omega_d, q_d))

    def shift(x, k, c):
        return tuple(a + c * b for a, b in zip(x, k))
    x, out = q0 + q_d0, []
    for _ in range(steps):
        eta, v = ls.orientation_error(x[:4], x[4:])
        out.append((eta, qt.norm(v), x[:4]))
        k1 = rates(x)
        k2 = rates(shift(x, k1, 0.5 * h))
        k3 = rates(shift(x, k2, 0.5 * h))
        k4 = rates(shift(x, k3, h))
        x = tuple(a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4))
    return s, out


def test_on_the_surface_v_decays_at_eta_s_over_2_lam_the_shorter_way():
    rnd = random.Random(3)
    lam = 0.1
    for case in range(12):
        q_d0 = _unit(rnd)
        angle = rnd.uniform(0.2, 2.0 * math.pi - 0.2)
        q0 = qt.mul(qt.from_axis_angle(_direction(_vec(rnd)), angle), q_d0)
        if case % 2:
            q0 = _neg(q0)
        omega_d = _vec(rnd, 2.0) if case % 3 else (0.0, 0.0, 0.0)
        s, out = _attitude_run(q0, q_d0, omega_d, lam)
        etas, vs = [o[0] for o in out], [o[1] for o in out]
        assert all(b <= a * (1 + 1e-12) for a, b in zip(vs, vs[1:]))          # |v| monotone
        assert etas[-1] * s > 1.0 - 1e-6                                       # eta -> s
        for k in range(100, 3000, 700):                                        # d|v|/dt = -eta s |v| / (2 lam)
            rate = (vs[k + 1] - vs[k - 1]) / 2e-3
            assert rate == pytest.approx(-etas[k] * s * vs[k] / (2.0 * lam), rel=1e-4)
        if omega_d == (0.0, 0.0, 0.0):    # the rotation taken: at most the shorter way, min(angle, 2 pi - angle)
            turned = max(2.0 * math.atan2(qt.norm(qt.mul(qt.conj(q0), o[2])[1:]), abs(qt.mul(qt.conj(q0), o[2])[0]))
                         for o in out)
            assert turned <= min(angle, 2.0 * math.pi - angle) + 1e-9


def test_quat_smc_torque_is_jt_f_plus_gravity():
    rnd = random.Random(4)
    for _ in range(50):
        t = _terms(rnd)
        q, ref = _unit(rnd), _reference(rnd)
        tau, s, diag, flags = ls.quat_smc_terms(QUAT_GAINS, t["p"], q, t["jac"], t["grav"], t["w"], ref, None)
        jac, w = np.array(t["jac"]), np.array(t["w"])
        lam_p, k_p, lam_o, k_o, eps_p, eps_o, _ = QUAT_GAINS
        sigma_p = np.array(t["p"]) - ref.p + lam_p * (jac[:3] @ w - ref.v)
        e = qt.mul(q, qt.conj(ref.q))
        sigma_o = lam_o * (jac[3:] @ w - ref.w) + np.sign(e[0]) * np.array(e[1:])
        f = np.concatenate([-k_p * sigma_p / max(np.linalg.norm(sigma_p), eps_p),
                            -k_o * sigma_o / max(np.linalg.norm(sigma_o), eps_o)])
        assert np.allclose(tau, jac.T @ f + t["grav"], rtol=1e-12, atol=1e-9)
        assert diag[0] == pytest.approx(np.linalg.norm(sigma_p), rel=1e-12)
        assert diag[1] == pytest.approx(np.linalg.norm(sigma_o), rel=1e-12)
        assert flags == 0


def test_guarded_solve_is_exact_when_well_conditioned_and_damped_near_singular():
    rnd = random.Random(5)
    for _ in range(100):
        a = np.array([[rnd.uniform(-1.0, 1.0) for _ in range(6)] for _ in range(6)])
        b = [rnd.uniform(-1.0, 1.0) for _ in range(6)]
        sv = np.linalg.svd(a, compute_uv=False)
        x, guarded = ls.guarded_solve(tuple(map(tuple, a.tolist())), b)
        assert guarded == (sv[-1] / sv[0] < laws.RHO_MIN)
        if not guarded:
            assert np.allclose(a @ x, b, atol=1e-10)
        assert np.allclose(ls.symmetric_eigenvalues((a @ a.T).tolist()), np.sort(sv ** 2), rtol=1e-10, atol=1e-12)
    u, _, vt = np.linalg.svd(np.array([[rnd.uniform(-1.0, 1.0) for _ in range(6)] for _ in range(6)]))
    for smin in (1e-3, 1e-8, 0.0):
        sv = np.array([2.0, 1.5, 1.0, 0.8, 0.5, smin])
        a = u @ np.diag(sv) @ vt
        b = u[:, -1]                      # along the weak direction
        x, guarded = ls.guarded_solve(tuple(map(tuple, a.tolist())), b.tolist())
        assert guarded
        s02 = (laws.RHO_MIN * 2.0) ** 2
        mu2 = s02 - smin ** 2
        expected = a.T @ np.linalg.solve(a @ a.T + mu2 * np.eye(6), b)
        assert np.allclose(x, expected, rtol=1e-8, atol=1e-10)
        assert np.linalg.norm(x) <= smin / s02 + 1e-9 if smin else np.linalg.norm(x) < 1e-6


def test_reach_flag_for_a_point_beyond_the_arm():
    shoulder, radius = ls.reach(UR5)
    rnd = random.Random(6)
    for _ in range(200):            # every pose's tool point lies within the reach
        p, _ = spatial.tcp_pose(UR5, tuple(rnd.uniform(-math.pi, math.pi) for _ in range(6)))
        assert qt.norm(qt.sub(p, shoulder)) <= radius
        assert ls.reach_flag(UR5, p) == 0
    assert ls.reach_flag(UR5, qt.add(shoulder, (radius * 1.01, 0.0, 0.0))) == laws.GUARD_REACH


def _sigma(chain, q, w, ref, s, lam_p, lam_o):
    p, tool = spatial.tcp_pose(chain, q)
    return ls.surfaces(lam_p, lam_o, 0.1, p, tool, spatial.jacobian(chain, q), w, ref, s)[0:2]


def test_rv_smc6_with_the_exact_model_gives_sigma_rate_minus_k_sgn_sigma():
    rnd = random.Random(7)
    lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta = RV_GAINS
    for case in range(8):
        q = tuple(a + rnd.uniform(-0.3, 0.3) for a in POSE)
        w = tuple(rnd.uniform(-1.0, 1.0) for _ in range(6))
        p, tool = spatial.tcp_pose(UR5, q)
        q_d = qt.mul(qt.exp(_vec(rnd, 0.5)), tool)
        ref = PoseReference(qt.add(p, _vec(rnd, 0.05)), _vec(rnd, 0.3), _vec(rnd, 1.0), q_d, _vec(rnd, 0.5),
                            _vec(rnd, 1.0))
        gains = RV_GAINS if case % 2 else (lam_p, k_p, lam_o, k_o, 0.0, 0.0, delta)
        tau, s, _, flags = ls.rv_smc6(UR5, gains, q, w, ref, None)
        assert flags == 0
        qdd = spatial.forward_dynamics(UR5, q, w, tau)
        dt = 1e-5

        def along(sign):   # the state and reference a time sign * dt on
            qq = tuple(a + sign * dt * b + 0.5 * dt * dt * c for a, b, c in zip(q, w, qdd))
            ww = tuple(b + sign * dt * c for b, c in zip(w, qdd))
            rq = qt.mul(qt.exp(qt.scale(sign * dt, ref.w)), ref.q)
            rr = PoseReference(qt.add(ref.p, qt.scale(sign * dt, ref.v)), qt.add(ref.v, qt.scale(sign * dt, ref.a)),
                               ref.a, rq, qt.add(ref.w, qt.scale(sign * dt, ref.aw)), ref.aw)
            return _sigma(UR5, qq, ww, rr, s, lam_p, lam_o)
        (sp1, so1), (sp0, so0) = along(1.0), along(-1.0)
        sp, so = _sigma(UR5, q, w, ref, s, lam_p, lam_o)
        rate = [(a - b) / (2 * dt) for a, b in zip(sp1 + so1, sp0 + so0)]
        expected = [-k_p * laws.sgn(v, gains[4]) for v in sp] + [-k_o * laws.sgn(v, gains[5]) for v in so]
        assert np.allclose(rate, expected, atol=1e-6)       # central differences: ~4e-9


def test_the_pose_reference_groups_the_signals_in_their_order():
    names = tuple(name for name, _, _ in SPATIAL_SIGNALS)
    ref = PoseReference.of(names)
    assert ref._fields == tuple(field for field, _ in LAYOUT)
    assert ref.values() == names
    assert ref.p == ("x_ref", "y_ref", "z_ref") and ref.q == ("qw_ref", "qx_ref", "qy_ref", "qz_ref")
    for field in ("v", "a", "w", "aw"):
        assert getattr(ref, field) == tuple("%s%s_ref" % (field, c) for c in "xyz")

"""Implicit (backward-Euler) sliding modes: the switching value, the delay prediction, the bounded step.

docs/models.md, "Implicit sliding modes". Plain Python (math) like laws.py. Both sliding-mode
laws' surfaces, 2 or 3 joints, obey sigma' = D + R tau with the nominal drift
D = Psi - lam J M^-1 (C w + G) and R = lam J M^-1 (2 x n, here "rows"): the delay prediction
(`delay_ahead`) and the step within the torque bound (`box_step`) work on that form.

A sign law sampled every h with the torque held rattles in a band of order k h about its
surface; the implicit law solves, each sample, for the switching value that lands the
predicted next sample of sigma on the surface if it can, and saturates otherwise. The
RV-SMC's implicit law is sgn with eps = h k on the predicted sigma (the laws' offset o1, o2).
"""

import itertools
import math

from plant_fmu import physics

from .laws import cv_smc, joint_reference

__all__ = ["DISCRETIZATIONS", "SATURATIONS", "solve_disk", "delay_push", "delay_ahead", "implicit_switch",
           "cartesian_surface", "joint_surface", "cv_smc_implicit", "box_step"]

DISCRETIZATIONS = ("explicit", "implicit")
SATURATIONS = ("clip", "bounded")


def _eigen(a11, a12, a22):
    """(l_max, l_min, c, s) of the symmetric 2 x 2 [[a11, a12], [a12, a22]]: A = Q diag(l) Q^T,
    Q = [[c, -s], [s, c]]; l_min from the determinant (no cancellation at large condition numbers)."""
    half = 0.5 * (a11 - a22)
    root = math.hypot(half, a12)
    lmax = 0.5 * (a11 + a22) + root
    lmin = (a11 * a22 - a12 * a12) / lmax
    # the eigenvector of l_max from the better-conditioned of A - l_max I's two rows
    v1, v2 = (a12, lmax - a11) if abs(lmax - a11) >= abs(lmax - a22) else (lmax - a22, a12)
    norm = math.hypot(v1, v2)
    if norm == 0.0:                  # A = a I
        return lmax, lmin, 1.0, 0.0
    return lmax, lmin, v1 / norm, v2 / norm


def solve_disk(a11, a12, a22, s1, s2):
    """u = (u1, u2) and mu = |x| >= 0 solving x = st - A u, u in Sgn(x), for A SPD.

    docs/models.md, "Implicit sliding modes": if |A^-1 st| <= 1, u = A^-1 st (x = 0);
    otherwise u = (A + mu I)^-1 st with the unique mu > 0 where |u| = 1, found by
    safeguarded Newton on 1/|u(mu)| - 1 (increasing and concave) in the bracket
    [max(|st| - l_max, 0), |st| - l_min].
    """
    lmax, lmin, c, s = _eigen(a11, a12, a22)
    b1, b2 = c * s1 + s * s2, c * s2 - s * s1          # Q^T st
    if math.hypot(b1 / lmax, b2 / lmin) <= 1.0:
        y1, y2 = b1 / lmax, b2 / lmin
        return c * y1 - s * y2, s * y1 + c * y2, 0.0
    norm = math.hypot(s1, s2)
    lo, hi = max(norm - lmax, 0.0), norm - lmin
    mu = lo
    for _ in range(100):
        p1, p2 = b1 / (lmax + mu), b2 / (lmin + mu)
        size = math.hypot(p1, p2)
        g = 1.0 / size - 1.0
        if g < 0.0:
            lo = mu
        else:
            hi = mu
        # d|u|/dmu = -(p1^2 / (l1 + mu) + p2^2 / (l2 + mu)) / |u|; g' = -|u|' / |u|^2 > 0
        slope = (p1 * p1 / (lmax + mu) + p2 * p2 / (lmin + mu)) / (size * size * size)
        new = mu - g / slope if slope > 0.0 else hi
        if not lo <= new <= hi:
            new = 0.5 * (lo + hi)
        if new == mu or hi - lo <= 4e-16 * hi:
            break
        mu = new
    y1, y2 = b1 / (lmax + mu), b2 / (lmin + mu)
    size = math.hypot(y1, y2)
    y1, y2 = y1 / size, y2 / size                       # |u| = 1 to round-off
    return c * y1 - s * y2, s * y1 + c * y2, mu


def delay_push(sent, tau):
    """The torques already sent, oldest first, after sending tau: a line of fixed length."""
    return sent[1:] + (tau,) if sent else sent


def delay_ahead(h, drift, rows, sent):
    """sigma's nominal change [m or rad] over the d = len(sent) samples before the torque computed now acts.

    docs/models.md, "Implicit sliding modes", "Delay": d h D_k + h R_k sum(tau_sent), D the drift (a 2-vector),
    R = lam J M^-1 (rows: 2 n-tuples), sent the torques sent after the controller's limit (n-tuples).
    """
    d = len(sent)
    total = [sum(col) for col in zip(*sent)]
    return tuple(h * (d * di + sum(r * t for r, t in zip(row, total))) for di, row in zip(drift, rows))


def implicit_switch(lam1, lam2, lam3, st, hk):
    """The implicit switching value (u1, u2) from Lam = [[lam1, lam2], [lam2, lam3]] (sigma' = D - k Lam u),
    the predicted sigma st before the switching term (a 2-vector) and h k.

    docs/models.md, "Implicit sliding modes": x = st - A u, u in Sgn(x), A = h k Lam.
    """
    a11, a12, a22 = hk * lam1, hk * lam2, hk * lam3
    st1, st2 = st
    if not a11 * a22 - a12 * a12 > 0.0:          # h k = 0 (initialization): the explicit unit vector
        size = math.hypot(st1, st2)
        return (st1 / size, st2 / size) if size > 0.0 else (0.0, 0.0)
    u1, u2, _ = solve_disk(a11, a12, a22, st1, st2)
    return u1, u2


def _task_terms(p, theta1, theta2, omega1, omega2):
    """(xi1, xi2, zeta, (j11, j12, j21, j22), X = M^-1 J^T as (x11, x21, x12, x22), (n1, n2) = C w + G)."""
    xi1, xi2, zt = physics.xi_zeta(p, theta1, theta2, omega1, omega2)
    j11, j12, j21, j22 = xi1.real, xi2.real, xi1.imag, xi2.imag
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    det = m11 * m22 - m12 * m12
    # X = M^-1 J^T (columns x1, x2)
    x11, x21 = (m22 * j11 - m12 * j12) / det, (m11 * j12 - m12 * j11) / det
    x12, x22 = (m22 * j21 - m12 * j22) / det, (m11 * j22 - m12 * j21) / det
    return xi1, xi2, zt, (j11, j12, j21, j22), (x11, x21, x12, x22), (n1, n2)


def cartesian_surface(p, lam, theta1, theta2, omega1, omega2, vx_d, vy_d, ax_d, ay_d):
    """(D, R) of the TCP surface sigma = e + lam edot (both laws' Cartesian sigma): sigma' = D + R tau.

    docs/models.md, "Implicit sliding modes": D = Psi - lam J M^-1 (C w + G) [m/s],
    Psi = (pdot - pdot_d) + lam (Jdot w - pdd_d); R = lam J M^-1 [m/(N.m.s)], two rows.
    """
    xi1, xi2, zt, (j11, j12, j21, j22), (x11, x21, x12, x22), (n1, n2) = _task_terms(p, theta1, theta2,
                                                                                    omega1, omega2)
    psi1 = (j11 * omega1 + j12 * omega2 - vx_d) + lam * (zt.real - ax_d)
    psi2 = (j21 * omega1 + j22 * omega2 - vy_d) + lam * (zt.imag - ay_d)
    return ((psi1 - lam * (x11 * n1 + x21 * n2), psi2 - lam * (x12 * n1 + x22 * n2)),
            ((lam * x11, lam * x21), (lam * x12, lam * x22)))


def joint_surface(p, lam, theta1, theta2, omega1, omega2, x_d, y_d, vx_d, vy_d, ax_d, ay_d):
    """(D, R) of the joint surface sigma = (q - q_d) + lam (w - qd_d) (laws.rv_smc_joint): sigma' = D + R tau.

    docs/models.md, "Implicit sliding modes": J = I, D = (w - qd_d) - lam qdd_d - lam M^-1 (C w + G) [rad/s],
    R = lam M^-1.
    """
    _, _, qd1, qd2, qdd1, qdd2, _ = joint_reference(p, x_d, y_d, vx_d, vy_d, ax_d, ay_d)
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    det = m11 * m22 - m12 * m12
    r11, r12, r22 = lam * m22 / det, -lam * m12 / det, lam * m11 / det
    return (((omega1 - qd1) - lam * qdd1 - (r11 * n1 + r12 * n2), (omega2 - qd2) - lam * qdd2 - (r12 * n1 + r22 * n2)),
            ((r11, r12), (r12, r22)))


def cv_smc_implicit(p, lam, k, equivalent, h, sent, theta1, theta2, omega1, omega2, z_d, zdot_d, zddot_d,
                    ahead=False):
    """The 2-link CV-SMC with the implicit switching value. Returns (tau1, tau2 [N.m], sigma, flags, step).

    h [s]: the controller's step (0: the explicit law, u = sigma / |sigma|); sent: the torques already
    sent after the controller's limit and not yet acting (the delay line, oldest first).
    docs/models.md, "Implicit sliding modes": tau = [tau_eq] - k J^T u. step: None, or with `ahead`
    (s, B) for box_step: the nominal sigma where this torque acts, before it, and B = h lam J M^-1.
    """
    t1, t2, sigma, flags = cv_smc(p, lam, 0.0, 0.0, equivalent, theta1, theta2, omega1, omega2,
                                  z_d, zdot_d, zddot_d)
    xi1, xi2, zt, (j11, j12, j21, j22), (x11, x21, x12, x22), (n1, n2) = _task_terms(p, theta1, theta2,
                                                                                    omega1, omega2)
    # Lam = lam J X
    lam1 = lam * (j11 * x11 + j12 * x21)
    lam2 = lam * (j11 * x12 + j12 * x22)
    lam3 = lam * (j21 * x12 + j22 * x22)
    if not equivalent or sent or ahead:
        # D = Psi - lam J M^-1 (C w + G), Psi = (zdot - zdot_d) + lam (zeta - zddot_d); J M^-1 = X^T
        psi = (xi1 * omega1 + xi2 * omega2 - zdot_d) + lam * (zt - zddot_d)
        drift = (psi.real - lam * (x11 * n1 + x21 * n2), psi.imag - lam * (x12 * n1 + x22 * n2))
    # tau_eq cancels the nominal drift: the equivalent law's step sees none
    st1, st2 = (sigma.real, sigma.imag) if equivalent else (sigma.real + h * drift[0], sigma.imag + h * drift[1])
    rows = ((lam * x11, lam * x21), (lam * x12, lam * x22))
    a1 = a2 = 0.0
    if sent:
        a1, a2 = delay_ahead(h, drift, rows, sent)
        st1, st2 = st1 + a1, st2 + a2
    u = implicit_switch(lam1, lam2, lam3, (st1, st2), h * k)
    step = None
    if ahead:
        step = ((sigma.real + h * drift[0] + a1, sigma.imag + h * drift[1] + a2),
                tuple(tuple(h * r for r in row) for row in rows))
    # tau = -k J^T u
    return t1 - k * (j11 * u[0] + j21 * u[1]), t2 - k * (j12 * u[0] + j22 * u[1]), sigma, flags, step


def _residual(s, rows, tau):
    """|s + B tau|^2."""
    return sum((si + sum(b * t for b, t in zip(row, tau))) ** 2 for si, row in zip(s, rows))


def _face_minimum(s, rows, tmax, pattern):
    """The minimiser of |s + B tau| on the box face `pattern` (per joint +-tmax, or None: free), or None
    where it leaves the face or the face's system is singular (a lower face then holds a minimiser)."""
    free = [i for i, v in enumerate(pattern) if v is None]
    r = [si + sum(b * v for b, v in zip(row, pattern) if v is not None) for si, row in zip(s, rows)]
    tau = list(pattern)
    if len(free) == 1:
        c = [row[free[0]] for row in rows]
        cc = c[0] * c[0] + c[1] * c[1]
        if not cc > 0.0:
            return None
        tau[free[0]] = -(c[0] * r[0] + c[1] * r[1]) / cc      # the 1-D least-squares point
    elif len(free) == 2:
        (b11, b12), (b21, b22) = [(row[free[0]], row[free[1]]) for row in rows]
        det = b11 * b22 - b12 * b21
        if det == 0.0:
            return None
        tau[free[0]] = -(b22 * r[0] - b12 * r[1]) / det       # B_F t = -r, square
        tau[free[1]] = -(b11 * r[1] - b21 * r[0]) / det
    elif free:
        return None   # 3 free: a line of minimisers, which meets the box's faces where it meets the box
    slack = tmax * 1e-12
    if any(abs(tau[i]) > tmax + slack for i in free):
        return None
    return [min(max(v, -tmax), tmax) for v in tau]


def box_step(s, rows, tmax, tau_clip):
    """The torque [N.m] in the box |tau_i| <= tmax bringing s + B tau (the predicted sigma) nearest 0.

    docs/models.md, "Implicit sliding modes", "Within the bound": the minimum over the box is the best
    of the minima on its faces (vertices, edges, faces, the inside for 2 joints; 3^n candidates). B is
    2 x n (rows); for n = 3 the minimisers form a segment along B's null vector, and the one nearest
    tau_clip (the clipped torque) is taken.
    """
    best, best_f = None, math.inf
    for pattern in itertools.product((None, tmax, -tmax), repeat=len(tau_clip)):
        tau = _face_minimum(s, rows, tmax, pattern)
        if tau is not None:
            f = _residual(s, rows, tau)
            if f < best_f:
                best, best_f = tau, f
    if len(best) == 3:
        (a1, a2, a3), (b1, b2, b3) = rows
        v = (a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1)    # B v = 0
        vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
        if vv > 0.0:
            lo, hi = -math.inf, math.inf
            for ti, vi in zip(best, v):
                if vi != 0.0:
                    e1, e2 = (-tmax - ti) / vi, (tmax - ti) / vi
                    lo, hi = max(lo, min(e1, e2)), min(hi, max(e1, e2))
            t = sum(vi * (c - ti) for vi, c, ti in zip(v, tau_clip, best)) / vv
            t = min(max(t, lo), hi) if lo <= hi else 0.0
            best = [min(max(ti + t * vi, -tmax), tmax) for ti, vi in zip(best, v)]
    return tuple(best)

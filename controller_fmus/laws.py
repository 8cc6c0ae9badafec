"""The four control laws as pure functions of the sampled inputs.

Plain Python (math, cmath) like the rest of the FMU runtime. Every law takes
the controller's NOMINAL model `p` (physics.ArmParams, no friction), its
gains, the measured state (theta1, theta2 [rad], omega1, omega2 [rad/s]) and
the reference (TCP position [m], velocity [m/s], acceleration [m/s^2]), and
returns (tau1, tau2 [N.m], diagnostics..., flags). `flags` is 0, or a
bitwise OR of GUARD_JACOBIAN / GUARD_REACH telling which guard changed the
result (or, for GUARD_REACH, that the reference is unreachable); with
flags == 0 the result is exactly the formula of
docs/models.md, The 2-link controllers (and one section per law). Conventions (same section): joint
errors are plain differences, sign(0) = 0, gamma = 0 when sigma = 0.

Guards (docs/models.md, The 2-link controllers: Guards; the only places a law departs from its formula, each flagged):
- GUARD_JACOBIAN: J^-1 is replaced by damped least squares when the
  Jacobian's inverse condition number rho = s_min / s_max drops below
  RHO_MIN (about |theta2| < 3.7 deg stretched, 1.4 deg folded, for the
  thesis's arm); see jacobian_inverse.
- GUARD_REACH: a reference outside the reachable annulus is mapped by
  physics.inverse_kinematics with its arccos argument clamped (the nearest
  stretched or folded pose, pointing at the reference). The Cartesian laws
  that invert nothing (simplified CV-SMC, SFC) stay their formula but
  raise the flag too: the reference they chase cannot be reached.
"""

import math

from plant_fmu import physics

from .guards import GUARD_JACOBIAN, GUARD_REACH, RHO_MIN, sgn

__all__ = [
    "GUARD_JACOBIAN", "GUARD_REACH", "RHO_MIN",
    "reach_flag", "sgn", "jacobian_inverse", "joint_reference",
    "cv_smc", "rv_smc_cartesian", "rv_smc_joint", "pid", "sfc",
]


def reach_flag(p, x_d, y_d):
    """GUARD_REACH if (x_d, y_d) [m] lies outside the annulus the nominal arm reaches, else 0."""
    r2 = x_d * x_d + y_d * y_d
    lo, hi = physics.reach(p)
    return GUARD_REACH if (r2 > hi * hi or r2 < lo * lo) else 0


def jacobian_inverse(j11, j12, j21, j22):
    """J^-1 of a real 2x2 Jacobian [rad/m], guarded; returns (k11, k12, k21, k22, guarded).

    With rho = s_min / s_max >= RHO_MIN (singular values of J) this is the
    exact inverse. Below it, damped least squares J^T (J J^T + mu^2 I)^-1
    with the variable damping mu^2 = s0^2 - s_min^2, s0 = RHO_MIN s_max:
    continuous at the threshold (mu = 0 there), and the gain along the
    weak direction, s_min / s0^2, falls to 0 at the singularity instead of
    growing without bound. The damped matrix is finite for any J != 0
    (det(J J^T + mu^2 I) >= s0^2 s_max^2), and J has a column of norm l2 > 0.
    """
    det = j11 * j22 - j12 * j21
    fro2 = j11 * j11 + j12 * j12 + j21 * j21 + j22 * j22   # s_max^2 + s_min^2
    # Fast exact path: s_max^2 <= fro2, so |det| >= RHO_MIN fro2 implies rho >= RHO_MIN.
    if abs(det) >= RHO_MIN * fro2:
        return j22 / det, -j12 / det, -j21 / det, j11 / det, False
    smax2 = 0.5 * (fro2 + math.sqrt(max(fro2 * fro2 - 4.0 * det * det, 0.0)))
    smin2 = det * det / smax2
    s02 = RHO_MIN * RHO_MIN * smax2
    if smin2 >= s02:
        return j22 / det, -j12 / det, -j21 / det, j11 / det, False
    mu2 = s02 - smin2
    a11 = j11 * j11 + j12 * j12 + mu2     # J J^T + mu^2 I
    a12 = j11 * j21 + j12 * j22
    a22 = j21 * j21 + j22 * j22 + mu2
    da = a11 * a22 - a12 * a12
    # J^T (J J^T + mu^2 I)^-1, J^T = [[j11, j21], [j12, j22]]
    return ((j11 * a22 - j21 * a12) / da, (j21 * a11 - j11 * a12) / da,
            (j12 * a22 - j22 * a12) / da, (j22 * a11 - j12 * a12) / da, True)


def joint_reference(p, x_d, y_d, vx_d, vy_d, ax_d, ay_d, acceleration=True):
    """Joint-space reference from the TCP reference.

    Returns (q1_d, q2_d [rad], qd1_d, qd2_d [rad/s], qdd1_d, qdd2_d [rad/s^2], flags);
    with acceleration=False the last two are not computed and returned as 0.0.
    # docs/models.md, The joint-space reference: q_d = IK (elbow branch theta2 >= 0); qd_d = J(q_d)^-1 pdot_d,
    #               qdd_d = J(q_d)^-1 (pdd_d - Jdot(q_d, qd_d) qd_d)
    """
    q1, q2, clamped = physics.inverse_kinematics(p, x_d, y_d)
    (j11, j12), (j21, j22) = physics.jacobian(p, q1, q2)
    k11, k12, k21, k22, guarded = jacobian_inverse(j11, j12, j21, j22)
    flags = (GUARD_REACH if clamped else 0) | (GUARD_JACOBIAN if guarded else 0)
    qd1 = k11 * vx_d + k12 * vy_d
    qd2 = k21 * vx_d + k22 * vy_d
    if not acceleration:
        return q1, q2, qd1, qd2, 0.0, 0.0, flags
    jw = physics.zeta(p, q1, q2, qd1, qd2)   # Jdot(q_d, qd_d) qd_d = (Re zeta, Im zeta)
    r1, r2 = ax_d - jw.real, ay_d - jw.imag
    return q1, q2, qd1, qd2, k11 * r1 + k12 * r2, k21 * r1 + k22 * r2, flags


def cv_smc(p, lam, k, eps, equivalent, theta1, theta2, omega1, omega2, z_d, zdot_d, zddot_d):
    """Complex-valued SMC. Returns (tau1, tau2 [N.m], sigma [m, complex], flags).

    lam [s] > 0, k [N] >= 0, eps [m] >= 0 (0: the pure unit-vector law);
    z_d, zdot_d, zddot_d: complex TCP reference [m, m/s, m/s^2].
    equivalent=False: the thesis's simplified law, tau = -k gamma (it inverts
    nothing, so it needs no guard; flags is GUARD_REACH only for an unreachable z_d). equivalent=True:
    tau = tau_eq - k gamma, with J^-1 guarded.
    """
    if equivalent:
        xi1, xi2, zt = physics.xi_zeta(p, theta1, theta2, omega1, omega2)
    else:
        xi1, xi2 = physics.xi(p, theta1, theta2)
    z = -1j * xi1                       # docs/models.md, The CV-SMC: z = -j xi1 (xi1 = j z)
    ezdot = xi1 * omega1 + xi2 * omega2 - zdot_d   # docs/models.md, The CV-SMC: z, zdot = xi^T w
    # docs/models.md, The CV-SMC: sigma = (z - z_d) + lam (zdot - zdot_d)
    sigma = (z - z_d) + lam * ezdot
    # docs/models.md, The CV-SMC: gamma = Re(conj(sigma) xi) / max(|sigma|, eps) (Boundary layer eps);
    # gamma = 0 when sigma = 0
    mag = abs(sigma)
    if mag < eps:
        mag = eps
    if mag > 0.0:
        u = sigma.conjugate() * (-k / mag)     # tau = -k gamma = Re(u xi)
        tau1, tau2 = (u * xi1).real, (u * xi2).real
    else:
        tau1 = tau2 = 0.0
    if not equivalent:                          # docs/models.md, The CV-SMC: The simplified law, tau = -k gamma
        return tau1, tau2, sigma, reach_flag(p, z_d.real, z_d.imag)
    # docs/models.md, The CV-SMC: The equivalent control, tau_eq solves xi^T M^-1 (tau_eq - C w - G) = -Psi / lam,
    # Psi = (zdot - zdot_d) + lam (zeta - zddot_d). Split into real and imaginary parts, with
    # J = [Re xi^T; Im xi^T]: tau_eq = C w + G - M J^-1 (Re Psi, Im Psi) / lam (the 1/lam the thesis drops).
    psi = ezdot + lam * (zt - zddot_d)
    k11, k12, k21, k22, guarded = jacobian_inverse(xi1.real, xi2.real, xi1.imag, xi2.imag)
    u1 = (k11 * psi.real + k12 * psi.imag) / lam
    u2 = (k21 * psi.real + k22 * psi.imag) / lam
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    return (n1 - (m11 * u1 + m12 * u2) + tau1, n2 - (m12 * u1 + m22 * u2) + tau2,
            sigma, (GUARD_JACOBIAN if guarded else 0) | reach_flag(p, z_d.real, z_d.imag))


def rv_smc_cartesian(p, lam, k, eps, theta1, theta2, omega1, omega2,
                     x_d, y_d, vx_d, vy_d, ax_d, ay_d, o1=0.0, o2=0.0):
    """Real-valued SMC on the TCP (thesis 4.2.2). Returns (tau1, tau2 [N.m], sigma1, sigma2 [m], flags).

    lam [s] > 0, k [m/s] >= 0, eps [m] >= 0 (0: sign law); o1, o2 [m]: an offset
    taken off sigma inside the sign only (0: the formula of docs/models.md, The RV-SMC: Cartesian; docs/models.md,
    "Implicit sliding modes": the switching values already sent).
    # docs/models.md, The RV-SMC: Cartesian, e = p - p_d, sigma = e + lam (pdot - pdot_d),
    #   Psi = (pdot - pdot_d) + lam (Jdot w - pdd_d), Gam = lam J,
    #   tau = -M Gam^-1 Psi + C w + G - k M Gam^-1 sign(sigma),
    # computed as C w + G - M J^-1 (Psi + k sign(sigma)) / lam, since Gam^-1 = J^-1 / lam.
    """
    xi1, xi2, zt = physics.xi_zeta(p, theta1, theta2, omega1, omega2)
    # docs/models.md, The 2-link arm: J = [[Re xi1, Re xi2], [Im xi1, Im xi2]]; pdot = J w; Jdot w = (Re zeta, Im zeta);
    # p = (x, y) = (Im xi1, -Re xi1) since xi1 = j z
    j11, j12, j21, j22 = xi1.real, xi2.real, xi1.imag, xi2.imag
    evx = j11 * omega1 + j12 * omega2 - vx_d
    evy = j21 * omega1 + j22 * omega2 - vy_d
    s1 = (j21 - x_d) + lam * evx
    s2 = (-j11 - y_d) + lam * evy
    r1 = evx + lam * (zt.real - ax_d) + k * sgn(s1 - o1, eps)
    r2 = evy + lam * (zt.imag - ay_d) + k * sgn(s2 - o2, eps)
    k11, k12, k21, k22, guarded = jacobian_inverse(j11, j12, j21, j22)
    u1 = (k11 * r1 + k12 * r2) / lam
    u2 = (k21 * r1 + k22 * r2) / lam
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    return (n1 - (m11 * u1 + m12 * u2), n2 - (m12 * u1 + m22 * u2), s1, s2,
            GUARD_JACOBIAN if guarded else 0)


def rv_smc_joint(p, lam, k, eps, theta1, theta2, omega1, omega2,
                 x_d, y_d, vx_d, vy_d, ax_d, ay_d, o1=0.0, o2=0.0):
    """Real-valued SMC in joint space (thesis 4.2.1). Returns (tau1, tau2 [N.m], sigma1, sigma2 [rad], flags).

    lam [s] > 0, k [rad/s] >= 0, eps [rad] >= 0 (0: sign law); o1, o2 [rad]: an offset
    taken off sigma inside the sign only, as in rv_smc_cartesian.
    # docs/models.md, The RV-SMC: Joint space, e = q - q_d (IK), sigma = e + lam (w - qd_d),
    #   tau = M (qdd_d - (w - qd_d) / lam) + C w + G - (k / lam) M sign(sigma)
    """
    q1d, q2d, qd1, qd2, qdd1, qdd2, flags = joint_reference(p, x_d, y_d, vx_d, vy_d, ax_d, ay_d)
    ed1, ed2 = omega1 - qd1, omega2 - qd2
    s1 = (theta1 - q1d) + lam * ed1
    s2 = (theta2 - q2d) + lam * ed2
    kl = k / lam
    v1 = qdd1 - ed1 / lam - kl * sgn(s1 - o1, eps)
    v2 = qdd2 - ed2 / lam - kl * sgn(s2 - o2, eps)
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    return m11 * v1 + m12 * v2 + n1, m12 * v1 + m22 * v2 + n2, s1, s2, flags


def pid(p, kp1, kd1, kp2, ki2, kd2, int_e2, theta1, theta2, omega1, omega2,
        x_d, y_d, vx_d, vy_d):
    """PD on joint 1, PID on joint 2, after feedback linearisation (thesis 4.1.2).

    Gains: kp [1/s^2], kd [1/s], ki2 [1/s^3]; int_e2 [rad.s] the integral of
    e2 up to this sample (the caller advances it). Returns
    (tau1, tau2 [N.m], e2 [rad] (the integrand), flags).
    # docs/models.md, The PID: tau = M v + C w + G, e = q_d - q (IK), edot = qd_d - w,
    #   v1 = Kp e1 + Kd edot1, v2 = Kp e2 + Ki int e2 + Kd edot2; no acceleration feed-forward
    """
    q1d, q2d, qd1, qd2, _, _, flags = joint_reference(p, x_d, y_d, vx_d, vy_d, 0.0, 0.0,
                                                     acceleration=False)
    e1, e2 = q1d - theta1, q2d - theta2
    v1 = kp1 * e1 + kd1 * (qd1 - omega1)
    v2 = kp2 * e2 + ki2 * int_e2 + kd2 * (qd2 - omega2)
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    return m11 * v1 + m12 * v2 + n1, m12 * v1 + m22 * v2 + n2, e2, flags


def sfc(p, k11, k12, k21, k22, ki1, ki2, int_ex, int_ey, theta1, theta2, omega1, omega2, x_d, y_d):
    """State feedback on (omega1, x) and (omega2, y) after feedback linearisation (thesis 4.1.1).

    Gains: k11, k21 [1/s], k12, k22 [rad/(m.s^2)], ki1, ki2 [rad/(m.s^3)];
    int_ex, int_ey [m.s] the integrals of x - x_d, y - y_d up to this sample
    (the caller advances them). Returns (tau1, tau2 [N.m], ex, ey [m] (the
    integrands), flags); the law inverts nothing, so it is finite in every
    configuration and for every reference, and flags is GUARD_REACH only
    for an unreachable reference.
    # docs/models.md, The SFC: tau = M v + C w + G,
    #   v1 = -(K11 omega1 + K12 (x - x_d) + Ki1 int(x - x_d)),
    #   v2 = -(K21 omega2 + K22 (y - y_d) + Ki2 int(y - y_d))
    """
    x, y = physics.tcp_xy(p, theta1, theta2)
    ex, ey = x - x_d, y - y_d
    v1 = -(k11 * omega1 + k12 * ex + ki1 * int_ex)
    v2 = -(k21 * omega2 + k22 * ey + ki2 * int_ey)
    m11, m12, m22, n1, n2 = physics.model_terms(p, theta1, theta2, omega1, omega2)
    return m11 * v1 + m12 * v2 + n1, m12 * v1 + m22 * v2 + n2, ex, ey, reach_flag(p, x_d, y_d)

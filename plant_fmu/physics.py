"""Physics and kinematics of the 2-link planar arm: the one home of the model.

Plain Python (math, cmath) because this module runs inside every FMU, in
whatever interpreter the importing tool embeds; on 2x2 algebra plain floats
are also several times faster than numpy.

Conventions (thesis-notes, "Plant"): theta1 from +x, theta2 relative to
link 1, gravity along -y, uniform bars (centre of mass at l/2,
I = m l^2 / 12). Angles in rad, rates in rad/s, lengths in m, masses in kg,
torques in N.m. Vectors are tuples of floats; the complex TCP z = x + j y.
"""

import cmath
import math

__all__ = [
    "ArmParams", "mass_matrix", "coriolis", "gravity", "friction",
    "solve2", "forward_dynamics", "rk4_step", "integrate", "tcp", "tcp_xy",
    "xi", "zeta", "tcp_velocity", "tcp_acceleration", "jacobian", "jdot_w",
    "inverse_kinematics", "reach",
]


class ArmParams:
    """Physical parameters of the arm, with the derived inertia coefficients.

    m1, m2 [kg], l1, l2 [m], g [m/s^2], b1, b2 [N.m.s/rad]. The constructor
    checks nothing: callers (FMUs) validate and report bad values by name.
    """

    __slots__ = ("m1", "m2", "l1", "l2", "g", "b1", "b2",
                 "I1", "I2", "a1", "a2", "a3", "hc", "g1c", "g2c")

    def __init__(self, m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81, b1=0.0, b2=0.0):
        self.m1, self.m2, self.l1, self.l2 = float(m1), float(m2), float(l1), float(l2)
        self.g, self.b1, self.b2 = float(g), float(b1), float(b2)
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.g
        # thesis-notes: uniform bars, I_i = m_i l_i^2 / 12 (not Table 5.1's rounding)
        self.I1 = m1 * l1 * l1 / 12.0
        self.I2 = m2 * l2 * l2 / 12.0
        # thesis-notes: M11 = a1 + a2 c2, M12 = a3 + a2 c2 / 2, M22 = a3
        self.a1 = m1 * l1 * l1 / 4.0 + self.I1 + m2 * (l1 * l1 + l2 * l2 / 4.0) + self.I2
        self.a2 = m2 * l1 * l2
        self.a3 = m2 * l2 * l2 / 4.0 + self.I2
        # thesis-notes: h = m2 l1 l2 sin(theta2) / 2 = hc sin(theta2)
        self.hc = m2 * l1 * l2 / 2.0
        # thesis-notes: G1 = g1c cos(theta1) + g2c cos(th12), G2 = g2c cos(th12)
        self.g1c = (m1 * l1 / 2.0 + m2 * l1) * g
        self.g2c = m2 * g * l2 / 2.0

    def replace(self, **changes):
        """A copy with some parameters changed (derived terms recomputed)."""
        values = {k: getattr(self, k) for k in ("m1", "m2", "l1", "l2", "g", "b1", "b2")}
        values.update(changes)
        return ArmParams(**values)

    def __repr__(self):
        return ("ArmParams(m1=%r, m2=%r, l1=%r, l2=%r, g=%r, b1=%r, b2=%r)"
                % (self.m1, self.m2, self.l1, self.l2, self.g, self.b1, self.b2))


# --- dynamics ---------------------------------------------------------------

def mass_matrix(p, theta2):
    """M(q) as (M11, M12, M22) [kg.m^2]; M21 = M12.  # thesis-notes: M"""
    c2 = math.cos(theta2)
    return p.a1 + p.a2 * c2, p.a3 + 0.5 * p.a2 * c2, p.a3


def coriolis(p, theta2, omega1, omega2):
    """C(q, w) w [N.m].  # thesis-notes: C(q,w) w = [-h (2 w1 w2 + w2^2), h w1^2]"""
    h = p.hc * math.sin(theta2)
    return -h * (2.0 * omega1 * omega2 + omega2 * omega2), h * omega1 * omega1


def gravity(p, theta1, theta2):
    """G(q) [N.m].  # thesis-notes: G"""
    g2 = p.g2c * math.cos(theta1 + theta2)
    return p.g1c * math.cos(theta1) + g2, g2


def friction(p, omega1, omega2):
    """Viscous friction diag(b) w [N.m]."""
    return p.b1 * omega1, p.b2 * omega2


def solve2(a11, a12, a22, r1, r2):
    """Solve the symmetric 2x2 system [[a11, a12], [a12, a22]] x = r (Cramer)."""
    det = a11 * a22 - a12 * a12
    return (a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det


def forward_dynamics(p, theta1, theta2, omega1, omega2, tau1, tau2, tau_d1=0.0, tau_d2=0.0):
    """Joint accelerations qdd [rad/s^2] from the EOM.

    # thesis-notes: M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    Inlined (same formulas as mass_matrix, coriolis, gravity) because the
    plant calls it four times per RK4 substep.
    """
    s2 = math.sin(theta2)
    c2 = math.cos(theta2)
    h = p.hc * s2
    g2 = p.g2c * math.cos(theta1 + theta2)
    r1 = tau1 - tau_d1 + h * (2.0 * omega1 * omega2 + omega2 * omega2) - p.b1 * omega1 - p.g1c * math.cos(theta1) - g2
    r2 = tau2 - tau_d2 - h * omega1 * omega1 - p.b2 * omega2 - g2
    m11 = p.a1 + p.a2 * c2
    m12 = p.a3 + 0.5 * p.a2 * c2
    m22 = p.a3
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


def rk4_step(p, state, tau1, tau2, tau_d1, tau_d2, h):
    """One classical RK4 step of length h [s] with the inputs held.

    state = (theta1, theta2, omega1, omega2); returns the new state.
    """
    q1, q2, w1, w2 = state
    fd = forward_dynamics
    a1, b1 = fd(p, q1, q2, w1, w2, tau1, tau2, tau_d1, tau_d2)
    hh = 0.5 * h
    k2q1, k2q2 = w1 + hh * a1, w2 + hh * b1
    a2, b2 = fd(p, q1 + hh * w1, q2 + hh * w2, k2q1, k2q2, tau1, tau2, tau_d1, tau_d2)
    k3q1, k3q2 = w1 + hh * a2, w2 + hh * b2
    a3, b3 = fd(p, q1 + hh * k2q1, q2 + hh * k2q2, k3q1, k3q2, tau1, tau2, tau_d1, tau_d2)
    k4q1, k4q2 = w1 + h * a3, w2 + h * b3
    a4, b4 = fd(p, q1 + h * k3q1, q2 + h * k3q2, k4q1, k4q2, tau1, tau2, tau_d1, tau_d2)
    h6 = h / 6.0
    return (q1 + h6 * (w1 + 2.0 * k2q1 + 2.0 * k3q1 + k4q1),
            q2 + h6 * (w2 + 2.0 * k2q2 + 2.0 * k3q2 + k4q2),
            w1 + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            w2 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4))


def integrate(p, state, tau1, tau2, tau_d1, tau_d2, h, max_step):
    """Integrate over h [s] in ceil(h / max_step) equal RK4 substeps, inputs held.

    Returns (state, failure): failure is None, or (substep index, the
    non-finite state it produced) with state the last finite one.

    Bit for bit the arithmetic of rk4_step on forward_dynamics (a test
    checks it), inlined with the parameters in locals: this loop is the
    plant FMU's whole cost, and inlining saves about 15 %.
    """
    # A relative slack of 1e-12 keeps h = n * max_step, rounded up by one ulp, at n substeps.
    n = max(1, math.ceil(h / max_step * (1.0 - 1e-12)))
    dt = h / n
    hh = 0.5 * dt
    h6 = dt / 6.0
    a1c, a2c, a3c, hc, g1c, g2c, b1, b2 = p.a1, p.a2, p.a3, p.hc, p.g1c, p.g2c, p.b1, p.b2
    u1 = tau1 - tau_d1
    u2 = tau2 - tau_d2
    sin, cos, isfinite = math.sin, math.cos, math.isfinite
    q1, q2, w1, w2 = state
    for i in range(n):
        c2 = cos(q2)  # stage 1: qdd at (q1, q2, w1, w2)
        hs = hc * sin(q2)
        g2 = g2c * cos(q1 + q2)
        r1 = u1 + hs * (2.0 * w1 * w2 + w2 * w2) - b1 * w1 - g1c * cos(q1) - g2
        r2 = u2 - hs * w1 * w1 - b2 * w2 - g2
        m11 = a1c + a2c * c2
        m12 = a3c + 0.5 * a2c * c2
        det = m11 * a3c - m12 * m12
        ka1 = (a3c * r1 - m12 * r2) / det
        kb1 = (m11 * r2 - m12 * r1) / det
        v1 = w1 + hh * ka1
        v2 = w2 + hh * kb1
        p1 = q1 + hh * w1
        p2 = q2 + hh * w2
        c2 = cos(p2)  # stage 2: qdd at (p1, p2, v1, v2)
        hs = hc * sin(p2)
        g2 = g2c * cos(p1 + p2)
        r1 = u1 + hs * (2.0 * v1 * v2 + v2 * v2) - b1 * v1 - g1c * cos(p1) - g2
        r2 = u2 - hs * v1 * v1 - b2 * v2 - g2
        m11 = a1c + a2c * c2
        m12 = a3c + 0.5 * a2c * c2
        det = m11 * a3c - m12 * m12
        ka2 = (a3c * r1 - m12 * r2) / det
        kb2 = (m11 * r2 - m12 * r1) / det
        x1 = w1 + hh * ka2
        x2 = w2 + hh * kb2
        p1 = q1 + hh * v1
        p2 = q2 + hh * v2
        c2 = cos(p2)  # stage 3: qdd at (p1, p2, x1, x2)
        hs = hc * sin(p2)
        g2 = g2c * cos(p1 + p2)
        r1 = u1 + hs * (2.0 * x1 * x2 + x2 * x2) - b1 * x1 - g1c * cos(p1) - g2
        r2 = u2 - hs * x1 * x1 - b2 * x2 - g2
        m11 = a1c + a2c * c2
        m12 = a3c + 0.5 * a2c * c2
        det = m11 * a3c - m12 * m12
        ka3 = (a3c * r1 - m12 * r2) / det
        kb3 = (m11 * r2 - m12 * r1) / det
        y1 = w1 + dt * ka3
        y2 = w2 + dt * kb3
        p1 = q1 + dt * x1
        p2 = q2 + dt * x2
        c2 = cos(p2)  # stage 4: qdd at (p1, p2, y1, y2)
        hs = hc * sin(p2)
        g2 = g2c * cos(p1 + p2)
        r1 = u1 + hs * (2.0 * y1 * y2 + y2 * y2) - b1 * y1 - g1c * cos(p1) - g2
        r2 = u2 - hs * y1 * y1 - b2 * y2 - g2
        m11 = a1c + a2c * c2
        m12 = a3c + 0.5 * a2c * c2
        det = m11 * a3c - m12 * m12
        ka4 = (a3c * r1 - m12 * r2) / det
        kb4 = (m11 * r2 - m12 * r1) / det
        n1 = q1 + h6 * (w1 + 2.0 * v1 + 2.0 * x1 + y1)
        n2 = q2 + h6 * (w2 + 2.0 * v2 + 2.0 * x2 + y2)
        n3 = w1 + h6 * (ka1 + 2.0 * ka2 + 2.0 * ka3 + ka4)
        n4 = w2 + h6 * (kb1 + 2.0 * kb2 + 2.0 * kb3 + kb4)
        if not (isfinite(n1) and isfinite(n2) and isfinite(n3) and isfinite(n4)):
            return (q1, q2, w1, w2), (i, (n1, n2, n3, n4))
        q1, q2, w1, w2 = n1, n2, n3, n4
    return (q1, q2, w1, w2), None


# --- kinematics -------------------------------------------------------------

def tcp(p, theta1, theta2):
    """TCP position z = x + j y [m].  # thesis-notes: z = l1 e^{j theta1} + l2 e^{j th12}"""
    return p.l1 * cmath.exp(1j * theta1) + p.l2 * cmath.exp(1j * (theta1 + theta2))


def tcp_xy(p, theta1, theta2):
    """TCP position (x, y) [m] in real arithmetic."""
    t12 = theta1 + theta2
    return (p.l1 * math.cos(theta1) + p.l2 * math.cos(t12),
            p.l1 * math.sin(theta1) + p.l2 * math.sin(t12))


def xi(p, theta1, theta2):
    """Complex Jacobian (xi1, xi2) [m/rad], zdot = xi^T w.

    # thesis-notes: xi = j [l1 e^{j theta1} + l2 e^{j th12}, l2 e^{j th12}]
    """
    e2 = p.l2 * cmath.exp(1j * (theta1 + theta2))
    return 1j * (p.l1 * cmath.exp(1j * theta1) + e2), 1j * e2


def zeta(p, theta1, theta2, omega1, omega2):
    """Velocity-product term of zddot [m/s^2].

    # thesis-notes: zeta = -(l1 w1^2 e^{j theta1} + l2 (w1+w2)^2 e^{j th12})
    """
    w12 = omega1 + omega2
    return -(p.l1 * omega1 * omega1 * cmath.exp(1j * theta1)
             + p.l2 * w12 * w12 * cmath.exp(1j * (theta1 + theta2)))


def tcp_velocity(p, theta1, theta2, omega1, omega2):
    """zdot = xi^T w [m/s]."""
    x1, x2 = xi(p, theta1, theta2)
    return x1 * omega1 + x2 * omega2


def tcp_acceleration(p, theta1, theta2, omega1, omega2, qdd1, qdd2):
    """zddot = xi^T qdd + zeta [m/s^2]."""
    x1, x2 = xi(p, theta1, theta2)
    return x1 * qdd1 + x2 * qdd2 + zeta(p, theta1, theta2, omega1, omega2)


def jacobian(p, theta1, theta2):
    """Real Jacobian ((J11, J12), (J21, J22)) [m/rad]: [[Re xi1, Re xi2], [Im xi1, Im xi2]].

    det J = l1 l2 sin(theta2).
    """
    t12 = theta1 + theta2
    c12, s12 = math.cos(t12), math.sin(t12)
    x = p.l1 * math.cos(theta1) + p.l2 * c12
    y = p.l1 * math.sin(theta1) + p.l2 * s12
    return (-y, -p.l2 * s12), (x, p.l2 * c12)


def jdot_w(p, theta1, theta2, omega1, omega2):
    """Jdot(q, w) w = (Re zeta, Im zeta) [m/s^2]."""
    zt = zeta(p, theta1, theta2, omega1, omega2)
    return zt.real, zt.imag


def reach(p):
    """Reachable annulus (r_min, r_max) [m] of the TCP."""
    return abs(p.l1 - p.l2), p.l1 + p.l2


def inverse_kinematics(p, x, y):
    """Joint angles (theta1, theta2) [rad] reaching (x, y), elbow branch theta2 >= 0.

    Returns (theta1, theta2, clamped): outside the reachable annulus the
    arccos argument is clamped to [-1, 1] (the nearest stretched or folded
    pose, pointing at the target) and clamped is True.
    # thesis-notes: theta2 = arccos((x^2+y^2-l1^2-l2^2)/(2 l1 l2)),
    #               theta1 = atan2(y, x) - atan2(l2 sin theta2, l1 + l2 cos theta2)
    """
    l1, l2 = p.l1, p.l2
    c = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    clamped = False
    if c > 1.0:
        c, clamped = 1.0, True
    elif c < -1.0:
        c, clamped = -1.0, True
    theta2 = math.acos(c)
    theta1 = math.atan2(y, x) - math.atan2(l2 * math.sin(theta2), l1 + l2 * math.cos(theta2))
    return theta1, theta2, clamped


# --- fused evaluations for the controllers' sampled laws ------------------------
# A controller evaluates its nominal model every sample; these return the same
# quantities as the functions above (same formulas) in one call, sharing the
# trigonometry, because the co-simulation step budget is a few microseconds.

def model_terms(p, theta1, theta2, omega1, omega2):
    """(M11, M12, M22, n1, n2): M(q) [kg.m^2] and n = C(q,w) w + G(q) [N.m], no friction.

    # thesis-notes: M, C(q,w) w, G (as mass_matrix, coriolis, gravity)
    """
    c2 = math.cos(theta2)
    h = p.hc * math.sin(theta2)
    g2 = p.g2c * math.cos(theta1 + theta2)
    return (p.a1 + p.a2 * c2, p.a3 + 0.5 * p.a2 * c2, p.a3,
            -h * (2.0 * omega1 * omega2 + omega2 * omega2) + p.g1c * math.cos(theta1) + g2,
            h * omega1 * omega1 + g2)


def xi_zeta(p, theta1, theta2, omega1, omega2):
    """(xi1, xi2 [m/rad], zeta [m/s^2]) in one pass (as xi and zeta)."""
    e1 = p.l1 * cmath.exp(1j * theta1)
    e2 = p.l2 * cmath.exp(1j * (theta1 + theta2))
    w12 = omega1 + omega2
    return 1j * (e1 + e2), 1j * e2, -(omega1 * omega1 * e1 + w12 * w12 * e2)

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


# --- the n-link planar chain (issue 12) ------------------------------------------
# Same conventions as the 2-link arm above: uniform bars (COM at l_i/2,
# I_i = m_i l_i^2 / 12), relative joint angles (theta_1 from +x, theta_k relative
# to link k-1), gravity along -y, viscous friction b_i, disturbance torques on the
# left of the EOM. q, w, tau are sequences of n floats; matrices are tuples of
# rows. Absolute angles phi_i = sum_{p<=i} theta_p, e_i = e^{j phi_i}, absolute
# rates W_i = sum_{p<=i} omega_p. The vector from joint k to the COM of link
# i >= k is r_ik = sum_{k<=p<i} l_p e_p + (l_i/2) e_i, so the COM Jacobian column
# is dc_i/dtheta_k = j r_ik, and with S_k = sum_{i>=k} m_i r_ik the terms below
# follow from one backward recursion over the links (composite bodies):
#   M_kk = sum_{i>=k} (m_i |r_ik|^2 + I_i),  M_kp = M_pp + Re(conj(D_kp) S_p) (k < p,
#          D_kp = sum_{k<=s<p} l_s e_s the vector from joint k to joint p)
#   (C w)_k = sum_{i>=k} m_i Re(conj(j r_ik) a_i) = Im(sum_{i>=k} m_i conj(r_ik) a_i),
#          a_i = -(sum_{s<i} l_s W_s^2 e_s + (l_i/2) W_i^2 e_i) the velocity-product
#          acceleration of COM i (dJc_i/dt w); the rotation adds none (W_i linear in w)
#   G_k = dV/dtheta_k = g Re(S_k),  V = g sum_i m_i Im(c_i)

__all__ += [
    "ChainParams", "chain_model_terms", "chain_mass_matrix", "chain_coriolis",
    "chain_gravity", "chain_friction", "solve_spd", "chain_forward_dynamics",
    "chain_integrate", "chain_tcp", "chain_xi", "chain_zeta", "chain_jacobian",
    "chain_jdot_w", "THREE_LINK_MASSES", "THREE_LINK_LENGTHS",
]


# The 3-link arm's nominal parameters (issue 12): the plant's defaults and its controllers' model.
THREE_LINK_MASSES = (1.5, 1.0, 1.0)   # kg
THREE_LINK_LENGTHS = (0.1, 0.1, 0.1)  # m: with theta3 = 0 the 2-link arm's TCP (l2 = 0.2 m)


class ChainParams:
    """Physical parameters of an n-link planar chain of uniform bars.

    masses [kg], lengths [m], friction (b_i) [N.m.s/rad]: sequences of n
    floats (friction None: all zero); g [m/s^2]. Like ArmParams, the values
    are not validated (callers do); only the sequence lengths must agree.
    """

    __slots__ = ("n", "masses", "lengths", "g", "friction", "inertias")

    def __init__(self, masses=(1.5, 2.0), lengths=(0.1, 0.2), g=9.81, friction=None):
        self.masses = tuple(float(m) for m in masses)
        self.lengths = tuple(float(l) for l in lengths)
        n = len(self.masses)
        self.friction = (0.0,) * n if friction is None else tuple(float(b) for b in friction)
        if n < 1 or len(self.lengths) != n or len(self.friction) != n:
            raise ValueError("ChainParams: need n >= 1 masses, lengths and friction "
                             "coefficients, got %d, %d, %d"
                             % (n, len(self.lengths), len(self.friction)))
        self.n = n
        self.g = float(g)
        # thesis-notes: uniform bars, I_i = m_i l_i^2 / 12
        self.inertias = tuple(m * l * l / 12.0 for m, l in zip(self.masses, self.lengths))

    @classmethod
    def from_arm(cls, p):
        """The 2-link chain with the parameters of ArmParams p."""
        return cls((p.m1, p.m2), (p.l1, p.l2), p.g, (p.b1, p.b2))

    def replace(self, **changes):
        """A copy with some parameters changed (inertias recomputed)."""
        values = dict(masses=self.masses, lengths=self.lengths, g=self.g, friction=self.friction)
        values.update(changes)
        return ChainParams(**values)

    def __repr__(self):
        return ("ChainParams(masses=%r, lengths=%r, g=%r, friction=%r)"
                % (self.masses, self.lengths, self.g, self.friction))


def chain_model_terms(p, q, w):
    """(M, cw, gv): M(q) [kg.m^2] as n rows, C(q,w) w and G(q) [N.m] as n-tuples.

    # thesis-notes: M(q) qdd + C(q,w) w + G(q) of the n-link chain (derivation
    # in the section comment above: COM Jacobians j r_ik, composite-body recursion)
    """
    n = p.n
    ls, ms, inert = p.lengths, p.masses, p.inertias
    cos, sin = math.cos, math.sin
    # forward pass: link directions, joint-to-joint vectors, COM velocity-product accelerations
    link = [0j] * n      # l_i e_i
    half = [0j] * n      # (l_i / 2) e_i = r_ii
    acc = [0j] * n       # a_i
    phi = 0.0
    rate = 0.0
    joint_acc = 0j       # velocity-product acceleration of joint i (start of link i)
    for i in range(n):
        phi += q[i]
        rate += w[i]
        e = complex(cos(phi), sin(phi))
        li = ls[i]
        link[i] = li * e
        half[i] = 0.5 * li * e
        ww = rate * rate
        acc[i] = joint_acc - ww * half[i]
        joint_acc -= ww * link[i]
    # backward pass over the composite bodies i >= k
    mdiag = [0.0] * n
    ssum = [0j] * n
    cw = [0.0] * n
    gv = [0.0] * n
    g = p.g
    mu = 0.0            # sum_{i>k} m_i
    s_next = 0j         # S_{k+1}
    t_next = 0j         # sum_{i>k} m_i a_i
    u_next = 0j         # sum_{i>k} m_i conj(r_{i,k+1}) a_i
    md_next = 0.0       # M_{k+1,k+1}
    for k in range(n - 1, -1, -1):
        mk = ms[k]
        ck = half[k]
        lk = link[k]
        lkc = lk.conjugate()
        ak = acc[k]
        s_k = mk * ck + s_next + mu * lk
        u_k = mk * ck.conjugate() * ak + u_next + lkc * t_next
        x = lkc * s_next
        md_k = (inert[k] + mk * (ck.real * ck.real + ck.imag * ck.imag) + md_next
                + 2.0 * x.real + ls[k] * ls[k] * mu)
        mdiag[k] = md_k
        ssum[k] = s_k
        cw[k] = u_k.imag
        gv[k] = g * s_k.real
        mu += mk
        t_next = mk * ak + t_next
        s_next, u_next, md_next = s_k, u_k, md_k
    rows = [[0.0] * n for _ in range(n)]
    for b in range(n):
        rb = rows[b]
        mbb = mdiag[b]
        rb[b] = mbb
        sb = ssum[b]
        d = 0j
        for a in range(b - 1, -1, -1):
            d += link[a]
            mab = mbb + (d.real * sb.real + d.imag * sb.imag)
            rows[a][b] = mab
            rb[a] = mab
    return tuple(tuple(r) for r in rows), tuple(cw), tuple(gv)


def chain_mass_matrix(p, q):
    """M(q) [kg.m^2] of the chain, n rows (symmetric).  # thesis-notes: M, n links"""
    return chain_model_terms(p, q, (0.0,) * p.n)[0]


def chain_coriolis(p, q, w):
    """C(q, w) w [N.m] of the chain.  # thesis-notes: C(q,w) w, n links (dJc/dt w form)"""
    return chain_model_terms(p, q, w)[1]


def chain_gravity(p, q):
    """G(q) = dV/dq [N.m] of the chain.  # thesis-notes: G, n links, gravity along -y"""
    return chain_model_terms(p, q, (0.0,) * p.n)[2]


def chain_friction(p, w):
    """Viscous friction diag(b) w [N.m]."""
    return tuple(b * wi for b, wi in zip(p.friction, w))


def solve_spd(a, r):
    """Solve a x = r for symmetric positive definite a (rows), by LDL^T (no pivoting).

    Only the lower triangle of a is read. A zero pivot raises ZeroDivisionError
    (as solve2 does on a singular matrix).
    """
    n = len(r)
    low = [[0.0] * n for _ in range(n)]
    d = [0.0] * n
    for j in range(n):
        lj = low[j]
        s = a[j][j]
        for k in range(j):
            s -= lj[k] * lj[k] * d[k]
        d[j] = s
        for i in range(j + 1, n):
            li = low[i]
            s = a[i][j]
            for k in range(j):
                s -= li[k] * lj[k] * d[k]
            li[j] = s / d[j]
    return _ldl_substitute(low, d, list(r))


def _ldl_substitute(low, d, x):
    """Solve L D L^T y = x in place (L unit lower triangular, rows `low`; D diagonal `d`); returns x."""
    n = len(x)
    for i in range(n):
        li = low[i]
        s = x[i]
        for k in range(i):
            s -= li[k] * x[k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i] / d[i]
        for k in range(i + 1, n):
            s -= low[k][i] * x[k]
        x[i] = s
    return x


def _chain_qdd(p, q, w, u):
    """qdd solving M qdd = u - diag(b) w - C w - G (u = tau - tau_d), as a list.

    # thesis-notes: M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    The recursion of chain_model_terms and the LDL^T of solve_spd fused in
    real arithmetic (a test checks it against both): the plant calls this four
    times per RK4 substep, and fusing roughly halves its cost.
    """
    n = p.n
    ls, ms, inert, fr, g = p.lengths, p.masses, p.inertias, p.friction, p.g
    cos, sin = math.cos, math.sin
    lx = [0.0] * n
    ly = [0.0] * n
    ax = [0.0] * n
    ay = [0.0] * n
    phi = 0.0
    rate = 0.0
    jx = jy = 0.0
    for i in range(n):
        phi += q[i]
        rate += w[i]
        li = ls[i]
        cx = li * cos(phi)
        cy = li * sin(phi)
        lx[i] = cx
        ly[i] = cy
        ww = rate * rate
        ax[i] = jx - ww * (0.5 * cx)
        ay[i] = jy - ww * (0.5 * cy)
        jx -= ww * cx
        jy -= ww * cy
    mdiag = [0.0] * n
    sx = [0.0] * n
    sy = [0.0] * n
    rhs = [0.0] * n
    mu = snx = sny = tnx = tny = un = mdn = 0.0
    for k in range(n - 1, -1, -1):
        mk = ms[k]
        cx, cy = lx[k], ly[k]
        hx, hy = 0.5 * cx, 0.5 * cy
        akx, aky = ax[k], ay[k]
        skx = mk * hx + snx + mu * cx
        sky = mk * hy + sny + mu * cy
        uk = mk * (hx * aky - hy * akx) + un + (cx * tny - cy * tnx)
        mdn = (inert[k] + mk * (hx * hx + hy * hy) + mdn
               + 2.0 * (cx * snx + cy * sny) + ls[k] * ls[k] * mu)
        mdiag[k] = mdn
        sx[k] = skx
        sy[k] = sky
        rhs[k] = u[k] - fr[k] * w[k] - uk - g * skx
        mu += mk
        tnx += mk * akx
        tny += mk * aky
        snx, sny, un = skx, sky, uk
    # lower triangle of M (row b, columns a < b), then LDL^T as in solve_spd
    low = [[0.0] * n for _ in range(n)]
    for b in range(n):
        mbb = mdiag[b]
        sbx, sby = sx[b], sy[b]
        dx = dy = 0.0
        row = low[b]
        for a in range(b - 1, -1, -1):
            dx += lx[a]
            dy += ly[a]
            row[a] = mbb + (dx * sbx + dy * sby)
    d = mdiag
    for j in range(n):
        lj = low[j]
        s = d[j]
        for k in range(j):
            s -= lj[k] * lj[k] * d[k]
        d[j] = s
        for i in range(j + 1, n):
            li = low[i]
            s = li[j]
            for k in range(j):
                s -= li[k] * lj[k] * d[k]
            li[j] = s / d[j]
    return _ldl_substitute(low, d, rhs)


def _chain3_qdd(p, q, w, u):
    """_chain_qdd for three links, unrolled: the same operations in the same order, so the same
    result bit for bit (tests/plant/test_chain.py checks it, signed zeros included), about three
    times faster. The plant of the 3-link arm spends most of its step here.

    # thesis-notes: M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau (n = 3)
    """
    l0, l1, l2 = p.lengths
    m0, m1, m2 = p.masses
    i0, i1, i2 = p.inertias
    f0, f1, f2 = p.friction
    g = p.g
    cos, sin = math.cos, math.sin
    q0, q1, q2 = q
    w0, w1, w2 = w
    # forward pass (as _chain_qdd's loop, phi and rate from 0.0, joint accelerations from 0.0)
    phi = 0.0 + q0
    rate = 0.0 + w0
    lx0 = l0 * cos(phi)
    ly0 = l0 * sin(phi)
    ww = rate * rate
    ax0 = 0.0 - ww * (0.5 * lx0)
    ay0 = 0.0 - ww * (0.5 * ly0)
    jx = 0.0 - ww * lx0
    jy = 0.0 - ww * ly0
    phi += q1
    rate += w1
    lx1 = l1 * cos(phi)
    ly1 = l1 * sin(phi)
    ww = rate * rate
    ax1 = jx - ww * (0.5 * lx1)
    ay1 = jy - ww * (0.5 * ly1)
    jx -= ww * lx1
    jy -= ww * ly1
    phi += q2
    rate += w2
    lx2 = l2 * cos(phi)
    ly2 = l2 * sin(phi)
    ww = rate * rate
    ax2 = jx - ww * (0.5 * lx2)
    ay2 = jy - ww * (0.5 * ly2)
    # backward pass, k = 2, 1, 0 (mu, S, T, U, M_kk accumulated from 0.0)
    hx, hy = 0.5 * lx2, 0.5 * ly2
    sx2 = m2 * hx + 0.0 + 0.0 * lx2
    sy2 = m2 * hy + 0.0 + 0.0 * ly2
    u2 = m2 * (hx * ay2 - hy * ax2) + 0.0 + (lx2 * 0.0 - ly2 * 0.0)
    d2 = (i2 + m2 * (hx * hx + hy * hy) + 0.0 + 2.0 * (lx2 * 0.0 + ly2 * 0.0) + l2 * l2 * 0.0)
    r2 = u[2] - f2 * w2 - u2 - g * sx2
    mu = 0.0 + m2
    tnx = 0.0 + m2 * ax2
    tny = 0.0 + m2 * ay2
    hx, hy = 0.5 * lx1, 0.5 * ly1
    sx1 = m1 * hx + sx2 + mu * lx1
    sy1 = m1 * hy + sy2 + mu * ly1
    u1 = m1 * (hx * ay1 - hy * ax1) + u2 + (lx1 * tny - ly1 * tnx)
    d1 = (i1 + m1 * (hx * hx + hy * hy) + d2 + 2.0 * (lx1 * sx2 + ly1 * sy2) + l1 * l1 * mu)
    r1 = u[1] - f1 * w1 - u1 - g * sx1
    mu += m1
    tnx += m1 * ax1
    tny += m1 * ay1
    hx, hy = 0.5 * lx0, 0.5 * ly0
    sx0 = m0 * hx + sx1 + mu * lx0
    u0 = m0 * (hx * ay0 - hy * ax0) + u1 + (lx0 * tny - ly0 * tnx)
    d0 = (i0 + m0 * (hx * hx + hy * hy) + d1 + 2.0 * (lx0 * sx1 + ly0 * sy1) + l0 * l0 * mu)
    r0 = u[0] - f0 * w0 - u0 - g * sx0
    # the lower triangle of M
    dx = 0.0 + lx0
    dy = 0.0 + ly0
    a10 = d1 + (dx * sx1 + dy * sy1)
    dx = 0.0 + lx1
    dy = 0.0 + ly1
    a21 = d2 + (dx * sx2 + dy * sy2)
    dx += lx0
    dy += ly0
    a20 = d2 + (dx * sx2 + dy * sy2)
    # LDL^T (solve_spd's order)
    l10 = a10 / d0
    l20 = a20 / d0
    d1 = d1 - l10 * l10 * d0
    l21 = (a21 - l20 * l10 * d0) / d1
    s = d2 - l20 * l20 * d0
    d2 = s - l21 * l21 * d1
    # L D L^T x = r (_ldl_substitute's order)
    x1 = r1 - l10 * r0
    x2 = r2 - l20 * r0 - l21 * x1
    x2 = x2 / d2
    x1 = x1 / d1 - l21 * x2
    x0 = r0 / d0 - l10 * x1 - l20 * x2
    return [x0, x1, x2]


def _qdd_of(p):
    """The fused dynamics for p: unrolled for three links, else the loop."""
    return _chain3_qdd if p.n == 3 else _chain_qdd


def chain_forward_dynamics(p, q, w, tau, tau_d=None):
    """Joint accelerations qdd [rad/s^2] of the chain (an n x n solve).

    # thesis-notes: M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    tau_d None means no disturbance.
    """
    u = list(tau) if tau_d is None else [t - d for t, d in zip(tau, tau_d)]
    return tuple(_qdd_of(p)(p, q, w, u))


def chain_integrate(p, state, tau, tau_d, h, max_step):
    """Integrate the chain over h [s] in ceil(h / max_step) equal RK4 substeps, inputs held.

    state = (theta_1..theta_n, omega_1..omega_n); tau, tau_d n-sequences (tau_d
    None: zero). Returns (state, failure) as integrate does: failure is None,
    or (substep index, the non-finite state it produced) with state the last
    finite one.
    """
    n = p.n
    # A relative slack of 1e-12 keeps h = n * max_step, rounded up by one ulp, at n substeps.
    nsub = max(1, math.ceil(h / max_step * (1.0 - 1e-12)))
    dt = h / nsub
    hh = 0.5 * dt
    h6 = dt / 6.0
    u = list(tau) if tau_d is None else [t - d for t, d in zip(tau, tau_d)]
    isfinite = math.isfinite
    fd = _qdd_of(p)
    q = [float(v) for v in state[:n]]
    w = [float(v) for v in state[n:]]
    rn = range(n)
    for s in range(nsub):
        k1 = fd(p, q, w, u)
        v = [w[i] + hh * k1[i] for i in rn]
        k2 = fd(p, [q[i] + hh * w[i] for i in rn], v, u)
        x = [w[i] + hh * k2[i] for i in rn]
        k3 = fd(p, [q[i] + hh * v[i] for i in rn], x, u)
        y = [w[i] + dt * k3[i] for i in rn]
        k4 = fd(p, [q[i] + dt * x[i] for i in rn], y, u)
        nq = [q[i] + h6 * (w[i] + 2.0 * v[i] + 2.0 * x[i] + y[i]) for i in rn]
        nw = [w[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in rn]
        new = nq + nw
        if not all(isfinite(z) for z in new):
            return tuple(q + w), (s, tuple(new))
        q, w = nq, nw
    return tuple(q + w), None


def _chain_links(p, q):
    """l_i e^{j phi_i} [m] for each link, phi_i = sum_{p<=i} theta_p."""
    out = []
    phi = 0.0
    for li, t in zip(p.lengths, q):
        phi += t
        out.append(li * cmath.exp(1j * phi))
    return out


def chain_tcp(p, q):
    """TCP position z_n = x + j y [m].  # thesis-notes: n-link TCP z_n = sum_i l_i e^{j phi_i}"""
    z = 0j
    for c in _chain_links(p, q):
        z += c
    return z


def chain_xi(p, q):
    """Complex Jacobian (xi_1..xi_n) [m/rad], zdot = xi^T w.

    # thesis-notes: n-link xi_k = j sum_{i>=k} l_i e^{j phi_i}
    """
    links = _chain_links(p, q)
    out = [0j] * p.n
    s = 0j
    for k in range(p.n - 1, -1, -1):
        s += links[k]
        out[k] = 1j * s
    return tuple(out)


def chain_zeta(p, q, w):
    """Velocity-product term of zddot [m/s^2]: zddot = xi^T qdd + zeta.

    # thesis-notes: zeta, n links: -sum_i l_i W_i^2 e^{j phi_i}, W_i = sum_{p<=i} omega_p
    """
    z = 0j
    rate = 0.0
    for c, wi in zip(_chain_links(p, q), w):
        rate += wi
        z -= rate * rate * c
    return z


def chain_jacobian(p, q):
    """Real 2 x n Jacobian (Re xi, Im xi) [m/rad] as two rows."""
    x = chain_xi(p, q)
    return tuple(c.real for c in x), tuple(c.imag for c in x)


def chain_jdot_w(p, q, w):
    """Jdot(q, w) w = (Re zeta, Im zeta) [m/s^2]."""
    zt = chain_zeta(p, q, w)
    return zt.real, zt.imag

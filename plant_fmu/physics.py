"""Physics and kinematics of the 2-link planar arm: the one home of the model.

Plain Python (math, cmath) because this module runs inside every FMU, in
whatever interpreter the importing tool embeds; on 2x2 algebra plain floats
are also several times faster than numpy.

Conventions (docs/models.md, The 2-link arm): theta1 from +x, theta2 relative to
link 1, gravity along -y, uniform bars (centre of mass at l/2,
I = m l^2 / 12). Angles in rad, rates in rad/s, lengths in m, masses in kg,
torques in N.m. Vectors are tuples of floats; the complex TCP z = x + j y.
The n-link planar chain is plant_fmu.chain; the fused RK4 loop that
`integrate` runs is plant_fmu.fast's.
"""

import cmath
import math

from . import fast
from .rk4 import substep_count

__all__ = [
    "ArmParams", "mass_matrix", "coriolis", "gravity", "friction", "solve2",
    "substep_count", "integrate", "tcp", "tcp_xy", "xi", "zeta", "jacobian",
    "jdot_w", "inverse_kinematics", "reach", "model_terms", "xi_zeta",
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
        # docs/models.md, The 2-link arm: Parameters, I_i = m_i l_i^2 / 12 (not Table 5.1's rounding)
        self.I1 = m1 * l1 * l1 / 12.0
        self.I2 = m2 * l2 * l2 / 12.0
        # docs/models.md, The 2-link arm: M, M11 = a1 + a2 c2, M12 = a3 + a2 c2 / 2, M22 = a3
        self.a1 = m1 * l1 * l1 / 4.0 + self.I1 + m2 * (l1 * l1 + l2 * l2 / 4.0) + self.I2
        self.a2 = m2 * l1 * l2
        self.a3 = m2 * l2 * l2 / 4.0 + self.I2
        # docs/models.md, The 2-link arm: C w, h = m2 l1 l2 sin(theta2) / 2 = hc sin(theta2)
        self.hc = m2 * l1 * l2 / 2.0
        # docs/models.md, The 2-link arm: G, G1 = g1c cos(theta1) + g2c cos(th12), G2 = g2c cos(th12)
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
    """M(q) as (M11, M12, M22) [kg.m^2]; M21 = M12.  # docs/models.md, The 2-link arm: M"""
    c2 = math.cos(theta2)
    return p.a1 + p.a2 * c2, p.a3 + 0.5 * p.a2 * c2, p.a3


def coriolis(p, theta2, omega1, omega2):
    """C(q, w) w [N.m].  # docs/models.md, The 2-link arm: C w = [-h (2 w1 w2 + w2^2), h w1^2]"""
    h = p.hc * math.sin(theta2)
    return -h * (2.0 * omega1 * omega2 + omega2 * omega2), h * omega1 * omega1


def gravity(p, theta1, theta2):
    """G(q) [N.m].  # docs/models.md, The 2-link arm: G"""
    g2 = p.g2c * math.cos(theta1 + theta2)
    return p.g1c * math.cos(theta1) + g2, g2


def friction(p, omega1, omega2):
    """Viscous friction diag(b) w [N.m]."""
    return p.b1 * omega1, p.b2 * omega2


def solve2(a11, a12, a22, r1, r2):
    """Solve the symmetric 2x2 system [[a11, a12], [a12, a22]] x = r (Cramer)."""
    det = a11 * a22 - a12 * a12
    return (a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det


def integrate(p, state, tau1, tau2, tau_d1, tau_d2, h, max_step):
    """Integrate over h [s] in ceil(h / max_step) equal RK4 substeps, inputs held.

    state = (theta1, theta2, omega1, omega2). Returns (state, failure):
    failure is None, or (substep index, the non-finite state it produced)
    with state the last finite one. The substeps are fast.arm_rk4's.
    # docs/models.md, The 2-link arm: EOM, M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    """
    n = substep_count(h, max_step)
    return fast.arm_rk4(p, state, tau1 - tau_d1, tau2 - tau_d2, h / n, n)


# --- kinematics -------------------------------------------------------------

def tcp(p, theta1, theta2):
    """TCP position z = x + j y [m].  # docs/models.md, The 2-link arm: TCP, z = l1 e^{j theta1} + l2 e^{j th12}"""
    return p.l1 * cmath.exp(1j * theta1) + p.l2 * cmath.exp(1j * (theta1 + theta2))


def tcp_xy(p, theta1, theta2):
    """TCP position (x, y) [m] in real arithmetic."""
    t12 = theta1 + theta2
    return (p.l1 * math.cos(theta1) + p.l2 * math.cos(t12),
            p.l1 * math.sin(theta1) + p.l2 * math.sin(t12))


def xi(p, theta1, theta2):
    """Complex Jacobian (xi1, xi2) [m/rad], zdot = xi^T w.

    # docs/models.md, The 2-link arm: xi = j [l1 e^{j theta1} + l2 e^{j th12}, l2 e^{j th12}]
    """
    e2 = p.l2 * cmath.exp(1j * (theta1 + theta2))
    return 1j * (p.l1 * cmath.exp(1j * theta1) + e2), 1j * e2


def zeta(p, theta1, theta2, omega1, omega2):
    """Velocity-product term of zddot [m/s^2].

    # docs/models.md, The 2-link arm: zeta = -(l1 w1^2 e^{j theta1} + l2 (w1+w2)^2 e^{j th12})
    """
    w12 = omega1 + omega2
    return -(p.l1 * omega1 * omega1 * cmath.exp(1j * theta1)
             + p.l2 * w12 * w12 * cmath.exp(1j * (theta1 + theta2)))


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
    # docs/models.md, The 2-link arm: Inverse kinematics, theta2 = arccos((x^2+y^2-l1^2-l2^2)/(2 l1 l2)),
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

    # docs/models.md, The 2-link arm: Fused evaluations; M, C(q,w) w, G (as mass_matrix, coriolis, gravity)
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

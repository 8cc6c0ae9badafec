"""The plant model's reference functions that only tests call.

The plant runs fused versions of these (plant_fmu.fast: the same operations in
the same order, so the same bits, which tests/plant/test_fast.py checks); the
tests and the independent closed loop (support.reference_model) call them
one by one. The 2-link arm: its forward dynamics, one RK4 step, the TCP
velocity and acceleration; the n-link chain: its model terms one at a time.
"""

import math

from plant_fmu import chain, physics


# --- the 2-link arm -----------------------------------------------------------------

def forward_dynamics(p, theta1, theta2, omega1, omega2, tau1, tau2, tau_d1=0.0, tau_d2=0.0):
    """Joint accelerations qdd [rad/s^2] from the EOM.

    # docs/models.md, The 2-link arm: EOM, M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    The formulas of physics.mass_matrix, coriolis and gravity, in the order
    plant_fmu.fast.arm_rk4 evaluates them.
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


def tcp_velocity(p, theta1, theta2, omega1, omega2):
    """zdot = xi^T w [m/s]."""
    x1, x2 = physics.xi(p, theta1, theta2)
    return x1 * omega1 + x2 * omega2


def tcp_acceleration(p, theta1, theta2, omega1, omega2, qdd1, qdd2):
    """zddot = xi^T qdd + zeta [m/s^2]."""
    x1, x2 = physics.xi(p, theta1, theta2)
    return x1 * qdd1 + x2 * qdd2 + physics.zeta(p, theta1, theta2, omega1, omega2)



# --- the n-link chain: chain.model_terms one term at a time ------------------------------

def chain_mass_matrix(p, q):
    """M(q) [kg.m^2] of the chain, n rows (symmetric)."""
    return chain.model_terms(p, q, (0.0,) * p.n)[0]


def chain_coriolis(p, q, w):
    """C(q, w) w [N.m] of the chain."""
    return chain.model_terms(p, q, w)[1]


def chain_gravity(p, q):
    """G(q) = dV/dq [N.m] of the chain."""
    return chain.model_terms(p, q, (0.0,) * p.n)[2]


def chain_friction(p, w):
    """Viscous friction diag(b) w [N.m]."""
    return tuple(b * wi for b, wi in zip(p.friction, w))

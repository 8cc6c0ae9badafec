"""Independent mechanics of planar chains of uniform bars, for the plant tests.

Written from first principles (centre-of-mass positions and velocities, the
bars' energies, a symbolic Euler-Lagrange derivation with sympy) without
calling plant_fmu, so a test comparing the model with these compares two
derivations: the 2-link arm's by hand (tests/plant/test_physics.py) and any
chain's energy and the 3-link chain's equations (tests/plant/test_chain.py).
"""

import functools
import math

import numpy as np

PARAM_NAMES = ("m1", "m2", "l1", "l2", "g")   # the 2-link parameters, in euler_lagrange's order


# --- two links, by hand --------------------------------------------------------------

def com_velocities(l1, l2, q1, q2, w1, w2):
    """Centre-of-mass velocities (vx1, vy1), (vx2, vy2) of the links, by hand.

    COM 1 at (l1/2)(cos q1, sin q1); COM 2 at l1 (cos q1, sin q1) + (l2/2)(cos q12, sin q12).
    """
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    w12 = w1 + w2
    v1 = (-0.5 * l1 * s1 * w1, 0.5 * l1 * c1 * w1)
    v2 = (-l1 * s1 * w1 - 0.5 * l2 * s12 * w12, l1 * c1 * w1 + 0.5 * l2 * c12 * w12)
    return v1, v2


def kinetic_energy(m1, m2, l1, l2, q1, q2, w1, w2):
    """Translational KE of the COMs plus rotational KE (I = m l^2 / 12) of each bar."""
    (vx1, vy1), (vx2, vy2) = com_velocities(l1, l2, q1, q2, w1, w2)
    i1, i2 = m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0
    return (0.5 * m1 * (vx1 * vx1 + vy1 * vy1) + 0.5 * i1 * w1 * w1
            + 0.5 * m2 * (vx2 * vx2 + vy2 * vy2) + 0.5 * i2 * (w1 + w2) ** 2)


def potential_energy(m1, m2, l1, l2, g, q1, q2):
    """Gravity along -y: V = g * sum m_i y_COM,i."""
    y1 = 0.5 * l1 * math.sin(q1)
    y2 = l1 * math.sin(q1) + 0.5 * l2 * math.sin(q1 + q2)
    return g * (m1 * y1 + m2 * y2)


def energy(par, state):
    q1, q2, w1, w2 = state
    return (kinetic_energy(par["m1"], par["m2"], par["l1"], par["l2"], q1, q2, w1, w2)
            + potential_energy(par["m1"], par["m2"], par["l1"], par["l2"], par["g"], q1, q2))


@functools.lru_cache(maxsize=None)
def euler_lagrange():
    """Q(q, w, a, params) = d/dt dL/dw - dL/dq, derived symbolically from the COM positions.

    Returns a plain-float function (q1, q2, w1, w2, a1, a2, m1, m2, l1, l2, g) -> (Q1, Q2):
    the generalized forces needed to move the frictionless arm with accelerations a.
    """
    import sympy as sp

    q = sp.symbols("q1 q2", real=True)
    w = sp.symbols("w1 w2", real=True)
    a = sp.symbols("a1 a2", real=True)
    m1, m2, l1, l2, g = sp.symbols("m1 m2 l1 l2 g", positive=True)

    def rate(expr):  # d/dt of a function of q only
        return sum(sp.diff(expr, q[j]) * w[j] for j in range(2))

    xc1, yc1 = l1 / 2 * sp.cos(q[0]), l1 / 2 * sp.sin(q[0])
    xc2 = l1 * sp.cos(q[0]) + l2 / 2 * sp.cos(q[0] + q[1])
    yc2 = l1 * sp.sin(q[0]) + l2 / 2 * sp.sin(q[0] + q[1])
    i1, i2 = m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12
    kin = (m1 * (rate(xc1) ** 2 + rate(yc1) ** 2) + i1 * w[0] ** 2
           + m2 * (rate(xc2) ** 2 + rate(yc2) ** 2) + i2 * (w[0] + w[1]) ** 2) / 2
    pot = g * (m1 * yc1 + m2 * yc2)
    lag = kin - pot
    eqs = []
    for i in range(2):
        p = sp.diff(lag, w[i])
        dpdt = sum(sp.diff(p, q[j]) * w[j] + sp.diff(p, w[j]) * a[j] for j in range(2))
        eqs.append(dpdt - sp.diff(lag, q[i]))
    f = sp.lambdify((*q, *w, *a, m1, m2, l1, l2, g), eqs, "math")
    return lambda *args: tuple(float(v) for v in f(*args))


def el_forward(par, state, tau=(0.0, 0.0), tau_d=(0.0, 0.0), b=(0.0, 0.0)):
    """qdd solving EL(q, w, qdd) + b w + tau_d = tau, with M and the bias read off EL."""
    el = euler_lagrange()
    q1, q2, w1, w2 = state
    pv = [par[k] for k in PARAM_NAMES]
    bias = np.array(el(q1, q2, w1, w2, 0.0, 0.0, *pv))
    m = np.column_stack([np.array(el(q1, q2, w1, w2, 1.0, 0.0, *pv)) - bias,
                         np.array(el(q1, q2, w1, w2, 0.0, 1.0, *pv)) - bias])
    rhs = np.array(tau) - np.array(tau_d) - np.array(b) * np.array([w1, w2]) - bias
    return np.linalg.solve(m, rhs)


# --- n links: centres of mass, energy; the 3-link Euler-Lagrange equations -----------

def com_positions_and_velocities(par, q, w):
    """COM position and velocity (complex) of each link, and each link's absolute rate."""
    pos, vel, rates = [], [], []
    joint = 0j
    joint_v = 0j
    phi = 0.0
    rate = 0.0
    for m, l, t, wi in zip(par.masses, par.lengths, q, w):
        phi += t
        rate += wi
        d = complex(math.cos(phi), math.sin(phi))
        pos.append(joint + 0.5 * l * d)
        vel.append(joint_v + 0.5 * l * 1j * rate * d)
        joint += l * d
        joint_v += l * 1j * rate * d
        rates.append(rate)
    return pos, vel, rates


def total_energy(par, state):
    n = par.n
    q, w = state[:n], state[n:]
    pos, vel, rates = com_positions_and_velocities(par, q, w)
    e = 0.0
    for m, l, c, v, r in zip(par.masses, par.lengths, pos, vel, rates):
        e += 0.5 * m * abs(v) ** 2 + 0.5 * (m * l * l / 12.0) * r * r + m * par.g * c.imag
    return e


@functools.lru_cache(maxsize=None)
def euler_lagrange3():
    """(M(q), C(q,w) w, G(q)) of the 3-link chain as plain-float functions.

    Lagrangian from the COM positions (sympy), EOM d/dt dL/dw - dL/dq = Q
    expanded symbolically; M = dQ/dqdd, G = Q at w = qdd = 0, C w = the rest.
    Arguments: (q1..q3, w1..w3, m1..m3, l1..l3, g).
    """
    import sympy as sp

    n = 3
    q = sp.symbols("q1:%d" % (n + 1), real=True)
    w = sp.symbols("w1:%d" % (n + 1), real=True)
    a = sp.symbols("a1:%d" % (n + 1), real=True)
    m = sp.symbols("m1:%d" % (n + 1), positive=True)
    l = sp.symbols("l1:%d" % (n + 1), positive=True)
    g = sp.Symbol("g", positive=True)

    def rate(expr):
        return sum(sp.diff(expr, q[j]) * w[j] for j in range(n))

    kin, pot = 0, 0
    jx, jy = 0, 0
    for i in range(n):
        phi = sum(q[: i + 1])
        xc = jx + l[i] / 2 * sp.cos(phi)
        yc = jy + l[i] / 2 * sp.sin(phi)
        wabs = sum(w[: i + 1])
        kin += (m[i] * (rate(xc) ** 2 + rate(yc) ** 2) + m[i] * l[i] ** 2 / 12 * wabs ** 2) / 2
        pot += g * m[i] * yc
        jx += l[i] * sp.cos(phi)
        jy += l[i] * sp.sin(phi)
    lag = kin - pot
    eqs = []
    for i in range(n):
        pm = sp.diff(lag, w[i])
        dpdt = sum(sp.diff(pm, q[j]) * w[j] + sp.diff(pm, w[j]) * a[j] for j in range(n))
        eqs.append(sp.expand(dpdt - sp.diff(lag, q[i])))
    zero_a = {ai: 0 for ai in a}
    zero_w = {wi: 0 for wi in w}
    mass = [[sp.diff(e, a[j]) for j in range(n)] for e in eqs]
    grav = [e.subs(zero_a).subs(zero_w) for e in eqs]
    cor = [sp.expand(e.subs(zero_a) - gv) for e, gv in zip(eqs, grav)]
    for c in cor:   # the velocity part is free of g and quadratic in w
        assert g not in c.free_symbols
    args = (*q, *w, *m, *l, g)
    fm = sp.lambdify(args, mass, "math")
    fc = sp.lambdify(args, cor, "math")
    fg = sp.lambdify(args, grav, "math")
    return fm, fc, fg


def el_args(par, q, w):
    return (*q, *w, *par.masses, *par.lengths, par.g)

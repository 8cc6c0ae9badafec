"""The n-link planar chain of uniform bars: parameters, dynamics, kinematics.

Plain Python, like plant_fmu.physics (the 2-link arm, whose conventions these
extend): it runs inside the 3-link plant and controller FMUs. The equations
are docs/models.md's, "The n-link chain"; the plant's integration runs the
fused dynamics of plant_fmu.fast (docs/models.md, "The fast paths").

Uniform bars (COM at l_i/2, I_i = m_i l_i^2 / 12), relative joint angles
(theta_1 from +x, theta_k relative to link k-1), gravity along -y, viscous
friction b_i, disturbance torques on the left of the EOM. q, w, tau are
sequences of n floats [rad, rad/s, N.m]; matrices are tuples of rows.
Absolute angles phi_i = sum_{p<=i} theta_p, e_i = e^{j phi_i}, absolute rates
W_i = sum_{p<=i} omega_p. The vector from joint k to the COM of link i >= k is
r_ik = sum_{k<=p<i} l_p e_p + (l_i/2) e_i, so the COM Jacobian column is
dc_i/dtheta_k = j r_ik, and with S_k = sum_{i>=k} m_i r_ik the terms follow
from one backward recursion over the links (composite bodies):
  M_kk = sum_{i>=k} (m_i |r_ik|^2 + I_i),  M_kp = M_pp + Re(conj(D_kp) S_p) (k < p,
         D_kp = sum_{k<=s<p} l_s e_s the vector from joint k to joint p)
  (C w)_k = sum_{i>=k} m_i Re(conj(j r_ik) a_i) = Im(sum_{i>=k} m_i conj(r_ik) a_i),
         a_i = -(sum_{s<i} l_s W_s^2 e_s + (l_i/2) W_i^2 e_i) the velocity-product
         acceleration of COM i (dJc_i/dt w); the rotation adds none (W_i linear in w)
  G_k = dV/dtheta_k = g Re(S_k),  V = g sum_i m_i Im(c_i)
"""

import cmath
import math

from . import fast, rk4

__all__ = [
    "ChainParams", "THREE_LINK_MASSES", "THREE_LINK_LENGTHS", "model_terms", "solve_spd",
    "forward_dynamics", "integrate", "tcp", "xi", "zeta", "jacobian", "jdot_w",
]

# The 3-link arm's nominal parameters: the plant's defaults and its controllers' model.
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
        # docs/models.md, "The n-link chain": uniform bars, I_i = m_i l_i^2 / 12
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


def model_terms(p, q, w):
    """(M, cw, gv): M(q) [kg.m^2] as n rows, C(q,w) w and G(q) [N.m] as n-tuples.

    # docs/models.md, "The n-link chain": M(q) qdd + C(q,w) w + G(q) (derivation in
    # this module's comment above: COM Jacobians j r_ik, composite-body recursion)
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
    return fast.ldl_substitute(low, d, list(r))


def forward_dynamics(p, q, w, tau, tau_d=None):
    """Joint accelerations qdd [rad/s^2] of the chain (an n x n solve; tau_d None: no disturbance).

    # docs/models.md, "The n-link chain": M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    """
    u = list(tau) if tau_d is None else [t - d for t, d in zip(tau, tau_d)]
    return tuple(fast.qdd_of(p)(p, q, w, u))


def integrate(p, state, tau, tau_d, h, max_step):
    """Integrate the chain over h [s] in ceil(h / max_step) equal RK4 substeps, inputs held.

    state = (theta_1..theta_n, omega_1..omega_n); tau, tau_d n-sequences (tau_d
    None: zero). Returns (state, failure) as physics.integrate does: failure is
    None, or (substep index, the non-finite state it produced) with state the
    last finite one. The dynamics are fast.qdd_of(p)'s.
    """
    return rk4.integrate(fast.qdd_of(p), p, p.n, state, tau, tau_d, h, max_step)


def _links(p, q):
    """l_i e^{j phi_i} [m] for each link, phi_i = sum_{p<=i} theta_p."""
    out = []
    phi = 0.0
    for li, t in zip(p.lengths, q):
        phi += t
        out.append(li * cmath.exp(1j * phi))
    return out


def tcp(p, q):
    """TCP position z_n = x + j y [m].  # docs/models.md, "The n-link chain": z_n = sum_i l_i e^{j phi_i}"""
    z = 0j
    for c in _links(p, q):
        z += c
    return z


def xi(p, q):
    """Complex Jacobian (xi_1..xi_n) [m/rad], zdot = xi^T w.

    # docs/models.md, "The n-link chain": xi_k = j sum_{i>=k} l_i e^{j phi_i}
    """
    links = _links(p, q)
    out = [0j] * p.n
    s = 0j
    for k in range(p.n - 1, -1, -1):
        s += links[k]
        out[k] = 1j * s
    return tuple(out)


def zeta(p, q, w):
    """Velocity-product term of zddot [m/s^2]: zddot = xi^T qdd + zeta.

    # docs/models.md, "The n-link chain": zeta = -sum_i l_i W_i^2 e^{j phi_i}, W_i = sum_{p<=i} omega_p
    """
    z = 0j
    rate = 0.0
    for c, wi in zip(_links(p, q), w):
        rate += wi
        z -= rate * rate * c
    return z


def jacobian(p, q):
    """Real 2 x n Jacobian (Re xi, Im xi) [m/rad] as two rows."""
    x = xi(p, q)
    return tuple(c.real for c in x), tuple(c.imag for c in x)


def jdot_w(p, q, w):
    """Jdot(q, w) w = (Re zeta, Im zeta) [m/s^2]."""
    zt = zeta(p, q, w)
    return zt.real, zt.imag

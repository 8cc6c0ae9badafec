"""The sliding-mode laws for an n-joint planar chain, as pure functions.

The laws of docs/models.md ("The n-joint CV-SMC", "The n-joint RV-SMC",
"Pseudo-inverse and null space"), in plain Python (math, cmath) like laws.py.
Every law takes the controller's NOMINAL model `p` (chain.ChainParams, no
friction), its gains, the measured state q, w (n-sequences [rad], [rad/s])
and the TCP reference, and returns (tau [N.m] as an n-tuple, diagnostics...,
flags), flags as in laws.py (GUARD_JACOBIAN / GUARD_REACH). Conventions
from docs/models.md, The 2-link controllers: Conventions: sign(0) = 0, gamma = 0 when sigma = 0.

With J the real 2 x n Jacobian [Re xi; Im xi] (docs/models.md, The n-link chain: Kinematics, the n-link xi),
J+ = J^T (J J^T)^-1 its right pseudo-inverse and N = I - J+ J the projector
onto its null space (the self-motion that leaves the TCP still). For n = 2,
away from singularity, J+ = J^-1 and N = 0, and the laws are laws.cv_smc
(simplified) and laws.rv_smc_cartesian (a test checks it to 1e-12).

Guard (GUARD_JACOBIAN): J+ becomes damped least squares J^T (J J^T + mu^2 I)^-1
when 1/cond(J) = s_min / s_max < laws.RHO_MIN, with laws.jacobian_inverse's
variable damping mu^2 = s0^2 - s_min^2, s0 = RHO_MIN s_max (continuous at the
threshold, bounded gain at the singularity).
"""

import math

from plant_fmu import chain

from .implicit import delay_ahead, implicit_switch
from .laws import GUARD_JACOBIAN, GUARD_REACH, RHO_MIN, sgn

__all__ = ["chain_reach", "chain_reach_flag", "pseudo_inverse", "null_projector", "null_motion",
           "null_speed", "cv_smc_chain", "rv_smc_chain", "chain_surface", "cv_smc_chain_implicit"]


def chain_reach(p):
    """Reachable annulus (r_min, r_max) [m] of the chain's TCP.

    r_max = sum l_i; r_min = max(0, 2 max l_i - sum l_i) (|l1 - l2| for n = 2).
    """
    total = sum(p.lengths)
    return max(0.0, 2.0 * max(p.lengths) - total), total


def chain_reach_flag(p, x_d, y_d):
    """GUARD_REACH if (x_d, y_d) [m] lies outside the annulus the nominal chain reaches, else 0."""
    r2 = x_d * x_d + y_d * y_d
    lo, hi = chain_reach(p)
    return GUARD_REACH if (r2 > hi * hi or r2 < lo * lo) else 0


def pseudo_inverse(jr, ji):
    """J+ of the real 2 x n Jacobian J = [jr; ji] [m/rad], guarded; returns (rows, guarded).

    rows: n pairs (J+_{k1}, J+_{k2}) [rad/m].
    docs/models.md, "Pseudo-inverse and null space": J+ = J^T (J J^T)^-1, damped least
    squares (laws.jacobian_inverse's guard) when 1/cond(J) < RHO_MIN.
    """
    a11 = a12 = a22 = 0.0          # J J^T (2 x 2, symmetric): its eigenvalues are s_max^2, s_min^2
    for r, i in zip(jr, ji):
        a11 += r * r
        a12 += r * i
        a22 += i * i
    det = a11 * a22 - a12 * a12     # s_max^2 s_min^2
    fro2 = a11 + a22                # s_max^2 + s_min^2
    smax2 = 0.5 * (fro2 + math.sqrt(max(fro2 * fro2 - 4.0 * det, 0.0)))
    smin2 = det / smax2
    s02 = RHO_MIN * RHO_MIN * smax2
    guarded = smin2 < s02
    if guarded:
        # damped least squares: J^T (J J^T + mu^2 I)^-1, mu^2 = s0^2 - s_min^2 (laws.jacobian_inverse)
        mu2 = s02 - smin2
        a11 += mu2
        a22 += mu2
        det = a11 * a22 - a12 * a12
    b11, b12, b22 = a22 / det, -a12 / det, a11 / det      # (J J^T [+ mu^2 I])^-1
    return tuple((r * b11 + i * b12, r * b12 + i * b22) for r, i in zip(jr, ji)), guarded


def null_projector(jp, jr, ji):
    """N = I - J+ J (n rows) from J+ (pseudo_inverse's rows) and J = [jr; ji].

    docs/models.md, "Pseudo-inverse and null space": N = I - J+ J, the null-space projector.
    """
    n = len(jr)
    return tuple(tuple((1.0 if a == b else 0.0) - (jp[a][0] * jr[b] + jp[a][1] * ji[b]) for b in range(n))
                 for a in range(n))


def null_motion(jp, jr, ji, w):
    """N w = w - J+ (J w) [rad/s]: the self-motion part of the joint rates w."""
    vx = vy = 0.0
    for r, i, wk in zip(jr, ji, w):
        vx += r * wk
        vy += i * wk
    return tuple(wk - (a * vx + b * vy) for wk, (a, b) in zip(w, jp))


def null_speed(p, q, w):
    """|N w| [rad/s]: the 2-norm of the self-motion part of the joint rates w at q (0 for n = 2).

    The joint speed that moves the chain without moving its TCP; J+ guarded as in pseudo_inverse.
    """
    xi = chain.xi(p, q)
    jr = [x.real for x in xi]
    ji = [x.imag for x in xi]
    jp, _ = pseudo_inverse(jr, ji)
    return math.sqrt(sum(v * v for v in null_motion(jp, jr, ji, w)))


def cv_smc_chain(p, lam, k, eps, d_null, q, w, z_d, zdot_d):
    """Complex-valued SMC of an n-joint chain. Returns (tau [N.m] n-tuple, sigma [m, complex], flags).

    lam [s] > 0, k [N] >= 0, eps [m] >= 0 (0: the pure unit-vector law),
    d_null [N.m.s/rad] >= 0 (0: no null-space damping); z_d, zdot_d: complex
    TCP reference [m, m/s]. With d_null = 0 the law inverts nothing, needs no
    guard and flags only an unreachable z_d (GUARD_REACH), as laws.cv_smc's
    simplified law; with d_null > 0 it uses J+ and flags GUARD_JACOBIAN too.
    """
    xi = chain.xi(p, q)
    z = -1j * xi[0]                     # docs/models.md, The n-link chain: Kinematics, xi_1 = j z_n (xi_k = j sum_{i>=k} l_i e^{j phi_i})
    zdot = 0j
    for x, wk in zip(xi, w):            # docs/models.md, The n-link chain: Kinematics, zdot = xi^T w
        zdot += x * wk
    # docs/models.md, The n-joint CV-SMC: sigma = (z - z_d) + lam (zdot - zdot_d)
    sigma = (z - z_d) + lam * (zdot - zdot_d)
    # docs/models.md, "The n-joint CV-SMC": gamma = Re(conj(sigma) xi) / max(|sigma|, eps), an n-vector;
    # gamma = 0 when sigma = 0
    mag = abs(sigma)
    if mag < eps:
        mag = eps
    if mag > 0.0:
        u = sigma.conjugate() * (-k / mag)     # tau = -k gamma = Re(u xi)
        tau = [(u * x).real for x in xi]
    else:
        tau = [0.0] * len(xi)
    flags = chain_reach_flag(p, z_d.real, z_d.imag)
    if d_null != 0.0:
        # docs/models.md, "The n-joint CV-SMC": tau = -k gamma - d_null N w (N = I - J+ J, J = [Re xi; Im xi])
        jr = [x.real for x in xi]
        ji = [x.imag for x in xi]
        jp, guarded = pseudo_inverse(jr, ji)
        nw = null_motion(jp, jr, ji, w)
        tau = [t - d_null * v for t, v in zip(tau, nw)]
        if guarded:
            flags |= GUARD_JACOBIAN
    return tuple(tau), sigma, flags


def rv_smc_chain(p, lam, k, eps, d_null, q, w, x_d, y_d, vx_d, vy_d, ax_d, ay_d, o1=0.0, o2=0.0):
    """Real-valued Cartesian SMC of an n-joint chain. Returns (tau [N.m] n-tuple, sigma1, sigma2 [m], flags).

    lam [s] > 0, k [m/s] >= 0, eps [m] >= 0 (0: sign law), d_null [1/s] >= 0
    (0: no null-space damping); o1, o2 [m]: an offset taken off sigma inside the sign
    only (laws.rv_smc_cartesian). With the exact model, sigmadot = -k sgn(sigma).
    flags: GUARD_JACOBIAN when J+ is damped (as laws.rv_smc_cartesian).
    """
    xi = chain.xi(p, q)
    zt = chain.zeta(p, q, w)    # docs/models.md, The n-link chain: Kinematics, Jdot w = (Re zeta, Im zeta)
    jr = [x.real for x in xi]           # docs/models.md, The n-link chain: Kinematics, J = [Re xi; Im xi], pdot = J w
    ji = [x.imag for x in xi]
    vx = vy = 0.0
    for r, i, wk in zip(jr, ji, w):
        vx += r * wk
        vy += i * wk
    evx, evy = vx - vx_d, vy - vy_d
    # docs/models.md, "The n-joint RV-SMC": e = p - p_d, sigma = e + lam (pdot - pdot_d);
    # p = (x, y) = (Im xi_1, -Re xi_1)
    s1 = (ji[0] - x_d) + lam * evx
    s2 = (-jr[0] - y_d) + lam * evy
    # docs/models.md, "The n-joint RV-SMC": Psi = (pdot - pdot_d) + lam (Jdot w - pdd_d); r = Psi + k sgn(sigma)
    r1 = evx + lam * (zt.real - ax_d) + k * sgn(s1 - o1, eps)
    r2 = evy + lam * (zt.imag - ay_d) + k * sgn(s2 - o2, eps)
    jp, guarded = pseudo_inverse(jr, ji)
    # docs/models.md, "The n-joint RV-SMC": qdd_cmd = -J+ (Psi + k sgn(sigma)) / lam - d_null N w
    qdd = [-(a * r1 + b * r2) / lam for a, b in jp]
    if d_null != 0.0:
        nw = null_motion(jp, jr, ji, w)
        qdd = [v - d_null * x for v, x in zip(qdd, nw)]
    # docs/models.md, "The n-joint RV-SMC": tau = M qdd_cmd + C w + G (nominal model)
    mm, cw, gv = chain.model_terms(p, q, w)
    tau = tuple(sum(mij * v for mij, v in zip(row, qdd)) + c + g for row, c, g in zip(mm, cw, gv))
    return tau, s1, s2, GUARD_JACOBIAN if guarded else 0


def _surface_terms(p, q, w):
    """(xi, J rows (jr, ji), M^-1 J^T columns (xr, xim), C w + G, zdot) of the chain at q, w."""
    xi = chain.xi(p, q)
    jr = [x.real for x in xi]
    ji = [x.imag for x in xi]
    mm, cw, gv = chain.model_terms(p, q, w)
    xr = chain.solve_spd(mm, jr)                 # M^-1 J^T, column by column
    xim = chain.solve_spd(mm, ji)
    zdot = sum((x * wk for x, wk in zip(xi, w)), 0j)
    return xi, jr, ji, xr, xim, [c + g for c, g in zip(cw, gv)], zdot


def chain_surface(p, lam, q, w, zdot_d, zddot_d):
    """(D, R) of the chain's TCP surface sigma = e + lam edot (both n-joint laws'): sigma' = D + R tau.

    docs/models.md, "Implicit sliding modes": D = Psi - lam J M^-1 (C w + G), R = lam J M^-1 (2 x n);
    zdot_d, zddot_d the complex reference velocity and acceleration.
    """
    xi, jr, ji, xr, xim, n, zdot = _surface_terms(p, q, w)
    psi = (zdot - zdot_d) + lam * (chain.zeta(p, q, w) - zddot_d)
    return ((psi.real - lam * sum(a * b for a, b in zip(xr, n)), psi.imag - lam * sum(a * b for a, b in zip(xim, n))),
            (tuple(lam * a for a in xr), tuple(lam * a for a in xim)))


def cv_smc_chain_implicit(p, lam, k, d_null, h, sent, q, w, z_d, zdot_d, zddot_d, ahead=False):
    """The n-joint CV-SMC with the implicit switching value. Returns (tau n-tuple [N.m], sigma, flags, step).

    As implicit.cv_smc_implicit (sent: the torques sent, step for box_step with `ahead`); the
    null-space damping torque tau_0 = -d_null N w stays as in the explicit law, and its effect on
    sigma enters the step's drift: D - lam J M^-1 tau_0 (D = Psi - lam J M^-1 (C w + G)).
    J is 2 x n, J M^-1 J^T still 2 x 2 SPD.
    """
    tau0, sigma, flags = cv_smc_chain(p, lam, 0.0, 0.0, d_null, q, w, z_d, zdot_d)
    xi, jr, ji, xr, xim, n, zdot = _surface_terms(p, q, w)
    lam1 = lam * sum(a * b for a, b in zip(jr, xr))
    lam2 = lam * sum(a * b for a, b in zip(jr, xim))
    lam3 = lam * sum(a * b for a, b in zip(ji, xim))
    psi = (zdot - zdot_d) + lam * (chain.zeta(p, q, w) - zddot_d)
    rest = [v - t for v, t in zip(n, tau0)]     # C w + G minus the null-space torque
    drift = (h * (psi.real - lam * sum(a * b for a, b in zip(xr, rest))),
             h * (psi.imag - lam * sum(a * b for a, b in zip(xim, rest))))
    st = (sigma.real + drift[0], sigma.imag + drift[1])
    step = None
    if sent or ahead:
        full = (psi.real - lam * sum(a * b for a, b in zip(xr, n)), psi.imag - lam * sum(a * b for a, b in zip(xim, n)))
        rows = (tuple(lam * a for a in xr), tuple(lam * a for a in xim))
        ahead1, ahead2 = delay_ahead(h, full, rows, sent) if sent else (0.0, 0.0)
        st = (st[0] + ahead1, st[1] + ahead2)
        step = ((sigma.real + h * full[0] + ahead1, sigma.imag + h * full[1] + ahead2),
                tuple(tuple(h * r for r in row) for row in rows))
    u = implicit_switch(lam1, lam2, lam3, st, h * k)
    tau = tuple(t - k * (r * u[0] + i * u[1]) for t, r, i in zip(tau0, jr, ji))
    return tau, sigma, flags, step if ahead else None

"""The spatial sliding-mode laws (quaternion CV-SMC, 6-joint RV-SMC) as pure functions.

docs/models.md, "The quaternion CV-SMC" and "The 6-joint RV-SMC". Plain Python
like laws.py. The `*_terms` functions take the nominal model's terms as
arguments (tool pose p [m] and quaternion, the 6 x n Jacobian J of the
spatial contract, G, M, C w + G, Jdot w), the measured joint rates w
[rad/s], the reference `ref` (a pose_references.PoseReference: p, v, a, q, w, aw),
the gains and the orientation sign s of the last sample (None: not set yet,
initialise from eta); `quat_smc` and `rv_smc6` compute those terms from a
plant_fmu.spatial.SpatialChain and the joint angles q, all from one
spatial.forward pass (one forward kinematics a step).
Both return (tau n-tuple [N.m], s, diagnostics, flags), diagnostics as
DIAGNOSTICS, flags as laws.py (guards.GUARD_JACOBIAN, GUARD_REACH).

Frames: the error quaternion is q_e = q q_d* = (eta, v), v in the base frame,
and w_e = omega - omega_d in the base frame, so sigma_o and J_o (rows 3-5 of
J) live in the base frame (the docs derive it from q_d* q in the desired frame).
"""

import math

from plant_fmu import quaternion as quat
from plant_fmu import spatial

from .guards import GUARD_JACOBIAN, GUARD_REACH, RHO_MIN, sgn

__all__ = ["DIAGNOSTICS", "GAIN_NAMES", "reach", "reach_flag", "canonical_sign", "hysteresis_sign",
           "orientation_error", "surfaces", "quat_smc_terms", "quat_smc", "rv_smc6_terms", "rv_smc6", "rv_smc_redundant_terms", "rv_smc_redundant",
           "guarded_solve", "pseudo_solve",
           "symmetric_eigenvalues"]

DIAGNOSTICS = (
    ("sigma_p", "m", "|sigma_p|, the norm of the position sliding surface"),
    ("sigma_o", "rad", "|sigma_o|, the norm of the orientation sliding surface"),
    ("e_p", "m", "|p - p_d|, the tool point's position error"),
    ("e_o", "rad", "rotation angle of the orientation error q q_d*, in [0, pi]"),
    ("eta", "1", "scalar part of the error quaternion q q_d*"),
    ("s", "1", "orientation sign s = sgn(eta) with hysteresis (+1 or -1): the way the tool turns"),
)


GAIN_NAMES = ("lam_p", "k_p", "lam_o", "k_o", "eps_p", "eps_o", "delta")   # the order the laws take them


def reach(chain):
    """(shoulder [m] 3-tuple, radius [m]): every tool point lies within radius of the shoulder.

    The shoulder is the origin of joint 1's frame (fixed in the base frame); the radius
    the sum of the offsets from there to the tool point (triangle inequality: an upper bound).
    """
    radius = sum(quat.norm(j.origin_xyz) for j in chain.joints[1:]) + quat.norm(chain.tool_xyz)
    return tuple(chain.joints[0].origin_xyz), radius


def reach_flag(chain, p_d):
    """GUARD_REACH if the reference point p_d [m] is farther from the shoulder than the reach, else 0."""
    shoulder, radius = reach(chain)
    return GUARD_REACH if quat.norm(quat.sub(p_d, shoulder)) > radius else 0


def canonical_sign(eta, v):
    """sgn(eta), and for eta = 0 the sign of v's first non-zero component (+1 if v = 0).

    docs/models.md, "The quaternion CV-SMC": q and -q give opposite signs, so s v is the same.
    """
    if eta > 0.0:
        return 1.0
    if eta < 0.0:
        return -1.0
    for c in v:
        if c != 0.0:
            return 1.0 if c > 0.0 else -1.0
    return 1.0


def hysteresis_sign(eta, v, s, delta):
    """The orientation sign after this sample: +1 once eta > delta, -1 once eta < -delta, else s.

    s = None (not set yet) starts from canonical_sign(eta, v).
    """
    if s is None:
        s = canonical_sign(eta, v)
    if eta > delta:
        return 1.0
    if eta < -delta:
        return -1.0
    return s


def orientation_error(q, q_d):
    """(eta, v): the error quaternion q q_d* (q_d normalised), v in the base frame."""
    n = quat.norm(q_d[1:]) ** 2 + q_d[0] * q_d[0]
    if not n > 0.0:
        raise ValueError("the reference quaternion (qw_ref, qx_ref, qy_ref, qz_ref) = %r is not a rotation" % (q_d,))
    e = quat.mul(q, quat.conj(quat.normalize(q_d)))
    return e[0], (e[1], e[2], e[3])


def _rows_times(jac, rows, w):
    return tuple(sum(a * b for a, b in zip(jac[r], w)) for r in rows)


def surfaces(lam_p, lam_o, delta, p, q, jac, w, ref, s):
    """Both sliding surfaces: (sigma_p [m], sigma_o [rad], s, eta, v, pdot_err, omega, e_p).

    docs/models.md, "The quaternion CV-SMC": sigma_p = e_p + lam_p (pdot - pdot_d),
    sigma_o = lam_o (omega - omega_d) + s v, q q_d* = (eta, v).
    """
    pdot = _rows_times(jac, (0, 1, 2), w)
    omega = _rows_times(jac, (3, 4, 5), w)
    e_p = quat.sub(p, ref.p)
    ev = quat.sub(pdot, ref.v)
    sigma_p = quat.add(e_p, quat.scale(lam_p, ev))
    eta, v = orientation_error(q, ref.q)
    s = hysteresis_sign(eta, v, s, delta)
    sigma_o = quat.add(quat.scale(lam_o, quat.sub(omega, ref.w)), quat.scale(s, v))
    return sigma_p, sigma_o, s, eta, v, ev, omega, e_p


def _diagnostics(sigma_p, sigma_o, e_p, eta, v, s):
    # the shorter-way angle of the error rotation: 2 atan2(|v|, |eta|) in [0, pi]
    return (quat.norm(sigma_p), quat.norm(sigma_o), quat.norm(e_p),
            2.0 * math.atan2(quat.norm(v), abs(eta)), eta, s)


def _unit_force(k, sigma, eps):
    """-k sigma / max(|sigma|, eps), 0 when sigma = 0."""
    mag = quat.norm(sigma)
    if mag < eps:
        mag = eps
    return quat.scale(-k / mag, sigma) if mag > 0.0 else (0.0, 0.0, 0.0)


def quat_smc_terms(gains, p, q, jac, grav, w, ref, s):
    """The quaternion CV-SMC on the model's terms. Returns (tau, s, diagnostics, flags = 0).

    gains = (lam_p [s], k_p [N], lam_o [s], k_o [N.m], eps_p [m], eps_o [rad], delta);
    grav = G(q) [N.m]. docs/models.md, "The quaternion CV-SMC":
    tau = -k_p J_p^T sigma_p / max(|sigma_p|, eps_p) - k_o J_o^T sigma_o / max(|sigma_o|, eps_o) + G.
    """
    lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta = gains
    sigma_p, sigma_o, s, eta, v, _, _, e_p = surfaces(lam_p, lam_o, delta, p, q, jac, w, ref, s)
    fp = _unit_force(k_p, sigma_p, eps_p)
    fo = _unit_force(k_o, sigma_o, eps_o)
    f = fp + fo
    tau = tuple(sum(jac[r][i] * f[r] for r in range(6)) + grav[i] for i in range(len(w)))
    return tau, s, _diagnostics(sigma_p, sigma_o, e_p, eta, v, s), 0


def quat_smc(chain, gains, q, w, ref, s):
    """The quaternion CV-SMC of the nominal chain at joint angles q [rad], rates w [rad/s]."""
    # one kinematics pass: the tool pose, J and G all read from it
    data = spatial.forward(chain, q)
    tau, s, diag, _ = quat_smc_terms(gains, data.p, data.quat, data.jacobian(), data.gravity(), w, ref, s)
    return tau, s, diag, reach_flag(chain, ref.p)


def rv_smc6_terms(gains, p, q, jac, jdot_w, mass, bias, w, ref, s):
    """The 6-joint RV-SMC on the model's terms. Returns (tau, s, diagnostics, flags).

    gains = (lam_p [s], k_p [m/s], lam_o [s], k_o [rad/s], eps_p [m], eps_o [rad], delta);
    bias = C w + G [N.m]. docs/models.md, "The 6-joint RV-SMC": the task acceleration that
    makes sigma' = -k sgn(sigma) per component, qdd = J^-1 (a - Jdot w) (guarded),
    tau = M qdd + C w + G.
    """
    lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta = gains
    rhs, s, diag = _task_acceleration(lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta, p, q, jac, jdot_w, w, ref, s)
    qdd, guarded = guarded_solve(jac, rhs)
    tau = tuple(sum(m * a for m, a in zip(row, qdd)) + b for row, b in zip(mass, bias))
    return tau, s, diag, GUARD_JACOBIAN if guarded else 0


def _task_acceleration(lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta, p, q, jac, jdot_w, w, ref, s):
    """(a - Jdot w, s, diagnostics): what J qdd must be for sigma' = -k sgn(sigma).

    docs/models.md, "The 6-joint RV-SMC": a_p = pdd_d - ((pdot - pdot_d) + k_p sgn(sigma_p)) / lam_p,
    a_o = omegadot_d - (s vdot + k_o sgn(sigma_o)) / lam_o.
    """
    sigma_p, sigma_o, s, eta, v, ev, omega, e_p = surfaces(lam_p, lam_o, delta, p, q, jac, w, ref, s)
    # a_p = pdd_d - ((pdot - pdot_d) + k_p sgn(sigma_p)) / lam_p
    a_p = tuple(ref.a[i] - (ev[i] + k_p * sgn(sigma_p[i], eps_p)) / lam_p for i in range(3))
    # vdot = (eta (omega - omega_d) + (omega + omega_d) x v) / 2, v of q q_d* in the base frame
    w_d = ref.w
    we = quat.sub(omega, w_d)
    vdot = quat.scale(0.5, quat.add(quat.scale(eta, we), quat.cross(quat.add(omega, w_d), v)))
    # a_o = omegadot_d - (s vdot + k_o sgn(sigma_o)) / lam_o
    a_o = tuple(ref.aw[i] - (s * vdot[i] + k_o * sgn(sigma_o[i], eps_o)) / lam_o for i in range(3))
    rhs = tuple(a - b for a, b in zip(a_p + a_o, jdot_w))
    return rhs, s, _diagnostics(sigma_p, sigma_o, e_p, eta, v, s)


def rv_smc_redundant_terms(gains, p, q, jac, jdot_w, mass, bias, w, ref, s):
    """The RV-SMC of an arm of n > 6 joints on the model's terms. Returns (tau, s, diagnostics, flags).

    gains = (lam_p [s], k_p [m/s], lam_o [s], k_o [rad/s], eps_p [m], eps_o [rad], delta,
    d_null [1/s]). docs/models.md, "The redundant RV-SMC": the task acceleration a of the 6-joint
    law, qdd = J+ (a - Jdot w) - d_null N w with J+ = J^T (J J^T)^-1 (damped near singularity,
    pseudo_solve) and N = I - J+ J, computed as qdd = J+ (a - Jdot w + d_null J w) - d_null w;
    tau = M qdd + C w + G.
    """
    lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta, d_null = gains
    rhs, s, diag = _task_acceleration(lam_p, k_p, lam_o, k_o, eps_p, eps_o, delta, p, q, jac, jdot_w, w, ref, s)
    if d_null != 0.0:
        rhs = tuple(b + d_null * v for b, v in zip(rhs, _rows_times(jac, range(6), w)))
    x, guarded = pseudo_solve(jac, rhs)
    qdd = tuple(a - d_null * v for a, v in zip(x, w)) if d_null != 0.0 else x
    tau = tuple(sum(m * a for m, a in zip(row, qdd)) + b for row, b in zip(mass, bias))
    return tau, s, diag, GUARD_JACOBIAN if guarded else 0


def rv_smc6(chain, gains, q, w, ref, s):
    """The 6-joint RV-SMC of the nominal chain at joint angles q [rad], rates w [rad/s]."""
    # one kinematics pass: the tool pose, J, Jdot w, M and C w + G all read from it
    data = spatial.forward(chain, q, w)
    mass, bias = data.model_terms()
    tau, s, diag, flags = rv_smc6_terms(gains, data.p, data.quat, data.jacobian(), data.jdot_w(), mass, bias,
                                        w, ref, s)
    return tau, s, diag, flags | reach_flag(chain, ref.p)


def rv_smc_redundant(chain, gains, q, w, ref, s):
    """The RV-SMC of a nominal chain of n > 6 joints at joint positions q, rates w."""
    # one kinematics pass, as rv_smc6
    data = spatial.forward(chain, q, w)
    mass, bias = data.model_terms()
    tau, s, diag, flags = rv_smc_redundant_terms(gains, data.p, data.quat, data.jacobian(), data.jdot_w(), mass,
                                                 bias, w, ref, s)
    return tau, s, diag, flags | reach_flag(chain, ref.p)


# --- the guarded inverse: docs/models.md, "The 6-joint RV-SMC" -----------------------------------

def _inverse(a):
    """Inverse of a square matrix by Gauss-Jordan with partial pivoting, or None if singular."""
    n = len(a)
    m = [list(row) + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(a)]
    for c in range(n):
        pivot = max(range(c, n), key=lambda r: abs(m[r][c]))
        if m[pivot][c] == 0.0:
            return None
        m[c], m[pivot] = m[pivot], m[c]
        inv = 1.0 / m[c][c]
        row = [x * inv for x in m[c]]
        m[c] = row
        for r in range(n):
            f = m[r][c]
            if r != c and f != 0.0:
                m[r] = [x - f * y for x, y in zip(m[r], row)]
    return [row[n:] for row in m]


def symmetric_eigenvalues(a, sweeps=50):
    """Eigenvalues of a symmetric matrix (cyclic Jacobi rotations), ascending."""
    n = len(a)
    m = [list(row) for row in a]
    for _ in range(sweeps):
        off = sum(m[i][j] * m[i][j] for i in range(n) for j in range(n) if i != j)
        if off <= 1e-30 * sum(m[i][i] * m[i][i] for i in range(n)) or off == 0.0:
            break
        for i in range(n - 1):
            for j in range(i + 1, n):
                if m[i][j] == 0.0:
                    continue
                theta = (m[j][j] - m[i][i]) / (2.0 * m[i][j])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(n):              # columns i, j
                    mki, mkj = m[k][i], m[k][j]
                    m[k][i], m[k][j] = c * mki - sn * mkj, sn * mki + c * mkj
                for k in range(n):              # rows i, j
                    mik, mjk = m[i][k], m[j][k]
                    m[i][k], m[j][k] = c * mik - sn * mjk, sn * mik + c * mjk
    return sorted(m[i][i] for i in range(n))


def guarded_solve(jac, b):
    """x = J^-1 b for a square J, guarded; returns (x, guarded).

    docs/models.md, "The 6-joint RV-SMC": exact while 1/cond(J) >= RHO_MIN (first the cheap
    bound 1/cond(J) >= 1/(|J|_F |J^-1|_F), else the singular values from J J^T's eigenvalues);
    below it damped least squares J^T (J J^T + mu^2 I)^-1 b, mu^2 = s0^2 - s_min^2,
    s0 = RHO_MIN s_max (laws.jacobian_inverse's guard).
    """
    inv = _inverse(jac)
    fro = math.sqrt(sum(x * x for row in jac for x in row))
    if inv is not None:
        fro_inv = math.sqrt(sum(x * x for row in inv for x in row))
        exact = tuple(sum(k * x for k, x in zip(row, b)) for row in inv)
        if fro * fro_inv * RHO_MIN <= 1.0:
            return exact, False
    jjt = [[sum(x * y for x, y in zip(ri, rj)) for rj in jac] for ri in jac]
    eig = symmetric_eigenvalues(jjt)
    smax2, smin2 = eig[-1], max(eig[0], 0.0)
    s02 = RHO_MIN * RHO_MIN * smax2
    if inv is not None and smin2 >= s02:
        return exact, False
    mu2 = s02 - smin2
    for i in range(len(jjt)):
        jjt[i][i] += mu2
    y = spatial.solve(jjt, b)
    n = len(jac[0])
    return tuple(sum(jac[r][c] * y[r] for r in range(len(jac))) for c in range(n)), True


def pseudo_solve(jac, b):
    """x = J+ b for a wide J (m x n, n > m), J+ = J^T (J J^T)^-1, guarded; returns (x, guarded).

    docs/models.md, "The redundant RV-SMC": guarded_solve's guard on J J^T: exact while
    1/cond(J) >= RHO_MIN (first the cheap bound cond(J J^T) <= |J J^T|_F |(J J^T)^-1|_F, else the
    eigenvalues of J J^T, the squared singular values); below it damped least squares
    J^T (J J^T + mu^2 I)^-1 b, mu^2 = s0^2 - s_min^2, s0 = RHO_MIN s_max.
    """
    jjt = [[sum(x * y for x, y in zip(ri, rj)) for rj in jac] for ri in jac]
    inv = _inverse(jjt)
    guarded = True
    if inv is not None:
        fro = math.sqrt(sum(x * x for row in jjt for x in row))
        fro_inv = math.sqrt(sum(x * x for row in inv for x in row))
        # cond(J)^2 = cond(J J^T) <= fro fro_inv
        guarded = fro * fro_inv * RHO_MIN * RHO_MIN > 1.0
    if guarded:
        eig = symmetric_eigenvalues(jjt)
        smax2, smin2 = eig[-1], max(eig[0], 0.0)
        s02 = RHO_MIN * RHO_MIN * smax2
        guarded = inv is None or smin2 < s02
        if guarded:
            mu2 = s02 - smin2
            damped = [[v + (mu2 if i == j else 0.0) for j, v in enumerate(row)] for i, row in enumerate(jjt)]
            inv = _inverse(damped)
    y = tuple(sum(k * x for k, x in zip(row, b)) for row in inv)
    return tuple(sum(jac[r][c] * y[r] for r in range(len(jac))) for c in range(len(jac[0]))), guarded

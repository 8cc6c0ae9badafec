"""Dynamics of the spatial chain (plant_fmu.spatial_chain): RNEA, CRBA, Cholesky, RK4.

Plain Python, unrolled 3-vectors. Every link's spatial inertia is taken about the
base frame's origin in the base frame's axes (mass m, first moment h = m c,
rotational inertia I_O), so composite inertias are plain sums and a joint's
motion subspace is S_k = (z_k, o_k x z_k) (angular, linear at the base origin), a
prismatic joint's S_k = (0, z_k). RNEA and CRBA are written for any S_k, so only the
subspaces differ between the kinds.
The equations are docs/models.md's, "The spatial chain":
  M(q) qdd + C(q,w) w + G(q) + diag(b) w + tau_d = tau.
"""

import math

from . import rk4
from .spatial_chain import kinematics

__all__ = ["mass_matrix", "bias", "gravity", "inverse_dynamics", "forward_dynamics", "model_terms",
           "integrate", "solve", "energy", "setup", "gravity_of", "model_terms_of"]


def _bodies(chain, mats, origins):
    """Per link, (m, hx, hy, hz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz): its spatial inertia about the base origin.

    # docs/models.md, "The spatial chain": h = m o + R h_l, I_O = R J_l R^T + m (|o|^2 E - o o^T)
    #   + 2 (o . h') E - o h'^T - h' o^T, with h' = R h_l and J_l about the link's origin
    """
    out = []
    for m, (lx, ly, lz), (jxx, jxy, jxz, jyy, jyz, jzz), r, (ox, oy, oz) in zip(
            chain.body_mass, chain.body_moment, chain.body_inertia, mats, origins):
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
        hx = r0 * lx + r1 * ly + r2 * lz
        hy = r3 * lx + r4 * ly + r5 * lz
        hz = r6 * lx + r7 * ly + r8 * lz
        # A = R J (rows), then R J R^T's upper triangle
        a0, a1, a2 = r0 * jxx + r1 * jxy + r2 * jxz, r0 * jxy + r1 * jyy + r2 * jyz, r0 * jxz + r1 * jyz + r2 * jzz
        a3, a4, a5 = r3 * jxx + r4 * jxy + r5 * jxz, r3 * jxy + r4 * jyy + r5 * jyz, r3 * jxz + r4 * jyz + r5 * jzz
        a6, a7, a8 = r6 * jxx + r7 * jxy + r8 * jxz, r6 * jxy + r7 * jyy + r8 * jyz, r6 * jxz + r7 * jyz + r8 * jzz
        oo = ox * ox + oy * oy + oz * oz
        oh2 = 2.0 * (ox * hx + oy * hy + oz * hz)
        out.append((m, m * ox + hx, m * oy + hy, m * oz + hz,
                    a0 * r0 + a1 * r1 + a2 * r2 + m * (oo - ox * ox) + oh2 - 2.0 * ox * hx,
                    a0 * r3 + a1 * r4 + a2 * r5 - m * ox * oy - ox * hy - hx * oy,
                    a0 * r6 + a1 * r7 + a2 * r8 - m * ox * oz - ox * hz - hx * oz,
                    a3 * r3 + a4 * r4 + a5 * r5 + m * (oo - oy * oy) + oh2 - 2.0 * oy * hy,
                    a3 * r6 + a4 * r7 + a5 * r8 - m * oy * oz - oy * hz - hy * oz,
                    a6 * r6 + a7 * r7 + a8 * r8 + m * (oo - oz * oz) + oh2 - 2.0 * oz * hz))
    return out


def _subspaces(origins, axes):
    """Per joint, S_k = (zx, zy, zz, o x z) at the base origin."""
    return [(zx, zy, zz, oy * zz - oz * zy, oz * zx - ox * zz, ox * zy - oy * zx)
            for (ox, oy, oz), (zx, zy, zz) in zip(origins, axes)]


def _subspaces_prismatic(chain, origins, axes):
    """_subspaces of a chain with a prismatic joint: S_k = (0, z_k) for those (a slide along z_k
    moves every point alike, turning nothing).

    # docs/models.md, "The spatial chain": S_k = (z_k, o_k x z_k), a prismatic joint's S_k = (0, z_k)
    """
    out = _subspaces(origins, axes)
    for k, slides in enumerate(chain.prismatic):
        if slides:
            zx, zy, zz = axes[k]
            out[k] = (0.0, 0.0, 0.0, zx, zy, zz)
    return out


def _crba(bodies, subspaces):
    """M(q) [kg.m^2] as n lists: composite inertias C_k = sum_{i>=k} I_i, M_ik = S_i . (C_k S_k), i <= k."""
    n = len(bodies)
    rows = [[0.0] * n for _ in range(n)]
    m = hx = hy = hz = ixx = ixy = ixz = iyy = iyz = izz = 0.0
    for k in range(n - 1, -1, -1):
        b = bodies[k]
        m += b[0]
        hx += b[1]
        hy += b[2]
        hz += b[3]
        ixx += b[4]
        ixy += b[5]
        ixz += b[6]
        iyy += b[7]
        iyz += b[8]
        izz += b[9]
        wx, wy, wz, vx, vy, vz = subspaces[k]
        # F = C S: L = I w + h x v, p = m v + w x h
        lx = ixx * wx + ixy * wy + ixz * wz + hy * vz - hz * vy
        ly = ixy * wx + iyy * wy + iyz * wz + hz * vx - hx * vz
        lz = ixz * wx + iyz * wy + izz * wz + hx * vy - hy * vx
        px = m * vx + wy * hz - wz * hy
        py = m * vy + wz * hx - wx * hz
        pz = m * vz + wx * hy - wy * hx
        rk = rows[k]
        for i in range(k + 1):
            s = subspaces[i]
            mik = s[0] * lx + s[1] * ly + s[2] * lz + s[3] * px + s[4] * py + s[5] * pz
            rows[i][k] = mik
            rk[i] = mik
    return rows


def _rnea(bodies, subspaces, w, qdd, g):
    """Joint torques [N.m] (forces [N] at prismatic joints) of M qdd + C w + G (qdd None: zero),
    gravity g along -z, no friction.

    # docs/models.md, "The spatial chain": V_k = V_k-1 + S_k w_k, A_k = A_k-1 + S_k qdd_k + V_k x S_k w_k
    #   (A_0 = (0, 0, 0, 0, 0, g)), f_k = I_k A_k + V_k x* I_k V_k, tau_k = S_k . sum_{i>=k} f_i
    """
    n = len(bodies)
    forces = [None] * n
    vwx = vwy = vwz = vvx = vvy = vvz = 0.0
    awx = awy = awz = avx = avy = 0.0
    avz = g
    for k in range(n):
        sx, sy, sz, tx, ty, tz = subspaces[k]
        wk = w[k]
        # V_k-1 x S_k w_k (V_k x S_k = V_k-1 x S_k), then V_k
        awx += wk * (vwy * sz - vwz * sy)
        awy += wk * (vwz * sx - vwx * sz)
        awz += wk * (vwx * sy - vwy * sx)
        avx += wk * (vwy * tz - vwz * ty + vvy * sz - vvz * sy)
        avy += wk * (vwz * tx - vwx * tz + vvz * sx - vvx * sz)
        avz += wk * (vwx * ty - vwy * tx + vvx * sy - vvy * sx)
        if qdd is not None:
            a = qdd[k]
            awx, awy, awz, avx, avy, avz = awx + a * sx, awy + a * sy, awz + a * sz, avx + a * tx, avy + a * ty, avz + a * tz
        vwx, vwy, vwz, vvx, vvy, vvz = vwx + wk * sx, vwy + wk * sy, vwz + wk * sz, vvx + wk * tx, vvy + wk * ty, vvz + wk * tz
        m, hx, hy, hz, ixx, ixy, ixz, iyy, iyz, izz = bodies[k]
        # I A and I V: L = I w + h x v, p = m v + w x h
        fl_x = ixx * awx + ixy * awy + ixz * awz + hy * avz - hz * avy
        fl_y = ixy * awx + iyy * awy + iyz * awz + hz * avx - hx * avz
        fl_z = ixz * awx + iyz * awy + izz * awz + hx * avy - hy * avx
        fp_x = m * avx + awy * hz - awz * hy
        fp_y = m * avy + awz * hx - awx * hz
        fp_z = m * avz + awx * hy - awy * hx
        ml_x = ixx * vwx + ixy * vwy + ixz * vwz + hy * vvz - hz * vvy
        ml_y = ixy * vwx + iyy * vwy + iyz * vwz + hz * vvx - hx * vvz
        ml_z = ixz * vwx + iyz * vwy + izz * vwz + hx * vvy - hy * vvx
        mp_x = m * vvx + vwy * hz - vwz * hy
        mp_y = m * vvy + vwz * hx - vwx * hz
        mp_z = m * vvz + vwx * hy - vwy * hx
        # V x* (L, p) = (w x L + v x p, w x p)
        forces[k] = (fl_x + vwy * ml_z - vwz * ml_y + vvy * mp_z - vvz * mp_y,
                     fl_y + vwz * ml_x - vwx * ml_z + vvz * mp_x - vvx * mp_z,
                     fl_z + vwx * ml_y - vwy * ml_x + vvx * mp_y - vvy * mp_x,
                     fp_x + vwy * mp_z - vwz * mp_y,
                     fp_y + vwz * mp_x - vwx * mp_z,
                     fp_z + vwx * mp_y - vwy * mp_x)
    tau = [0.0] * n
    fa = fb = fc = fd = fe = ff = 0.0
    for k in range(n - 1, -1, -1):
        f = forces[k]
        fa, fb, fc, fd, fe, ff = fa + f[0], fb + f[1], fc + f[2], fd + f[3], fe + f[4], ff + f[5]
        s = subspaces[k]
        tau[k] = s[0] * fa + s[1] * fb + s[2] * fc + s[3] * fd + s[4] * fe + s[5] * ff
    return tau


def setup(chain, mats, origins, axes):
    """(bodies, subspaces): the dynamics' view of one kinematics pass (spatial_chain.kinematics' mats,
    origins, axes), so that a caller who has them (spatial.forward's data) does not compute them again."""
    if chain.any_prismatic:
        return _bodies(chain, mats, origins), _subspaces_prismatic(chain, origins, axes)
    return _bodies(chain, mats, origins), _subspaces(origins, axes)


def _setup(chain, q):
    _, mats, origins, axes = kinematics(chain, q)
    return setup(chain, mats, origins, axes)


def mass_matrix(chain, q):
    """M(q) [kg.m^2], n rows (CRBA)."""
    return tuple(tuple(r) for r in _crba(*_setup(chain, q)))


def bias(chain, q, w):
    """C(q, w) w + G(q) [N.m] (RNEA at qdd = 0), no friction."""
    bodies, subspaces = _setup(chain, q)
    return tuple(_rnea(bodies, subspaces, w, None, chain.g))


def gravity(chain, q):
    """G(q) [N.m]."""
    return gravity_of(chain, _setup(chain, q))


def gravity_of(chain, terms):
    """G [N.m] from setup()'s (bodies, subspaces): RNEA at w = qdd = 0."""
    bodies, subspaces = terms
    return tuple(_rnea(bodies, subspaces, (0.0,) * chain.n, None, chain.g))


def inverse_dynamics(chain, q, w, qdd):
    """The joint torques tau [N.m] giving qdd with no disturbance: M qdd + C w + G + diag(b) w."""
    bodies, subspaces = _setup(chain, q)
    tau = _rnea(bodies, subspaces, w, qdd, chain.g)
    return tuple(t + b * wk for t, b, wk in zip(tau, chain.friction, w))


def model_terms(chain, q, w):
    """(M, bias) in one kinematics pass: M(q) [kg.m^2] as n rows, C w + G [N.m] (no friction)."""
    return model_terms_of(chain, _setup(chain, q), w)


def model_terms_of(chain, terms, w):
    """(M, C w + G) as model_terms, from setup()'s (bodies, subspaces) at q and the rates w [rad/s]."""
    bodies, subspaces = terms
    return tuple(tuple(r) for r in _crba(bodies, subspaces)), tuple(_rnea(bodies, subspaces, w, None, chain.g))


def _cholesky_solve(a, r):
    """Solve a x = r for symmetric positive definite a (rows; the lower triangle is read), a = L L^T."""
    n = len(r)
    low = [[0.0] * n for _ in range(n)]
    sqrt = math.sqrt
    for j in range(n):
        lj = low[j]
        s = a[j][j]
        for k in range(j):
            s -= lj[k] * lj[k]
        d = sqrt(s)
        lj[j] = d
        for i in range(j + 1, n):
            li = low[i]
            s = a[i][j]
            for k in range(j):
                s -= li[k] * lj[k]
            li[j] = s / d
    x = list(r)
    for i in range(n):
        li = low[i]
        s = x[i]
        for k in range(i):
            s -= li[k] * x[k]
        x[i] = s / li[i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= low[k][i] * x[k]
        x[i] = s / low[i][i]
    return x


def solve(m, b):
    """x with M x = b for a symmetric positive definite M (rows), by Cholesky; a tuple.

    A matrix that is not positive definite raises ValueError (math domain error) or
    ZeroDivisionError.
    """
    return tuple(_cholesky_solve(m, b))


def _qdd(chain, q, w, u):
    """qdd [rad/s^2] with M qdd = u - C w - G - diag(b) w, u = tau - tau_d, as a list."""
    return _qdd_of(chain, _setup(chain, q), w, u)


def _qdd_of(chain, terms, w, u):
    """_qdd from setup()'s (bodies, subspaces) at q."""
    bodies, subspaces = terms
    rhs = _rnea(bodies, subspaces, w, None, chain.g)
    rhs = [ui - ri - b * wi for ui, ri, b, wi in zip(u, rhs, chain.friction, w)]
    return _cholesky_solve(_crba(bodies, subspaces), rhs)


def forward_dynamics(chain, q, w, tau, tau_d=None):
    """Joint accelerations qdd [rad/s^2] (tau_d None: no disturbance).

    # docs/models.md, "The spatial chain": M(q) qdd + C(q,w) w + G(q) + diag(b) w + tau_d = tau
    """
    u = list(tau) if tau_d is None else [t - d for t, d in zip(tau, tau_d)]
    return tuple(_qdd(chain, q, w, u))


def integrate(chain, state, tau, tau_d, h, max_step, start=None):
    """Integrate over h [s] in ceil(h / max_step) equal RK4 substeps, inputs held.

    state = (theta_1..theta_n, omega_1..omega_n); tau, tau_d n-sequences (tau_d None: zero).
    Returns (state, failure) as plant_fmu.chain.integrate does (its substeps, rk4.integrate):
    failure is None, or (substep index, the non-finite state it produced) with state the last
    finite one. start: setup()'s (bodies, subspaces) at state's angles, if the caller has them
    (the plant, from its outputs' kinematics): the first RK4 stage, at state, takes them instead
    of a kinematics pass of its own.
    """
    fd = _qdd
    if start is not None:
        pending = [start]

        def fd(chain, q, w, u):
            # rk4's first call is the first stage, at state's angles; every later one has its own q
            return _qdd_of(chain, pending.pop() if pending else _setup(chain, q), w, u)
    return rk4.integrate(fd, chain, chain.n, state, tau, tau_d, h, max_step)


def energy(chain, q, w):
    """Kinetic plus potential energy [J]: w^T M w / 2 + g sum_k m_k c_k,z (potential zero at z = 0)."""
    bodies, subspaces = _setup(chain, q)
    rows = _crba(bodies, subspaces)
    kinetic = 0.5 * sum(w[i] * rows[i][k] * w[k] for i in range(chain.n) for k in range(chain.n))
    return kinetic + chain.g * sum(b[3] for b in bodies)

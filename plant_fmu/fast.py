"""The fast paths of the plant's dynamics: the reference functions fused for speed.

The plant evaluates its dynamics four times per RK4 substep, and these loops
are its whole cost, so each function here fuses reference functions into one
pass with the parameters in locals (docs/models.md, "The fast paths").

Their rule: a fast path performs the same floating-point operations, in the
same order, as the reference it fuses, so its results are the same bits
(tests/plant/test_fast.py checks each, signed zeros and special values
included). `arm_rk4` is the 2-link arm's classical RK4 step on its forward
dynamics (the references: tests/support/physics_reference.py's rk4_step and
forward_dynamics); `chain3_qdd` is `chain_qdd` unrolled for three links.
`chain_qdd` itself is chain.model_terms' composite-body recursion and
chain.solve_spd's LDL^T in real arithmetic: the same equations as those
complex-valued references, equal to them to rounding (checked to 1e-13), not
bit for bit, and the plant's definition of the n-link dynamics.
"""

import math

__all__ = ["arm_rk4", "chain_qdd", "chain3_qdd", "ldl_substitute", "qdd_of"]


def arm_rk4(p, state, u1, u2, dt, n):
    """n classical RK4 steps of dt [s] of the 2-link arm (physics.ArmParams p), u = tau - tau_d held.

    Returns (state, failure) as physics.integrate does.
    # docs/models.md, The 2-link arm: EOM, M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    """
    hh = 0.5 * dt
    h6 = dt / 6.0
    a1c, a2c, a3c, hc, g1c, g2c, b1, b2 = p.a1, p.a2, p.a3, p.hc, p.g1c, p.g2c, p.b1, p.b2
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


def ldl_substitute(low, d, x):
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


def chain_qdd(p, q, w, u):
    """qdd [rad/s^2] solving M qdd = u - diag(b) w - C w - G (u = tau - tau_d), as a list.

    # docs/models.md, "The n-link chain": M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau
    chain.model_terms' recursion in real arithmetic, then chain.solve_spd's LDL^T.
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
    # lower triangle of M (row b, columns a < b), then LDL^T as in chain.solve_spd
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
    return ldl_substitute(low, d, rhs)


def chain3_qdd(p, q, w, u):
    """chain_qdd for three links, unrolled: the same operations in the same order (additions of
    0.0 included: they turn -0.0 into 0.0 as the loop's sums from 0.0 do), about three times faster.

    # docs/models.md, "The n-link chain": M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau (n = 3)
    """
    l0, l1, l2 = p.lengths
    m0, m1, m2 = p.masses
    i0, i1, i2 = p.inertias
    f0, f1, f2 = p.friction
    g = p.g
    cos, sin = math.cos, math.sin
    q0, q1, q2 = q
    w0, w1, w2 = w
    # forward pass (chain_qdd's loop: phi, rate and the joint accelerations from 0.0)
    phi, rate = 0.0 + q0, 0.0 + w0
    lx0, ly0 = l0 * cos(phi), l0 * sin(phi)
    ww = rate * rate
    ax0, ay0 = 0.0 - ww * (0.5 * lx0), 0.0 - ww * (0.5 * ly0)
    jx, jy = 0.0 - ww * lx0, 0.0 - ww * ly0
    phi, rate = phi + q1, rate + w1
    lx1, ly1 = l1 * cos(phi), l1 * sin(phi)
    ww = rate * rate
    ax1, ay1 = jx - ww * (0.5 * lx1), jy - ww * (0.5 * ly1)
    jx, jy = jx - ww * lx1, jy - ww * ly1
    phi, rate = phi + q2, rate + w2
    lx2, ly2 = l2 * cos(phi), l2 * sin(phi)
    ww = rate * rate
    ax2, ay2 = jx - ww * (0.5 * lx2), jy - ww * (0.5 * ly2)
    # backward pass, k = 2, 1, 0 (mu, S, T, U, M_kk accumulated from 0.0)
    hx, hy = 0.5 * lx2, 0.5 * ly2
    sx2, sy2 = m2 * hx + 0.0 + 0.0 * lx2, m2 * hy + 0.0 + 0.0 * ly2
    u2 = m2 * (hx * ay2 - hy * ax2) + 0.0 + (lx2 * 0.0 - ly2 * 0.0)
    d2 = (i2 + m2 * (hx * hx + hy * hy) + 0.0 + 2.0 * (lx2 * 0.0 + ly2 * 0.0) + l2 * l2 * 0.0)
    r2 = u[2] - f2 * w2 - u2 - g * sx2
    mu, tnx, tny = 0.0 + m2, 0.0 + m2 * ax2, 0.0 + m2 * ay2
    hx, hy = 0.5 * lx1, 0.5 * ly1
    sx1, sy1 = m1 * hx + sx2 + mu * lx1, m1 * hy + sy2 + mu * ly1
    u1 = m1 * (hx * ay1 - hy * ax1) + u2 + (lx1 * tny - ly1 * tnx)
    d1 = (i1 + m1 * (hx * hx + hy * hy) + d2 + 2.0 * (lx1 * sx2 + ly1 * sy2) + l1 * l1 * mu)
    r1 = u[1] - f1 * w1 - u1 - g * sx1
    mu, tnx, tny = mu + m1, tnx + m1 * ax1, tny + m1 * ay1
    hx, hy = 0.5 * lx0, 0.5 * ly0
    sx0 = m0 * hx + sx1 + mu * lx0
    u0 = m0 * (hx * ay0 - hy * ax0) + u1 + (lx0 * tny - ly0 * tnx)
    d0 = (i0 + m0 * (hx * hx + hy * hy) + d1 + 2.0 * (lx0 * sx1 + ly0 * sy1) + l0 * l0 * mu)
    r0 = u[0] - f0 * w0 - u0 - g * sx0
    # the lower triangle of M
    dx, dy = 0.0 + lx0, 0.0 + ly0
    a10 = d1 + (dx * sx1 + dy * sy1)
    dx, dy = 0.0 + lx1, 0.0 + ly1
    a21 = d2 + (dx * sx2 + dy * sy2)
    dx, dy = dx + lx0, dy + ly0
    a20 = d2 + (dx * sx2 + dy * sy2)
    # LDL^T (chain.solve_spd's order)
    l10, l20 = a10 / d0, a20 / d0
    d1 = d1 - l10 * l10 * d0
    l21 = (a21 - l20 * l10 * d0) / d1
    s = d2 - l20 * l20 * d0
    d2 = s - l21 * l21 * d1
    # L D L^T x = r (ldl_substitute's order)
    x1 = r1 - l10 * r0
    x2 = r2 - l20 * r0 - l21 * x1
    x2 = x2 / d2
    x1 = x1 / d1 - l21 * x2
    x0 = r0 / d0 - l10 * x1 - l20 * x2
    return [x0, x1, x2]


def qdd_of(p):
    """The fused dynamics for chain.ChainParams p: unrolled for three links, else the loop."""
    return chain3_qdd if p.n == 3 else chain_qdd

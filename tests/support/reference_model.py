"""Independent reference implementations for tests: the four laws in numpy, from docs/models.md.

Written from docs/models.md (The 2-link arm, The 2-link controllers and one section per law) without calling controller_fmus, so
a test comparing an FMU with these compares two implementations. The
nominal model (M, C w, G) is written here in matrix form too.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

NOMINAL = dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81)


def model(q, w, m1, m2, l1, l2, g):
    """(M, C(q,w) w, G) of docs/models.md, The 2-link arm, as numpy arrays."""
    I1, I2 = m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M = np.array([[m1 * l1 ** 2 / 4 + I1 + m2 * (l1 ** 2 + l2 ** 2 / 4 + l1 * l2 * c2) + I2,
                   m2 * (l2 ** 2 / 4 + l1 * l2 * c2 / 2) + I2],
                  [m2 * (l2 ** 2 / 4 + l1 * l2 * c2 / 2) + I2, m2 * l2 ** 2 / 4 + I2]])
    h = m2 * l1 * l2 * s2 / 2
    Cw = np.array([-h * (2 * w[0] * w[1] + w[1] ** 2), h * w[0] ** 2])
    G = np.array([(m1 * l1 / 2 + m2 * l1) * g * math.cos(q[0]) + m2 * g * l2 / 2 * math.cos(q[0] + q[1]),
                  m2 * g * l2 / 2 * math.cos(q[0] + q[1])])
    return M, Cw, G


def kinematics(q, w, l1, l2):
    """(z, xi, zeta) complex: TCP, complex Jacobian (2,), velocity-product term."""
    e1, e12 = np.exp(1j * q[0]), np.exp(1j * (q[0] + q[1]))
    z = l1 * e1 + l2 * e12
    xi = 1j * np.array([l1 * e1 + l2 * e12, l2 * e12])
    zeta = -(l1 * w[0] ** 2 * e1 + l2 * (w[0] + w[1]) ** 2 * e12)
    return z, xi, zeta


def real_jacobian(xi):
    return np.array([xi.real, xi.imag])


def ik(x, y, l1, l2):
    c = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    q2 = math.acos(min(1.0, max(-1.0, c)))
    return np.array([math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2)), q2])


def joint_reference(p, v, a, l1, l2):
    """q_d, qd_d, qdd_d from a TCP reference (docs/models.md, The joint-space reference: J(q_d)^-1 ...)."""
    qd = ik(p[0], p[1], l1, l2)
    _, xi, _ = kinematics(qd, np.zeros(2), l1, l2)
    J = real_jacobian(xi)
    qd_d = np.linalg.solve(J, v)
    _, _, zeta = kinematics(qd, qd_d, l1, l2)
    qdd_d = np.linalg.solve(J, a - np.array([zeta.real, zeta.imag]))
    return qd, qd_d, qdd_d


def cv_smc(q, w, p, v, a, lam, k, eps=0.0, law="simplified", nominal=NOMINAL):
    """CV-SMC: returns (tau, sigma)."""
    z, xi, zeta = kinematics(q, w, nominal["l1"], nominal["l2"])
    zd, vd, ad = complex(*p), complex(*v), complex(*a)
    zdot = xi @ w
    sigma = (z - zd) + lam * (zdot - vd)
    den = max(abs(sigma), eps)
    gamma = np.zeros(2) if den == 0 else (np.conj(sigma) * xi).real / den
    tau = -k * gamma
    if law == "equivalent":
        M, Cw, G = model(q, w, **nominal)
        psi = (zdot - vd) + lam * (zeta - ad)
        row = xi @ np.linalg.inv(M)                # xi^T M^-1, complex (2,)
        A = np.array([row.real, row.imag])
        rhs = -psi / lam
        tau = tau + Cw + G + np.linalg.solve(A, [rhs.real, rhs.imag])
    return tau, sigma


def rv_smc(q, w, p, v, a, lam, k, eps=0.0, space="cartesian", nominal=NOMINAL):
    """RV-SMC: returns (tau, sigma (2,))."""
    M, Cw, G = model(q, w, **nominal)
    sat = (lambda s: np.sign(s)) if eps == 0 else (lambda s: np.clip(s / eps, -1, 1))
    if space == "cartesian":
        z, xi, zeta = kinematics(q, w, nominal["l1"], nominal["l2"])
        J = real_jacobian(xi)
        pos = np.array([z.real, z.imag])
        vel = J @ w
        sigma = (pos - p) + lam * (vel - v)
        psi = (vel - v) + lam * (np.array([zeta.real, zeta.imag]) - a)
        Gi = np.linalg.inv(lam * J)
        return -M @ Gi @ psi + Cw + G - k * M @ Gi @ sat(sigma), sigma
    qd, qd_d, qdd_d = joint_reference(p, v, a, nominal["l1"], nominal["l2"])
    sigma = (q - qd) + lam * (w - qd_d)
    return M @ (qdd_d - (w - qd_d) / lam) + Cw + G - (k / lam) * M @ sat(sigma), sigma


def pid(q, w, p, v, a, integral, gains, nominal=NOMINAL):
    """PID with feedback linearisation; integral = int e2 before this sample. Returns (tau, e2)."""
    M, Cw, G = model(q, w, **nominal)
    qd, qd_d, _ = joint_reference(p, v, a, nominal["l1"], nominal["l2"])
    e, edot = qd - q, qd_d - w
    vv = np.array([gains["Kp1"] * e[0] + gains["Kd1"] * edot[0],
                   gains["Kp2"] * e[1] + gains["Ki2"] * integral + gains["Kd2"] * edot[1]])
    return M @ vv + Cw + G, e[1]


def sfc(q, w, p, v, a, integrals, gains, nominal=NOMINAL):
    """State feedback with feedback linearisation. Returns (tau, (ex, ey))."""
    M, Cw, G = model(q, w, **nominal)
    z, _, _ = kinematics(q, w, nominal["l1"], nominal["l2"])
    ex, ey = z.real - p[0], z.imag - p[1]
    vv = -np.array([gains["K11"] * w[0] + gains["K12"] * ex + gains["Ki1"] * integrals[0],
                    gains["K21"] * w[1] + gains["K22"] * ey + gains["Ki2"] * integrals[1]])
    return M @ vv + Cw + G, (ex, ey)


def closed_loop(controller, params, q0, ref, t, plant=NOMINAL, rtol=1e-10, delay=False, hold=1, rk4=False):
    """Monolithic sampled-data loop: law at t_k, solve_ivp over [t_k, t_k+1] with tau held.

    delay=True models a Jacobi master: over [t_k, t_k+1] the torque computed
    at t_(k-1) is applied (over [t_0, t_1] the one of the initial state).
    hold: the law is evaluated at k % hold == 0 only and its torque held over
    [t_k, t_k+hold] (its integrals advance by hold steps then); rk4: the plant
    is integrated by one classical RK4 step per interval (the plant FMU's
    scheme at max_step = h) instead of solve_ivp.

    controller: "cv_smc" | "rv_smc" | "pid" | "sfc"; params: its gains (and eps,
    law, space); ref(k) -> (p, v, a) numpy arrays at t_k. Returns (x, y, tau1, tau2) arrays
    over t (tau on row k is the one held over [t_k, t_k+1]; last row computed at t_N).
    """
    from plant_fmu import physics

    arm = physics.ArmParams(plant["m1"], plant["m2"], plant["l1"], plant["l2"], plant["g"])
    state = np.array([q0[0], q0[1], 0.0, 0.0])
    n = len(t)
    out = np.zeros((n, 4))
    integ = np.zeros(2)
    previous = None  # the torque of the previous sample (delay=True)
    for k in range(n):
        q, w = state[:2], state[2:]
        p, v, a = ref(k)
        z = physics.tcp(arm, state[0], state[1])
        if k % hold:    # between the controller's samples: its torque is held
            out[k] = (z.real, z.imag, tau[0], tau[1])
            if k < n - 1:
                state = _interval(arm, state, tau, t[k], t[k + 1], rtol, rk4)
            continue
        if controller == "cv_smc":
            tau, _ = cv_smc(q, w, p, v, a, params["lam"], params["k"], params.get("eps", 0.0),
                            params.get("law", "simplified"))
        elif controller == "rv_smc":
            tau, _ = rv_smc(q, w, p, v, a, params["lam"], params["k"], params.get("eps", 0.0),
                            params.get("space", "cartesian"))
        elif controller == "pid":
            tau, e2 = pid(q, w, p, v, a, integ[1], params)
        else:
            tau, e = sfc(q, w, p, v, a, integ, params)
        held = tau if not delay or k == 0 else previous
        previous = tau
        tau = held
        out[k] = (z.real, z.imag, tau[0], tau[1])
        if k == n - 1:
            break
        h = hold * (t[k + 1] - t[k])
        if controller == "pid":
            integ[1] += e2 * h
        elif controller == "sfc":
            integ += np.array(e) * h
        state = _interval(arm, state, tau, t[k], t[k + 1], rtol, rk4)
    return out.T


def _interval(arm, state, tau, t0, t1, rtol, rk4):
    """The plant's state at t1 [s] from state at t0 with tau held."""
    from support.physics_reference import forward_dynamics, rk4_step

    u1, u2 = float(tau[0]), float(tau[1])
    if rk4:
        return np.array(rk4_step(arm, tuple(state), u1, u2, 0.0, 0.0, t1 - t0))

    def rhs(_, s):
        return [s[2], s[3], *forward_dynamics(arm, s[0], s[1], s[2], s[3], u1, u2)]

    return solve_ivp(rhs, (t0, t1), state, method="DOP853", rtol=rtol, atol=1e-12).y[:, -1]

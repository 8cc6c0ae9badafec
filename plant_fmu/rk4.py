"""The classical RK4 substepping every plant shares: a step h in equal substeps, inputs held.

The n-link planar chain (plant_fmu.chain) and the spatial chain (plant_fmu.spatial_dynamics)
integrate their forward dynamics with `integrate`; the 2-link arm's fused step
(plant_fmu.fast.arm_rk4) takes its substep count from `substep_count`. Its own module so that
an FMU ships the integrator without the planar or the spatial models (docs/models.md, "The
fast paths").
"""

import math

__all__ = ["substep_count", "integrate"]


def substep_count(h, max_step):
    """The number of equal RK4 substeps of a step h [s]: ceil(h / max_step), at least 1."""
    # A relative slack of 1e-12 keeps h = n * max_step, rounded up by one ulp, at n substeps.
    return max(1, math.ceil(h / max_step * (1.0 - 1e-12)))



def integrate(fd, p, n, state, tau, tau_d, h, max_step):
    """Integrate an n-joint model over h [s] in substep_count(h, max_step) equal classical RK4
    substeps, inputs held: fd(p, q, w, u) -> qdd, u = tau - tau_d (a list; tau_d None: zero).

    state = (q_1..q_n, w_1..w_n). Returns (state, failure): failure is None, or (substep index,
    the non-finite state it produced) with state the last finite one.
    """
    nsub = substep_count(h, max_step)
    dt = h / nsub
    hh = 0.5 * dt
    h6 = dt / 6.0
    u = list(tau) if tau_d is None else [t - d for t, d in zip(tau, tau_d)]
    isfinite = math.isfinite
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

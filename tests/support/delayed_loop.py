"""A monolithic sampled loop of the 2-link arm, a torque limit and an encoder d samples late, for the
implicit laws' delay tests: the prediction with the torques applied against one with the switching values.

The plant is physics.integrate (RK4 substeps of 0.1 ms) with the torque held over each controller
step h; the controller at t_k reads the state of t_k-d and its torque, clipped to tau_max, acts at
once. No FMU, no master: the loop the FMUs' run must agree with, written out.
"""

import math

from controller_fmus import implicit
from plant_fmu import devices, physics

P = physics.ArmParams()
START = (8.0 * math.pi / 9.0, math.pi / 12.0, 0.0, 0.0)      # thesis-notes: the regulation start
TARGET = physics.tcp_xy(P, math.pi / 6.0, math.pi / 3.0)      # and its target, FK exactly


def switching_value_step(lam, k, h, sent_u, state, z_d):
    """The CV-SMC's implicit step predicting over the switching values sent as if each acted in full:
    st = sigma_k + (d + 1) h D_k - h k Lam sum(u_sent). Returns (tau1, tau2, u)."""
    th1, th2, w1, w2 = state
    xi1, xi2 = physics.xi(P, th1, th2)
    sigma = (-1j * xi1 - z_d) + lam * (xi1 * w1 + xi2 * w2)
    (d1, d2), ((r11, r12), (r21, r22)) = implicit.cartesian_surface(P, lam, th1, th2, w1, w2, 0.0, 0.0, 0.0, 0.0)
    j11, j12, j21, j22 = xi1.real, xi2.real, xi1.imag, xi2.imag
    lam1, lam2, lam3 = r11 * j11 + r12 * j12, r11 * j21 + r12 * j22, r21 * j21 + r22 * j22   # Lam = R J^T
    o1, o2 = sum(u[0] for u in sent_u), sum(u[1] for u in sent_u)
    steps = len(sent_u) + 1
    st = (sigma.real + steps * h * d1 - h * k * (lam1 * o1 + lam2 * o2),
          sigma.imag + steps * h * d2 - h * k * (lam2 * o1 + lam3 * o2))
    u = implicit.implicit_switch(lam1, lam2, lam3, st, h * k)
    return -k * (j11 * u[0] + j21 * u[1]), -k * (j12 * u[0] + j22 * u[1]), u


def encoder(state, last, counts, h):
    """The angles quantised to 2 pi / counts (devices.quantise_angle, the Encoder's; counts 0: exact) and the
    rates as their backward difference over h from the last quantised angles (last None: the true rates)."""
    if not counts:
        return state
    q1, q2 = (devices.quantise_angle(v, counts) for v in state[:2])
    if last is None:
        return q1, q2, state[2], state[3]
    return q1, q2, (q1 - last[0]) / h, (q2 - last[1]) / h


def run(prediction, stop=2.0, h=1e-3, tau_max=5.0, delay=1, lam=0.05, k=750.0, saturation="clip", counts=0):
    """(times, TCP errors |e| [m], applied torques) of the regulation loop at the controller's samples.

    prediction "applied": implicit.cv_smc_implicit over the torques applied (the FMUs' law);
    "switching": switching_value_step over the switching values sent. counts: the encoder's
    (0: exact angles and rates; else quantised angles, rates by backward difference)."""
    z_d = complex(*TARGET)
    state = START
    seen = [encoder(START, None, counts, h)] * (delay + 1)
    sent_tau, sent_u = [(0.0, 0.0)] * delay, [(0.0, 0.0)] * delay
    times, errors, torques = [], [], []
    for i in range(int(round(stop / h))):
        th1, th2, w1, w2 = seen[0]
        if prediction == "applied":
            tau1, tau2, _, _, step = implicit.cv_smc_implicit(P, lam, k, False, h, tuple(sent_tau), th1, th2, w1, w2,
                                                              z_d, 0j, 0j, saturation == "bounded")
            tau = (tau1, tau2)
            if step is not None and max(abs(tau1), abs(tau2)) > tau_max:
                tau = implicit.box_step(step[0], step[1], tau_max, tuple(min(max(v, -tau_max), tau_max) for v in tau))
        else:
            tau1, tau2, u = switching_value_step(lam, k, h, sent_u, seen[0], z_d)
            tau = (tau1, tau2)
            sent_u = (sent_u + [u])[1:] if delay else sent_u
        tau = tuple(min(max(v, -tau_max), tau_max) for v in tau)
        sent_tau = (sent_tau + [tau])[1:] if delay else sent_tau
        times.append(i * h)
        x, y = physics.tcp_xy(P, state[0], state[1])
        errors.append(math.hypot(x - TARGET[0], y - TARGET[1]))
        torques.append(tau)
        state, failure = physics.integrate(P, state, tau[0], tau[1], 0.0, 0.0, h, 1e-4)
        assert failure is None
        seen = seen[1:] + [encoder(state, seen[-1], counts, h)]
    return times, errors, torques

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
START = (8.0 * math.pi / 9.0, math.pi / 12.0, 0.0, 0.0)      # docs/models.md, Where the implementation departs from the thesis: the regulation start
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


def lag_step(lam, k, h, lag, sent, modelled, state, z_d):
    """The CV-SMC's implicit step predicting through a first-order motor lag (time constant lag [s]) it
    models: over a sample the motor applies c + beta (a - c), c the command held, a its torque at the
    sample's start, beta = (lag / h)(1 - exp(-h / lag)); a advances to c + (a - c) exp(-h / lag).
    sent: the commands sent, modelled: the modelled motor torque when the oldest of them was sent.
    Returns (tau1, tau2, the modelled motor torque at this sample)."""
    th1, th2, w1, w2 = state
    alpha, beta = math.exp(-h / lag), (lag / h) * (1.0 - math.exp(-h / lag))
    xi1, xi2 = physics.xi(P, th1, th2)
    sigma = (-1j * xi1 - z_d) + lam * (xi1 * w1 + xi2 * w2)
    (d1, d2), rows = implicit.cartesian_surface(P, lam, th1, th2, w1, w2, 0.0, 0.0, 0.0, 0.0)
    a, felt = modelled, [0.0, 0.0]
    for c in sent:                               # the torque the motor gives over each sample in the line
        felt = [f + ci + beta * (ai - ci) for f, ci, ai in zip(felt, c, a)]
        a = tuple(ci + (ai - ci) * alpha for ci, ai in zip(c, a))
    # sigma where this command acts, with the motor's own part beta a of its first sample
    st = [si + h * ((len(sent) + 1) * di + sum(r * (f + beta * ai) for r, f, ai in zip(row, felt, a)))
          for si, di, row in zip((sigma.real, sigma.imag), (d1, d2), rows)]
    j11, j12, j21, j22 = xi1.real, xi2.real, xi1.imag, xi2.imag
    (r11, r12), (r21, r22) = rows
    g = 1.0 - beta                              # the share of this command that acts in its first sample
    lam1, lam2, lam3 = g * (r11 * j11 + r12 * j12), g * (r11 * j21 + r12 * j22), g * (r21 * j21 + r22 * j22)
    u = implicit.implicit_switch(lam1, lam2, lam3, tuple(st), h * k)
    return -k * (j11 * u[0] + j21 * u[1]), -k * (j12 * u[0] + j22 * u[1]), a


def _motor(state, command, torque, h, lag, substeps=10):
    """The plant over h with a first-order motor (lag [s], 0: none) from torque towards the held command,
    in substeps with the motor's mean torque over each: (state, the motor's torque at the end)."""
    if lag <= 0.0:
        new, failure = physics.integrate(P, state, command[0], command[1], 0.0, 0.0, h, 1e-4)
        assert failure is None
        return new, command
    dt = h / substeps
    alpha, beta = math.exp(-dt / lag), (lag / dt) * (1.0 - math.exp(-dt / lag))
    for _ in range(substeps):
        mean = [c + beta * (a - c) for c, a in zip(command, torque)]
        state, failure = physics.integrate(P, state, mean[0], mean[1], 0.0, 0.0, dt, dt)
        assert failure is None
        torque = tuple(c + (a - c) * alpha for c, a in zip(command, torque))
    return state, torque


def run(prediction, stop=2.0, h=1e-3, tau_max=5.0, delay=1, lam=0.05, k=750.0, saturation="clip", counts=0,
        lag=0.0):
    """(times, TCP errors |e| [m], applied torques) of the regulation loop at the controller's samples.

    prediction "applied": implicit.cv_smc_implicit over the torques applied (the FMUs' law);
    "switching": switching_value_step over the switching values sent; "lag": lag_step, modelling the
    motor's lag. counts: the encoder's (0: exact angles and rates; else quantised angles, rates by
    backward difference); lag [s]: the motor's first-order lag (0: none)."""
    z_d = complex(*TARGET)
    state = START
    seen = [encoder(START, None, counts, h)] * (delay + 1)
    sent_tau, sent_u = [(0.0, 0.0)] * delay, [(0.0, 0.0)] * delay
    times, errors, torques = [], [], []
    motor = modelled = (0.0, 0.0)
    for i in range(int(round(stop / h))):
        th1, th2, w1, w2 = seen[0]
        if prediction == "applied":
            tau1, tau2, _, _, step = implicit.cv_smc_implicit(P, lam, k, False, h, tuple(sent_tau), th1, th2, w1, w2,
                                                              z_d, 0j, 0j, saturation == "bounded")
            tau = (tau1, tau2)
            if step is not None and max(abs(tau1), abs(tau2)) > tau_max:
                tau = implicit.box_step(step[0], step[1], tau_max, tuple(min(max(v, -tau_max), tau_max) for v in tau))
        elif prediction == "lag":
            tau1, tau2, now = lag_step(lam, k, h, lag, tuple(sent_tau), modelled, seen[0], z_d)
            tau = (tau1, tau2)
        else:
            tau1, tau2, u = switching_value_step(lam, k, h, sent_u, seen[0], z_d)
            tau = (tau1, tau2)
            sent_u = (sent_u + [u])[1:] if delay else sent_u
        tau = tuple(min(max(v, -tau_max), tau_max) for v in tau)
        if prediction == "lag":    # the modelled motor torque when the line's oldest command was sent
            oldest = sent_tau[0] if delay else tau
            modelled = tuple(c + (a - c) * math.exp(-h / lag) for c, a in zip(oldest, modelled))
        sent_tau = (sent_tau + [tau])[1:] if delay else sent_tau
        times.append(i * h)
        x, y = physics.tcp_xy(P, state[0], state[1])
        errors.append(math.hypot(x - TARGET[0], y - TARGET[1]))
        torques.append(tau)
        state, motor = _motor(state, tau, motor, h, lag)
        seen = seen[1:] + [encoder(state, seen[-1], counts, h)]
    return times, errors, torques


def late(result, t_from=1.0):
    """(RMS |e| [m], torque total variation per second, infinity norm [N.m/s]) from t_from [s] of a run."""
    t, e, tau = result
    after = [i for i, ti in enumerate(t) if ti >= t_from]
    tv = sum(max(abs(tau[i + 1][0] - tau[i][0]), abs(tau[i + 1][1] - tau[i][1])) for i in after[:-1])
    return math.sqrt(sum(e[i] ** 2 for i in after) / len(after)), tv / (t[after[-1]] - t[after[0]])


if __name__ == "__main__":
    # PYTHONPATH=. python tests/support/delayed_loop.py: the table of docs/models.md, "Implicit sliding modes"
    print("| encoder | motor lag | prediction | saturation | RMS \\|e\\| 1-3 s [mm] | torque TV 1-3 s [N.m/s] |")
    print("|---|---|---|---|---|---|")
    for enc in (0, 2 ** 17):
        for lag_s, how, sat in ((0.0, "applied", "clip"), (0.0, "applied", "bounded"), (0.0, "switching", "clip"),
                                (1e-3, "applied", "clip"), (1e-3, "lag", "clip")):
            rms, tv = late(run(how, stop=3.0, counts=enc, lag=lag_s, saturation=sat))
            print("| %s | %s | %s | %s | %.3g | %.4g |" % ("exact" if not enc else "%d counts" % enc,
                                                          "%g ms" % (lag_s * 1e3) if lag_s else "none", how, sat,
                                                          rms * 1e3, tv))

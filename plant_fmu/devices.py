"""The encoder's and the actuator's models as plain functions: quantisers, the rate estimator,
the low-pass, the drive's saturation, slew limit and lag, and a delay line.

Every stage is one function of values and parameters, with no state of its own: the FMUs
(plant_fmu.encoder, plant_fmu.actuator) keep the state and pass it in. The formulas and the
order of the stages: docs/models.md, "Encoder and actuator".
"""

import math

TWO_PI = 2.0 * math.pi
RATE_MODES = ("exact", "difference")


# --- the encoder --------------------------------------------------------------------------

def quantise_angle(theta, counts):
    """The angle [rad] an incremental encoder of `counts` counts per revolution reads: the edge at
    or below it, q floor(theta / q) with q = 2 pi / counts; counts = 0: theta itself.

    docs/models.md, "Encoder and actuator": theta_q = q floor(theta / q).
    """
    if counts == 0:
        return theta
    q = TWO_PI / counts
    return q * math.floor(theta / q)


def difference_rate(angle, previous, dt):
    """The backward difference (angle - previous) / dt [rad/s] of two samples dt [s] apart."""
    return (angle - previous) / dt


def lowpass_alpha(cutoff, h):
    """The gain of the first-order low-pass of corner `cutoff` [Hz] sampled every h [s], discretised
    exactly (step invariant): alpha = 1 - exp(-2 pi f_c h); cutoff 0: 1 (no filter)."""
    if cutoff == 0.0:
        return 1.0
    return -math.expm1(-TWO_PI * cutoff * h)


def lowpass(y, x, alpha):
    """One sample of the low-pass: y + alpha (x - y)."""
    return y + alpha * (x - y)


def nyquist_refusal(cutoff, h):
    """Why a low-pass of `cutoff` [Hz] cannot run at the step h [s], or None: f_c <= 1 / (2 h)."""
    if cutoff > 0.5 / h:
        return ("cutoff = %r Hz is above half the sampling rate of the encoder's step h_s = %r s: "
                "it must be at most 1 / (2 h_s) = %r Hz" % (cutoff, h, 0.5 / h))
    return None


# How the encoder's declared bounds are refused (fmu_runtime.bounds.Bound's message), by parameter
ENCODER_REFUSALS = {
    "counts": "%s = %r must not be negative (0 = exact angles)",
    "cutoff": "%s = %r Hz must not be negative (0 = no low-pass)",
    "delay": "%s = %r must not be negative (whole samples)",
}


def cutoff_refusal(cutoff, rate):
    """Why a low-pass of `cutoff` [Hz] does not go with the rate mode `rate`, or None: it filters
    the difference estimate only."""
    if cutoff > 0.0 and rate != "difference":
        return ("cutoff = %r Hz filters the difference estimate of the rate: with rate = %r it must be 0"
                % (cutoff, rate))
    return None


def encoder_sample(thetas, omegas, previous, filtered, dt, counts, rate, alpha):
    """One encoder sample of every joint: (quantised angles, rates) [rad, rad/s].

    previous: the quantised angles of the last sample, dt [s] before (dt None: there is none,
    and a difference estimate is 0); filtered: the low-pass's outputs at the last sample.
    """
    angles = tuple(quantise_angle(theta, counts) for theta in thetas)
    if rate == "exact":
        return angles, tuple(omegas)
    if dt is None:
        raw = (0.0,) * len(angles)
    else:
        raw = tuple(difference_rate(a, p, dt) for a, p in zip(angles, previous))
    rates = tuple(lowpass(y, x, alpha) for y, x in zip(filtered, raw))
    return angles, rates


# --- the actuator -------------------------------------------------------------------------

BITS_REFUSAL = "%s = %r: a quantiser needs at least 2 bits (0 = no quantisation)"
# How the actuator's declared bounds are refused (fmu_runtime.bounds.Bound's message), by parameter
ACTUATOR_REFUSALS = {
    "tau_max": "%s = %r N.m must not be negative (0 = no saturation)",
    "bits": BITS_REFUSAL,
    "slew": "%s = %r N.m/s must not be negative (0 = no slew limit)",
    "tau_a": "%s = %r s must not be negative (0 = no lag)",
    "delay": "%s = %r must not be negative (whole steps)",
}


def bits_refusal(bits, tau_max):
    """Why a quantiser of `bits` bits (>= 0) cannot run with the limit tau_max [N.m] (>= 0), or None:
    it needs at least 2 bits, over plus/minus tau_max > 0."""
    if bits == 1:
        return BITS_REFUSAL % ("bits", bits)
    if bits > 0 and tau_max == 0.0:
        return "bits = %r quantises over plus/minus tau_max: it needs tau_max > 0 (got 0)" % bits
    return None


def saturate(u, tau_max):
    """(u clipped to [-tau_max, tau_max], whether it was clipped) [N.m]; tau_max 0: no limit."""
    if tau_max == 0.0 or -tau_max <= u <= tau_max:
        return u, False
    return math.copysign(tau_max, u), True


def quantise_torque(u, bits, tau_max):
    """u [N.m] on the 2^bits - 1 levels of a symmetric mid-tread quantiser over [-tau_max, tau_max]:
    step tau_max / (2^(bits - 1) - 1), rounded to the nearest level (ties to even); bits 0: u.

    u is expected within [-tau_max, tau_max] (saturated first); the ends are levels.
    """
    if bits == 0:
        return u
    lsb = tau_max / (2 ** (bits - 1) - 1)
    return lsb * round(u / lsb)


def lag(y, u, tau_a, h):
    """The first-order lag y' = (u - y) / tau_a over h [s] with u held, exactly:
    u + (y - u) exp(-h / tau_a), written y + (u - y) (1 - exp(-h / tau_a)); tau_a 0: u."""
    if tau_a == 0.0:
        return u
    return y + (u - y) * -math.expm1(-h / tau_a)


def slew_limit(y, target, slew, h):
    """target, moved from y by at most slew h [N.m] (slew [N.m/s]; 0: no limit)."""
    if slew == 0.0:
        return target
    step = slew * h
    return min(max(target, y - step), y + step)


def actuator_command(commands, tau_max, bits):
    """The drive's reference of each joint from the delayed commands: saturated, then quantised;
    (references, whether any was clipped). tau_max: one limit [N.m] for every joint, or one per joint."""
    refs, clipped = [], False
    limits = tau_max if isinstance(tau_max, tuple) else (tau_max,) * len(commands)
    for u, limit in zip(commands, limits):
        v, c = saturate(u, limit)
        refs.append(quantise_torque(v, bits, limit))
        clipped = clipped or c
    return tuple(refs), clipped


def joint_limits(tau_max, per_joint):
    """Each joint's torque limit [N.m]: its own tau_max<i> where > 0, else the common tau_max."""
    return tuple(limit if limit > 0.0 else tau_max for limit in per_joint)


def actuator_step(torques, refs, tau_a, slew, h):
    """The torques [N.m] after a step h [s] from `torques` toward the references: lag, then slew."""
    return tuple(slew_limit(y, lag(y, r, tau_a, h), slew, h) for y, r in zip(torques, refs))


# --- the delay line -----------------------------------------------------------------------

def delay_line(sample, delay):
    """A delay line of `delay` whole samples, filled with `sample`: the last delay + 1 samples, oldest first."""
    return (sample,) * (delay + 1)


def delay_push(line, sample):
    """(the line with `sample` pushed in, the sample `delay` pushes before it: the line's oldest)."""
    line = line[1:] + (sample,)
    return line, line[0]

"""A monolithic closed loop of the UR5 model and a spatial law, no FMI: the independent check of
the QuatSmc and RvSmc6 FMUs' closed-loop figures (docs/models.md, "The quaternion CV-SMC").

Sampled data as the FMUs: at t_k = k h the law takes the state and the reference at t_k, its
torque (limited to the UR5's effort limits) is held over [t_k, t_k + h] while
plant_fmu.spatial.integrate advances the plant (RK4, substeps of at most h).

    PYTHONPATH=. python tests/support/spatial_loop.py          # the default gains' closed-loop figures
    PYTHONPATH=. python tests/support/spatial_loop.py 1e-3     # the same at a controller step h = 1e-3 s
"""

import math
import sys
import time

from controller_fmus import laws_spatial, pose_references
from plant_fmu import quaternion as qt
from plant_fmu import spatial, ur5_model
from support import rotations

UR5 = ur5_model.UR5
H = 1e-4
# away from the UR5's singularities: elbow bent, wrist 2 at -pi/2, the wrist off joint 1's axis
POSE = (0.3, -1.2, 1.4, -1.7, -1.5708, 0.4)
QUAT_GAINS = (0.03, 400.0, 0.03, 20.0, 0.006, 0.05, 0.1)    # QuatSmc's defaults (GAIN_NAMES order)
RV_GAINS = (0.05, 0.5, 0.05, 0.5, 0.005, 0.005, 0.1)         # RvSmc6's defaults
LAWS = {"QuatSmc": (laws_spatial.quat_smc, QUAT_GAINS), "RvSmc6": (laws_spatial.rv_smc6, RV_GAINS)}


def angle_between(a, b):
    """The rotation angle [rad] from unit quaternion a to b, in [0, pi] (the shorter way)."""
    e = qt.mul(a, qt.conj(b))
    return 2.0 * math.atan2(qt.norm(e[1:]), abs(e[0]))


def run(law, gains, reference, stop, q0=POSE, w0=(0.0,) * 6, h=H, chain=UR5, limits=ur5_model.EFFORT_LIMITS):
    """Simulate [0, stop]; returns rows (t, position error [m], orientation error [rad], tool quaternion,
    tau, s, flags), one per sample, and the final state."""
    state, s, rows = tuple(q0) + tuple(w0), None, []
    for k in range(int(round(stop / h))):
        t = k * h
        q, w = state[:6], state[6:]
        ref = pose_references.PoseReference.of(reference(t))
        tau, s, diag, flags = law(chain, gains, q, w, ref, s)
        tau = tuple(max(-m, min(m, v)) for v, m in zip(tau, limits))
        p, tool = spatial.tcp_pose(chain, q)
        rows.append((t, qt.norm(qt.sub(p, ref.p)), angle_between(tool, ref.q), tool, tau, s, flags))
        state, failure = spatial.integrate(chain, state, tau, None, h, h)
        if failure is not None:
            raise RuntimeError("the plant's state became non-finite at t = %g s" % t)
    return rows, state


def regulation_target(offset=(0.05, -0.05, 0.05), turn=(0.2, -0.15, 0.25)):
    """The set point: the start pose's tool point moved by offset [m], turned by the rotation vector turn [rad]."""
    p, tool = spatial.tcp_pose(UR5, POSE)
    return pose_references.hold(qt.add(p, offset), qt.mul(qt.exp(turn), tool))


# a large move: 0.30 m and 90 degrees (the tool axis from down to along +x), from a start with the tool axis down
LARGE_START = (0.0, -1.2, 1.5, -math.pi / 2 - 0.3, -math.pi / 2, 0.0)


def large_target():
    """The large move's set point (0.626, 0.309, 0.513) m, the base frame's orientation."""
    return pose_references.hold((0.626, 0.309, 0.513), rotations.IDENTITY)


def tracking_reference(radius=0.1, period=4.0, amplitude=0.3):
    """A circle of the given radius [m] and period [s] in the y-z plane through the start pose's tool
    point, the tool turning by amplitude [rad] about a fixed base axis with the same period."""
    p, tool = spatial.tcp_pose(UR5, POSE)
    center = (p[0], p[1] - radius, p[2])
    return circle_and_turn(center, radius, period, tool, (1.0, 1.0, 0.5), amplitude)


def rms(values):
    return math.sqrt(sum(v * v for v in values) / len(values))


def figures(rows, after):
    """(final position error [m], final orientation error [deg], RMS position error [m] and RMS
    orientation error [deg] over t >= after, peak |tau| per joint [N.m])."""
    tail = [r for r in rows if r[0] >= after]
    return (rows[-1][1], math.degrees(rows[-1][2]), rms([r[1] for r in tail]),
            math.degrees(rms([r[2] for r in tail])), tuple(max(abs(r[4][i]) for r in rows) for i in range(6)))


def short_targets(law, gains, h):
    """The tests' short closed loops: (final position [m] and orientation [deg] errors of a 0.6 s
    regulation to regulation_target(), RMS position [m] and orientation [deg] errors over
    [0.3, 0.6] s of tracking_reference(), whether a guard acted in either)."""
    rows, _ = run(law, gains, regulation_target(), 0.6, h=h)
    final_p, final_o, _, _, _ = figures(rows, 0.5)
    track, _ = run(law, gains, tracking_reference(), 0.6, h=h)
    _, _, rms_p, rms_o, _ = figures(track, 0.3)
    return final_p, final_o, rms_p, rms_o, any(r[6] for r in rows + track)


def main(h=H, stop_regulation=1.5, stop_tracking=3.0, after=1.0):
    print("h = %g s" % h)
    for name, (law, gains) in LAWS.items():
        for case, reference, stop, q0 in (("regulation", regulation_target(), stop_regulation, POSE),
                                          ("tracking", tracking_reference(), stop_tracking, POSE),
                                          ("large", large_target(), 2.0, LARGE_START)):
            start = time.perf_counter()
            try:
                rows, _ = run(law, gains, reference, stop, q0=q0, h=h)
            except RuntimeError as exc:
                print("%-8s %-10s %s" % (name, case, exc))
                continue
            final_p, final_o, rms_p, rms_o, peak = figures(rows, after)
            print("%-8s %-10s final %.3g mm %.3g deg, RMS after %g s %.3g mm %.3g deg, peak |tau| %s N.m (%.0f s)"
                  % (name, case, 1e3 * final_p, final_o, after, 1e3 * rms_p, rms_o,
                     " ".join("%.0f" % v for v in peak), time.perf_counter() - start))
            sys.stdout.flush()


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:2]))


def circle_and_turn(center, radius, period, q0, axis, amplitude, phase=0.0):
    """The tool point on a circle in the base frame's y-z plane about `center` [m] (radius [m],
    period [s], angle `phase` [rad] at t = 0), the tool frame turning q_d = exp(theta a) q0 about
    the fixed base-frame unit axis a with theta = amplitude sin(2 pi t / period) [rad].

    docs/models.md, "The quaternion CV-SMC": a rotation about a fixed base axis has
    omega_d = theta' a and omegadot_d = theta'' a.
    """
    w = 2.0 * math.pi / period
    ax = qt.scale(1.0 / qt.norm(axis), axis)

    def shape(t):
        c, s = math.cos(phase + w * t), math.sin(phase + w * t)
        p = (center[0], center[1] + radius * c, center[2] + radius * s)
        v = (0.0, -radius * w * s, radius * w * c)
        a = (0.0, -radius * w * w * c, -radius * w * w * s)
        st, ct = math.sin(w * t), math.cos(w * t)
        theta, rate, accel = amplitude * st, amplitude * w * ct, -amplitude * w * w * st
        q = qt.mul(qt.exp(qt.scale(theta, ax)), q0)
        return p + v + a + q + qt.scale(rate, ax) + qt.scale(accel, ax)
    return shape

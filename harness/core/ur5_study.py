"""The UR5 study: the thesis's matrix in three dimensions, 2 problems x 5 variants x 2 controllers.

The problems and variants of harness.core.thesis, posed to the UR5 (docs/study.md, "In three
dimensions"; every value and why: docs/scenarios.md, "The UR5"). Names:
spatial/<problem>/<variant>/<controller>, controller cv_smc (QuatSmc.fmu) or rv_smc (RvSmc6.fmu).

* regulation: a set point 0.3 m from the start with the tool turned by 90 degrees, from a start
  away from every singularity (the elbow bent by 1.5 rad, wrist 2 at -90 degrees, the tool axis
  pointing down);
* tracking: a circle of 0.1 m radius in a tilted plane, the tool axis normal to it, its phase
  speed ramped in over 1 s (harness.core.pose_signals.ramp_phase), one turn per PERIOD; on it
  wrist 2 comes to |sin theta5| = 0.220 (TRACKING_MIN_SIN5), near the wrist singularity without
  crossing it (the Jacobian's 1/cond stays above the controllers' guard). The arm starts on the
  circle's first point.
"""

import math

from . import thesis

PROBLEMS = thesis.PROBLEMS
VARIANTS = thesis.VARIANTS
CONTROLLERS = ("cv_smc", "rv_smc")
LABELS = {"cv_smc": "quaternion CV-SMC", "rv_smc": "RV-SMC (6)"}

# Joint starts [rad]. The tool axis is the tool frame's x (ee_link's, plant_fmu/ur5_model.py):
# theta2 + theta3 + theta4 = -pi/2 with theta5 = -pi/2 points it straight down.
START = {"regulation": (0.0, -1.2, 1.5, -math.pi / 2 - 0.3, -math.pi / 2, 0.0),
         "tracking": (0.0, -2.2, 2.6, -1.5, -0.25, 4.0)}
# 0.29 m and 110 degrees from the set point; 46 mm and 20 degrees from the circle's first pose
OTHER_START = {"regulation": (0.3, -1.0, 1.3, -1.6, -1.3, 0.4),
               "tracking": (0.2, -2.0, 2.4, -1.3, -0.4, 3.8)}
# The set point: 0.30 m from the start's tool point (0.6234, 0.1092, 0.2871) m, the tool axis
# turned by 90 degrees about the base y axis, from -z to +x: the base frame's own orientation.
TARGET = {"x": 0.626, "y": 0.309, "z": 0.513, "qw": 1.0, "qx": 0.0, "qy": 0.0, "qz": 0.0}
# The circle: the tool pose of START["tracking"] (to 0.1 mm and 0.01 degrees) is its first point.
RADIUS, PERIOD, RAMP = 0.1, 2.0, 1.0   # m, s per turn, s
CIRCLE = {"center_x": 0.2825, "center_y": 0.2051, "center_z": 0.2411,
          "qw": 0.6473, "qx": -0.1577, "qy": -0.0114, "qz": 0.7456,
          "radius": RADIUS, "period": PERIOD, "ramp": RAMP}
# Along the circle (tests/core/test_ur5_study.py, a numeric IK): the smallest |sin theta5|, and the
# Jacobian's 1/cond there, 0.0137, above the controllers' guard (controller_fmus.laws.RHO_MIN, 0.01)
TRACKING_MIN_SIN5 = 0.220
DURATION = {"regulation": 2.0, "tracking": 5.0}
# s: the communication (and controller) step, and the plant's RK4 substep, one per step
# (docs/study.md, "In three dimensions": measured against 1e-4 s)
STEP = 1e-3
DECIMATION = {"regulation": 1, "tracking": 1}
# Variants: 10 % of each joint's effort limit (EFFORT_LIMITS 150, 150, 150, 28, 28, 28 N.m),
# signs alternating; a payload at the tool point the controllers do not know; the planar
# noise variant's 0.0286 deg on every angle.
DISTURBANCE = {"tau1": 15.0, "tau2": -15.0, "tau3": 15.0, "tau4": 2.8, "tau5": -2.8, "tau6": 2.8}
PAYLOAD = 2.0               # kg
NOISE_DEG = 0.0286
# The tuner's targets [s]: the tool pose settled (|e_p| <= 6 mm and 1.8 degrees, harness.core.pose_kpis)
# from the worse of the two starts, as the thesis tunes to 0.3 s and 0.25 s on the planar arm
TARGETS = {"regulation": 0.7, "tracking": 0.4}
# Gains: the defaults of the FMUs (controller_fmus); a tuned campaign sets its own.
GAINS = {"regulation": {"cv_smc": {}, "rv_smc": {}}, "tracking": {"cv_smc": {}, "rv_smc": {}}}


def names():
    return ["spatial/%s/%s/%s" % (p, v, c) for p in PROBLEMS for v in VARIANTS for c in CONTROLLERS]


def reference(problem):
    """The [reference] table of a problem."""
    if problem == "regulation":
        return dict({"type": "pose"}, **TARGET)
    return dict({"type": "pose_circle"}, **CIRCLE)


def scenario(problem, variant, controller):
    """The scenario dict of one cell of the UR5's matrix."""
    if problem not in PROBLEMS or variant not in VARIANTS or controller not in CONTROLLERS:
        raise KeyError((problem, variant, controller))
    q0 = OTHER_START[problem] if variant == "initial" else START[problem]
    plant = {"model": "ur5", "max_step": STEP}
    plant.update({"theta%d_0" % (i + 1): q for i, q in enumerate(q0)})
    plant.update({"omega%d_0" % (i + 1): 0.0 for i in range(6)})
    sc = {
        "name": "spatial/%s/%s/%s" % (problem, variant, controller),
        "simulation": {"start": 0.0, "stop": DURATION[problem], "step": STEP, "ordering": "gauss-seidel",
                       "decimation": DECIMATION[problem], "on_singular": "fail"},
        "plant": plant,
        "controller": dict({"type": controller}, **GAINS[problem][controller]),
        "reference": reference(problem),
        "disturbance": {"type": "none"},
        "noise": {"seed": thesis.NOISE_SEED},
    }
    if variant == "disturbance":
        sc["disturbance"] = dict({"type": "constant"}, **DISTURBANCE)
    elif variant == "uncertainty":
        sc["plant"]["payload"] = PAYLOAD
    elif variant == "noise":
        sc["noise"].update({"theta%d_deg" % i: NOISE_DEG for i in range(1, 7)})
    return sc

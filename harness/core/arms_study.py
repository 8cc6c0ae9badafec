"""The arms study: the spatial matrix on every built-in arm, 4 arms x 2 problems x 5 variants x 2 controllers.

One problem definition serves every arm, relative to its home (harness.core.arms.HOMES;
docs/arms.md, "The arms study"): regulation, the tool moved by MOVE (0.17 m and 45 degrees);
tracking, a circle of RADIUS through the home's tool point in its tool y-z plane, its phase
speed ramped in over RAMP. The variants are the UR5 study's, carried to each arm: a constant
disturbance of 10 % of every joint's effort limit (signs alternating), a payload the
controllers do not know, noise on every angle, and another start. Names:
arms/<arm>-<problem>/<variant>/<controller>, e.g. arms/panda-tracking/ideal/cv_smc.
"""

from . import arms, thesis, ur5_study

ARMS = ("ur3", "ur5", "ur10", "panda")
BASE_PROBLEMS = thesis.PROBLEMS
PROBLEMS = tuple("%s-%s" % (arm, problem) for arm in ARMS for problem in BASE_PROBLEMS)
VARIANTS = thesis.VARIANTS
CONTROLLERS = ur5_study.CONTROLLERS
LABELS = ur5_study.LABELS

MOVE = {"dx": 0.1, "dy": -0.1, "dz": 0.1, "rx": 0.0, "ry": 0.0, "rz": 45.0}   # m, deg (base frame)
RADIUS, PERIOD, RAMP = 0.05, 2.0, 1.0   # m, s per turn, s
DURATION = ur5_study.DURATION
STEP = ur5_study.STEP
DISTURBANCE_SHARE = 0.1     # of each joint's effort limit
PAYLOAD = ur5_study.PAYLOAD
NOISE_DEG = ur5_study.NOISE_DEG
OTHER_START = 0.15          # rad added to every joint's home, signs alternating (the initial variant)


def names():
    return ["arms/%s/%s/%s" % (p, v, c) for p in PROBLEMS for v in VARIANTS for c in CONTROLLERS]


def reference(problem):
    """The [reference] table of a base problem ("regulation" or "tracking"), relative to the home."""
    if problem == "regulation":
        return dict({"type": "pose_move"}, **MOVE)
    return {"type": "pose_circle_start", "radius": RADIUS, "period": PERIOD, "ramp": RAMP}


def split(problem):
    """(arm, base problem) of a problem name "<arm>-<problem>"."""
    arm, _, base = problem.partition("-")
    if arm not in ARMS or base not in BASE_PROBLEMS:
        raise KeyError(problem)
    return arm, base


def scenario(problem, variant, controller):
    """The scenario dict of one cell of the arms matrix."""
    if problem not in PROBLEMS or variant not in VARIANTS or controller not in CONTROLLERS:
        raise KeyError((problem, variant, controller))
    name, base = split(problem)
    arm = arms.describe({"plant": {"arm": name}})
    home = arm.home
    q0 = ([q + OTHER_START * (-1) ** k for k, q in enumerate(home)] if variant == "initial" else list(home))
    plant = {"arm": name, "max_step": STEP}
    plant.update({"theta%d_0" % (i + 1): q for i, q in enumerate(q0)})
    plant.update({"omega%d_0" % (i + 1): 0.0 for i in range(arm.joints)})
    sc = {
        "name": "arms/%s/%s/%s" % (problem, variant, controller),
        "simulation": {"start": 0.0, "stop": DURATION[base], "step": STEP, "ordering": "gauss-seidel",
                       "decimation": 1, "on_singular": "fail"},
        "plant": plant,
        "controller": {"type": controller},
        "reference": reference(base),
        "disturbance": {"type": "none"},
        "noise": {"seed": thesis.NOISE_SEED},
    }
    if variant == "disturbance":
        limits = [j["effort"] or 0.0 for j in arm.table["joints"]]
        sc["disturbance"] = dict({"type": "constant"}, **{"tau%d" % (k + 1): DISTURBANCE_SHARE * e * (-1) ** k
                                                          for k, e in enumerate(limits)})
    elif variant == "uncertainty":
        sc["plant"]["payload"] = PAYLOAD
    elif variant == "noise":
        sc["noise"].update({"theta%d_deg" % i: NOISE_DEG for i in range(1, arm.joints + 1)})
    return sc

"""The thesis's test matrix (chapter 5) as scenarios: 2 problems x 5 variants x 4 controllers.

Values from the thesis's chapter 5 (the tests: section 5.1; the gains: sections 5.3, 5.4); docs/scenarios.md, Built-in scenarios.
Names: thesis/<problem>/<variant>/<controller>.
"""

import math

PROBLEMS = ("regulation", "tracking")
VARIANTS = ("ideal", "disturbance", "uncertainty", "noise", "initial")
CONTROLLERS = ("cv_smc", "rv_smc", "sfc", "pid")
LABELS = {"cv_smc": "CV-SMC", "rv_smc": "RV-SMC", "sfc": "SFC", "pid": "PID"}  # as the thesis names them

L1, L2 = 0.1, 0.2
NOISE_SEED = 20240501

# the thesis, sections 5.3 (regulation) and 5.4 (tracking): gains per problem (docs/scenarios.md, Built-in scenarios)
GAINS = {
    "regulation": {
        "cv_smc": {"lam": 0.05, "k": 750.0},
        "rv_smc": {"lam": 0.05, "k": 25.0},
        "pid": {"Kp1": 500.0, "Kd1": 50.0, "Kp2": 500.0, "Ki2": 10.0, "Kd2": 50.0},
        "sfc": {"K11": 255.5, "K12": -46352.0, "K21": 196.7, "K22": -44838.0, "Ki1": 0.0, "Ki2": 0.0},
    },
    "tracking": {
        "cv_smc": {"lam": 0.045, "k": 250.0},
        "rv_smc": {"lam": 0.05, "k": 100.0},
        "pid": {"Kp1": 500.0, "Kd1": 40.0, "Kp2": 500.0, "Ki2": 50.0, "Kd2": 40.0},
        "sfc": {"K11": 75.0, "K12": -12500.0, "K21": 75.0, "K22": -6250.0, "Ki1": -5000.0, "Ki2": -5000.0},
    },
}
START = {"regulation": (8 * math.pi / 9, math.pi / 12), "tracking": (0.0, math.pi / 2)}
OTHER_START = (3 * math.pi / 4, math.pi / 6)
DURATION = {"regulation": 1.0, "tracking": 7.5}
DECIMATION = {"regulation": 1, "tracking": 10}


def _regulation_target():
    q1, q2 = math.pi / 6, math.pi / 3  # docs/models.md, Where the implementation departs from the thesis: the regulation target, FK(pi/6, pi/3) exactly
    return (L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L1 * math.sin(q1) + L2 * math.sin(q1 + q2))


def names():
    return ["thesis/%s/%s/%s" % (p, v, c) for p in PROBLEMS for v in VARIANTS for c in CONTROLLERS]


def scenario(problem, variant, controller):
    """The scenario dict of one cell of the matrix."""
    if problem not in PROBLEMS or variant not in VARIANTS or controller not in CONTROLLERS:
        raise KeyError((problem, variant, controller))
    q0 = OTHER_START if variant == "initial" else START[problem]
    sc = {
        "name": "thesis/%s/%s/%s" % (problem, variant, controller),
        # Stored every 1 ms in tracking (7501 rows; KPIs use every 0.1 ms sample).
        "simulation": {"start": 0.0, "stop": DURATION[problem], "step": 1e-4,
                       "ordering": "gauss-seidel", "decimation": DECIMATION[problem],
                       "on_singular": "fail"},
        "plant": {"theta1_0": q0[0], "theta2_0": q0[1], "omega1_0": 0.0, "omega2_0": 0.0},
        "controller": dict({"type": controller}, **GAINS[problem][controller]),
        "reference": ({"type": "point", "x": _regulation_target()[0], "y": _regulation_target()[1]}
                      if problem == "regulation" else {"type": "thesis_tracking"}),
        "disturbance": {"type": "none"},
        "noise": {"seed": NOISE_SEED},
    }
    if variant == "disturbance":
        sc["disturbance"] = {"type": "constant", "tau1": 0.5, "tau2": -0.5}
    elif variant == "uncertainty":
        sc["plant"].update(m1=2.25, m2=1.0)  # inertias follow from the masses in the plant
    elif variant == "noise":
        sc["noise"].update(theta1_deg=0.0286, theta2_deg=0.0286)
    return sc

"""The four controller FMUs as FMUs: interface, sampled-data semantics, guards, errors, closed loop.

The closed loop is a minimal Gauss-Seidel loop written here with fmpy
(the project's master is tested elsewhere): at t_k the controller takes
the plant's outputs at t_k, steps, and its torque is held by the plant
over [t_k, t_k + h].
"""

import math
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from support.fmu_slave import Slave

H = 1e-4
CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")
INPUTS = ("theta1", "theta2", "omega1", "omega2", "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
DIAGNOSTICS = {"CvSmc": ("sigma_re", "sigma_im"), "RvSmc": ("sigma1", "sigma2"),
               "Sfc": ("int_ex", "int_ey"), "Pid": ("int_e2",)}
# the thesis, section 5.3: regulation gains (the start values; docs/scenarios.md, Built-in scenarios); eps and tau_max 0
GAINS = {
    "CvSmc": dict(lam=0.05, k=750.0, eps=0.0),
    "RvSmc": dict(lam=0.05, k=25.0, eps=0.0),
    "Sfc": dict(K11=255.5, K12=-46352.0, K21=196.7, K22=-44838.0, Ki1=0.0, Ki2=0.0),
    "Pid": dict(Kp1=500.0, Kd1=50.0, Kp2=500.0, Ki2=10.0, Kd2=50.0),
}
OPTIONS = {"CvSmc": ("law", "simplified", ("simplified", "equivalent")),
           "RvSmc": ("space", "cartesian", ("cartesian", "joint"))}
# the thesis, section 5.3: regulation start and target (docs/models.md, Where the implementation departs from the thesis: the regulation target, FK of q = (pi/6, pi/3) exactly)
Q0 = (8 * math.pi / 9, math.pi / 12)
TARGET = (0.1 * math.cos(math.pi / 6) + 0.2 * math.cos(math.pi / 2),
          0.1 * math.sin(math.pi / 6) + 0.2 * math.sin(math.pi / 2))
REGULAR = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
               vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)


def finite(*values):
    return all(math.isfinite(v) for v in values)


# --- interface ----------------------------------------------------------------

@pytest.mark.parametrize("ident", CONTROLLERS)
def test_interface(fmu_dir, ident):
    path = fmu_dir / (ident + ".fmu")
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.find("CoSimulation").get("modelIdentifier") == ident
    description = root.get("description")
    for phrase in ("doStep(t, h) computes tau from the inputs set for time t", "[t, t+h]",
                   "integral states advance by h after use",
                   "After initialization the outputs already hold the torque for the initial inputs"):
        assert phrase in description
    variables = {v.get("name"): v for v in root.find("ModelVariables").findall("ScalarVariable")}
    by = {c: [n for n, v in variables.items() if v.get("causality") == c] for c in ("input", "output", "parameter")}
    assert by["input"] == list(INPUTS)
    assert by["output"] == ["tau1", "tau2", *DIAGNOSTICS[ident], "singular"]
    assert variables["singular"].find("Boolean") is not None
    units = {u.get("name") for u in root.iter("Unit")}
    for name, v in variables.items():
        assert v.get("description"), name
        real = v.find("Real")
        if real is not None:
            assert real.get("unit") in units, name
    for name, start in dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81).items():
        assert variables[name].get("variability") == "fixed"
        assert float(variables[name].find("Real").get("start")) == start
    for name, start in dict(GAINS[ident], tau_max=0.0).items():
        assert variables[name].get("causality") == "parameter"
        assert variables[name].get("variability") == "tunable", name
        assert float(variables[name].find("Real").get("start")) == start, name
    if ident in OPTIONS:
        name, start, choices = OPTIONS[ident]
        assert variables[name].get("variability") == "fixed"
        assert variables[name].find("String").get("start") == start
        assert all(c in variables[name].get("description") for c in choices)
    if ident in ("CvSmc", "RvSmc"):      # the sliding modes' options, after the law's own, then the delay
        assert by["parameter"][-4:] == [OPTIONS[ident][0], "discretization", "saturation", "delay"]
        for name, start, choices in (("discretization", "explicit", ("explicit", "implicit")),
                                     ("saturation", "clip", ("clip", "bounded"))):
            assert variables[name].get("variability") == "fixed"
            assert variables[name].find("String").get("start") == start
            assert all(c in variables[name].get("description") for c in choices)
    assert validate_fmu(str(path)) == []


# --- sampled-data semantics -------------------------------------------------------

@pytest.mark.parametrize("ident, strings", [("CvSmc", {}), ("CvSmc", {"law": "equivalent"}), ("RvSmc", {}),
                                            ("RvSmc", {"space": "joint"}), ("Sfc", {}), ("Pid", {})])
def test_outputs_hold_the_torque_of_the_inputs_at_t(fmu_dir, ident, strings):
    outs = ("tau1", "tau2") + DIAGNOSTICS[ident]
    a, b = dict(REGULAR), dict(REGULAR, theta1=0.5, omega2=0.4, x_ref=0.1)
    s = Slave(fmu_dir, ident, strings, {}, a)
    initial = s.get(*outs)                       # before any doStep (a Jacobi master reads these)
    assert initial[0] != 0.0 and finite(*initial)
    s.step(0.0)
    assert s.get(*outs) == initial                # doStep(0, h): the torque of the inputs at 0
    s.set(**b)                                    # the inputs for t = h, set before reading
    assert s.get(*outs) == initial                # still the torque held over [0, h]
    s.step(H)
    after = s.get(*outs)
    assert after[:2] != initial[:2]
    fresh = Slave(fmu_dir, ident, strings, {}, b)  # the same law, initialized on the inputs b
    if ident != "Pid":                              # (the PID's integral differs by then)
        assert fresh.get("tau1", "tau2") == after[:2]
    s.close()
    fresh.close()


def test_inputs_set_in_initialization_move_the_initial_outputs(fmu_dir):
    s = Slave(fmu_dir, "RvSmc", {}, {}, REGULAR, initialize=False)
    before = s.get("tau1", "tau2")
    s.set(theta1=1.0)
    moved = s.get("tau1", "tau2")
    assert moved != before
    s.fmu.exitInitializationMode()
    assert s.get("tau1", "tau2") == moved
    s.close()


# --- guards -------------------------------------------------------------------------

OUTSIDE = dict(REGULAR, x_ref=0.5, y_ref=0.1)              # beyond l1 + l2
IN_HOLE = dict(REGULAR, x_ref=0.02, y_ref=-0.01)           # inside |l1 - l2|
ON_RIM = dict(REGULAR, x_ref=0.3 * math.cos(0.7), y_ref=0.3 * math.sin(0.7))  # q_d stretched
STRETCHED = dict(REGULAR, theta2=0.0)                      # measured theta2 = 0
FOLDED = dict(REGULAR, theta2=math.pi)
# Which laws invert something there (docs/models.md, The 2-link controllers: Guards): the Cartesian laws J(q)^-1 at the
# measured pose, the joint laws IK and J(q_d)^-1 at the reference. The simplified CV-SMC
# and the SFC invert nothing: finite everywhere, so their singular flag stays false.
GUARDED = {
    ("CvSmc", "simplified"): {"outside", "in_hole"},
    ("CvSmc", "equivalent"): {"stretched", "folded", "outside", "in_hole"},
    ("RvSmc", "cartesian"): {"stretched", "folded"},
    ("RvSmc", "joint"): {"outside", "in_hole", "on_rim"},
    ("Pid", ""): {"outside", "in_hole", "on_rim"},
    ("Sfc", ""): {"outside", "in_hole"},
}
# Outside the annulus the clamped IK lands on a stretched or folded q_d, so the joint
# laws engage both guards there; the Cartesian laws raise the reach flag only.
WARNINGS = {("CvSmc", "simplified"): 1, ("CvSmc", "equivalent"): 2, ("RvSmc", "cartesian"): 1,
            ("RvSmc", "joint"): 2, ("Pid", ""): 2, ("Sfc", ""): 1}
CASES = {"outside": OUTSIDE, "in_hole": IN_HOLE, "on_rim": ON_RIM, "stretched": STRETCHED, "folded": FOLDED}


@pytest.mark.parametrize("ident, option", GUARDED)
def test_guards_give_finite_torque_and_raise_singular(fmu_dir, ident, option):
    strings = {OPTIONS[ident][0]: option} if ident in OPTIONS else {}
    s = Slave(fmu_dir, ident, strings, {}, REGULAR)
    assert not s.singular()
    t = 0.0
    for case, inputs in CASES.items():
        for _ in range(3):
            s.set(**inputs)
            s.step(t)
            t += H
            values = s.get("tau1", "tau2", *DIAGNOSTICS[ident])
            assert finite(*values), (case, values)
            assert s.singular() == (case in GUARDED[ident, option]), case
        s.set(**REGULAR)                          # back to a regular pose: the flag drops
        s.step(t)
        t += H
        assert not s.singular()
    # one warning per guard kind (Jacobian, reach) and episode, however often it engages
    warned = [m for m in s.warnings() if "singular is true" in m]
    assert len(warned) == WARNINGS[ident, option], warned
    assert s.errors() == []
    s.close()


def test_guard_is_continuous_and_idle_away_from_the_singularity(fmu_dir):
    """RV-SMC Cartesian: the damped inverse joins the exact one at the threshold, no jump."""
    s = Slave(fmu_dir, "RvSmc", {}, {"eps": 0.05}, REGULAR)
    taus, flags = [], []
    for i, theta2 in enumerate([0.08 - 0.0005 * j for j in range(60)]):   # through 1/cond(J) = 0.01
        s.set(**dict(REGULAR, theta2=theta2))
        s.step(i * H)
        taus.append(s.get("tau1", "tau2"))
        flags.append(s.singular())
    assert not flags[0] and flags[-1]
    switch = flags.index(True)
    jumps = [max(abs(a - b) for a, b in zip(taus[j], taus[j + 1])) for j in range(len(taus) - 1)]
    assert jumps[switch - 1] < 3 * max(jumps[switch - 3], jumps[switch + 1])
    s.close()


# --- errors ---------------------------------------------------------------------------

@pytest.mark.parametrize("ident, strings, params, name", [
    ("CvSmc", {}, {"lam": 0.0}, "lam"),
    ("CvSmc", {}, {"k": -1.0}, "k"),
    ("CvSmc", {}, {"eps": -0.01}, "eps"),
    ("RvSmc", {}, {"lam": -0.05}, "lam"),
    ("RvSmc", {"space": "joint"}, {"k": -25.0}, "k"),
    ("RvSmc", {}, {"eps": -1.0}, "eps"),
    ("Sfc", {}, {"m1": 0.0}, "m1"),
    ("Pid", {}, {"l2": -0.2}, "l2"),
    ("Pid", {}, {"tau_max": -1.0}, "tau_max"),
    ("CvSmc", {"law": "exact"}, {}, "law"),
    ("RvSmc", {"space": "polar"}, {}, "space"),
    ("CvSmc", {"saturation": "bounded"}, {}, "saturation"),       # bounded: the implicit law's only
    ("RvSmc", {"saturation": "soft"}, {}, "saturation"),
])
def test_invalid_parameters_are_an_error_naming_them(fmu_dir, ident, strings, params, name):
    s = Slave(fmu_dir, ident, strings, params)
    with pytest.raises(FMICallException) as info:
        s.step(0.0)
    assert info.value.status == 2              # fmi2Discard: the instance is latched in error
    assert any(m.startswith(name + " = ") or (" %s = " % name) in m for m in s.errors()), s.errors()
    s.close()


def test_invalid_tunable_gain_while_stepping_is_an_error(fmu_dir):
    s = Slave(fmu_dir, "CvSmc", {}, {}, REGULAR)
    s.step(0.0)
    s.set(k=2.0)
    s.step(H)
    assert s.errors() == []
    s.set(lam=-0.1)
    with pytest.raises(FMICallException):
        s.step(2 * H)
    assert any("lam = -0.1" in m for m in s.errors())
    s.close()


def test_fixed_parameter_cannot_change_while_stepping(fmu_dir):
    s = Slave(fmu_dir, "Sfc", {}, {}, REGULAR)
    s.set(m2=3.0)
    assert any("m2" in m and "fixed" in m for m in s.errors())
    with pytest.raises(FMICallException):
        s.step(0.0)
    s.close()


@pytest.mark.parametrize("ident", CONTROLLERS)
def test_non_finite_input_is_an_error_naming_it(fmu_dir, ident):
    s = Slave(fmu_dir, ident, {}, {}, REGULAR)
    s.step(0.0)
    tau = s.get("tau1", "tau2")
    s.set(omega2=float("nan"))
    with pytest.raises(FMICallException):
        s.step(H)
    assert any("omega2" in m for m in s.errors()), s.messages
    assert s.get("tau1", "tau2") == tau        # outputs hold their last finite values
    s.close()


# --- closed loop ------------------------------------------------------------------------

def regulate(fmu_dir, ident, strings=None, params=None, t_end=1.0):
    """Plant (nominal) + controller, Gauss-Seidel, h = 1e-4 s, from the thesis's regulation start.

    Returns the TCP error [m] after every step and the controller's singular flag per step.
    """
    plant = Slave(fmu_dir, "Manipulator", {}, {"theta1_0": Q0[0], "theta2_0": Q0[1]})
    meas = plant.get("theta1", "theta2", "omega1", "omega2")
    ref = [TARGET[0], TARGET[1], 0.0, 0.0, 0.0, 0.0]
    ctrl = Slave(fmu_dir, ident, strings, params, dict(zip(INPUTS, meas + ref)))
    f_c, f_p = ctrl.fmu, plant.fmu
    c_in = [ctrl.vr[n] for n in INPUTS]
    c_tau = [ctrl.vr["tau1"], ctrl.vr["tau2"]]
    c_sing = [ctrl.vr["singular"]]
    p_tau = [plant.vr["tau1"], plant.vr["tau2"]]
    p_out = [plant.vr[n] for n in ("theta1", "theta2", "omega1", "omega2", "x", "y")]
    errors, singular, max_tau = [], [], 0.0
    y = f_p.getReal(p_out)
    for k in range(round(t_end / H)):
        t = k * H
        f_c.setReal(c_in, y[:4] + ref)
        f_c.doStep(t, H)
        tau = f_c.getReal(c_tau)
        singular.append(bool(f_c.getBoolean(c_sing)[0]))
        max_tau = max(max_tau, abs(tau[0]), abs(tau[1]))
        f_p.setReal(p_tau, tau)
        f_p.doStep(t, H)
        y = f_p.getReal(p_out)
        errors.append(math.hypot(y[4] - TARGET[0], y[5] - TARGET[1]))
    warnings = ctrl.warnings()
    ctrl.close()
    plant.close()
    return errors, singular, max_tau, warnings


# Thesis regulation gains (the FMUs' defaults). The sampled sign laws keep a chattering
# offset (about h k / 2 per axis for the RV-SMC: 1.25 mm); PID and SFC must reach 0.5 mm.
@pytest.mark.parametrize("ident, strings, tol", [
    ("CvSmc", {}, 2e-3),
    ("RvSmc", {}, 2e-3),
    ("RvSmc", {"space": "joint"}, 2e-3),
    ("Pid", {}, 0.5e-3),
    ("Sfc", {}, 0.5e-3),
])
def test_regulation_reaches_the_target_with_the_thesis_gains(fmu_dir, ident, strings, tol):
    errors, singular, max_tau, warnings = regulate(fmu_dir, ident, strings)
    print("%s %s: |e(1 s)| = %.3g m, max |e| over the last 0.1 s %.3g m, |e(0.3 s)| = %.3g m, "
          "max |tau| %.4g N.m" % (ident, strings, errors[-1], max(errors[-1000:]), errors[2999], max_tau))
    assert max(errors[-1000:]) < tol
    assert not any(singular) and warnings == []


def test_equivalent_cv_smc_crosses_the_stretched_singularity_finitely(fmu_dir):
    """docs/models.md, The CV-SMC: The equivalent control; from the study's start, law = equivalent drives theta2 through 0 in ~11 ms.

    The guard keeps the torque finite and flags singular while it engages.
    """
    errors, singular, max_tau, warnings = regulate(fmu_dir, "CvSmc", {"law": "equivalent"}, t_end=0.03)
    first = singular.index(True) * H
    print("equivalent CV-SMC: singular first at t = %.4f s, %d guarded steps in 30 ms, max |tau| %.4g N.m"
          % (first, sum(singular), max_tau))
    assert 0.005 < first < 0.015
    assert math.isfinite(max_tau) and all(math.isfinite(e) for e in errors)
    assert len([w for w in warnings if "singular" in w]) == 1

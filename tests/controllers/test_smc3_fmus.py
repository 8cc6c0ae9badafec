"""The 3-joint sliding-mode controller FMUs (CvSmc3, RvSmc3) as FMUs.

Interface and model description (units, descriptions, minima, time exponents,
the 3-link plant's nominal model), the outputs equal to the laws, the guard,
invalid gains, FMU-state replay, and a closed loop with fmus/Manipulator3.fmu
through fmpy (Gauss-Seidel, sampled data: at t_k the controller takes the
plant's outputs at t_k and steps, the plant holds its torque over [t_k, t_k + h]).
"""

import math
import random
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from controller_fmus import laws_chain
from support.fmu_slave import Slave
from plant_fmu import chain, manipulator3

H = 1e-4
IDENTS = ("CvSmc3", "RvSmc3")
MEASURED = ("theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
REF = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
INPUTS = MEASURED + REF
DIAGNOSTICS = {"CvSmc3": ("sigma_re", "sigma_im"), "RvSmc3": ("sigma1", "sigma2")}
# the thesis, section 5.3: the 2-link regulation gains as defaults (docs/scenarios.md, Built-in scenarios); d_null 0 (no null-space damping)
GAINS = {"CvSmc3": dict(lam=0.05, k=750.0, eps=0.0, d_null=0.0),
         "RvSmc3": dict(lam=0.05, k=25.0, eps=0.0, d_null=0.0)}
UNITS = {"CvSmc3": dict(lam="s", k="N", eps="m", d_null="N.m.s/rad"),
         "RvSmc3": dict(lam="s", k="m/s", eps="m", d_null="1/s")}
TIME_EXPONENTS = {"CvSmc3": dict(lam=-1, k=2, d_null=1), "RvSmc3": dict(lam=-1, k=1, d_null=1)}
NOMINAL = dict(m1=1.5, m2=1.0, m3=1.0, l1=0.1, l2=0.1, l3=0.1, g=9.81)
# regulation from the thesis's start with link 3 straight, theta = (8 pi/9, pi/12, 0), to its set point
Q0 = (8 * math.pi / 9, math.pi / 12, 0.0)
TARGET = (0.1 * math.cos(math.pi / 6), 0.25)
REGULAR = dict(theta1=0.4, theta2=1.1, theta3=-0.7, omega1=0.3, omega2=-0.2, omega3=0.5,
               x_ref=0.12, y_ref=0.15, vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
CHAIN3 = chain.ChainParams(manipulator3.MASSES, manipulator3.LENGTHS)


def _variables(fmu_dir, ident):
    with zipfile.ZipFile(fmu_dir / (ident + ".fmu")) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root, {v.get("name"): v for v in root.find("ModelVariables").findall("ScalarVariable")}


def _law(ident, params, values):
    q = tuple(values[n] for n in MEASURED[:3])
    w = tuple(values[n] for n in MEASURED[3:])
    g = dict(GAINS[ident], **params)
    if ident == "CvSmc3":
        tau, sigma, flags = laws_chain.cv_smc_chain(
            CHAIN3, g["lam"], g["k"], g["eps"], g["d_null"], q, w,
            values["x_ref"] + 1j * values["y_ref"], values["vx_ref"] + 1j * values["vy_ref"])
        return list(tau) + [sigma.real, sigma.imag, laws_chain.null_speed(CHAIN3, q, w)], flags
    tau, s1, s2, flags = laws_chain.rv_smc_chain(CHAIN3, g["lam"], g["k"], g["eps"], g["d_null"], q, w,
                                                 *(values[n] for n in REF))
    return list(tau) + [s1, s2, laws_chain.null_speed(CHAIN3, q, w)], flags


# --- interface ----------------------------------------------------------------

def test_nominal_defaults_are_the_three_link_plants():
    from controller_fmus import chain_base

    assert chain_base.MASSES == manipulator3.MASSES and chain_base.LENGTHS == manipulator3.LENGTHS


@pytest.mark.parametrize("ident", IDENTS)
def test_model_description(fmu_dir, ident):
    root, variables = _variables(fmu_dir, ident)
    assert validate_fmu(str(fmu_dir / (ident + ".fmu"))) == []
    assert root.find("CoSimulation").get("modelIdentifier") == ident
    description = root.get("description")
    for phrase in ("doStep(t, h) computes tau from the inputs set for time t", "[t, t+h]",
                   "After initialization the outputs already hold the torque for the initial inputs",
                   "d_null in " + UNITS[ident]["d_null"], "N = I - J+ J"):
        assert phrase in description, phrase
    by = {c: [n for n, v in variables.items() if v.get("causality") == c] for c in ("input", "output", "parameter")}
    assert by["input"] == list(INPUTS)
    assert by["output"] == ["tau1", "tau2", "tau3", *DIAGNOSTICS[ident], "null_speed", "singular"]
    assert by["parameter"] == [*NOMINAL, *GAINS[ident], "tau_max", "discretization", "saturation", "delay"]
    assert variables["singular"].find("Boolean") is not None
    declared = {u.get("name") for u in root.iter("Unit")}
    for name, v in variables.items():
        assert v.get("description") and len(v.get("description")) > 5, name
        real = v.find("Real")
        if real is not None:
            assert real.get("unit") in declared, name
    for name in ("tau1", "tau2", "tau3"):
        assert variables[name].find("Real").get("unit") == "N.m"
    for name, start in NOMINAL.items():
        assert variables[name].get("variability") == "fixed"
        real = variables[name].find("Real")
        assert float(real.get("start")) == start
        assert real.get("min") == (None if name == "g" else "0.0"), name
    for name, start in dict(GAINS[ident], tau_max=0.0).items():
        assert variables[name].get("variability") == "tunable", name
        real = variables[name].find("Real")
        assert float(real.get("start")) == start, name
        assert real.get("min") == "0.0", name
    for name, unit in UNITS[ident].items():
        assert variables[name].find("Real").get("unit") == unit, name
    for name in GAINS[ident]:
        node = variables[name].find("Annotations/Tool/TimeScaling")
        want = TIME_EXPONENTS[ident].get(name)
        assert (node is None) if want is None else (int(node.get("exponent")) == want), name


# --- outputs ---------------------------------------------------------------------

@pytest.mark.parametrize("ident", IDENTS)
def test_outputs_are_the_law_of_the_inputs_at_t(fmu_dir, ident):
    rnd = random.Random(21)
    params = dict(eps=0.005, d_null=1.5)
    s = Slave(fmu_dir, ident, None, params, REGULAR)
    outs = ("tau1", "tau2", "tau3") + DIAGNOSTICS[ident] + ("null_speed",)
    try:
        want, _ = _law(ident, params, REGULAR)
        assert s.get(*outs) == want                          # after initialization
        for i in range(50):
            values = dict(zip(MEASURED, [rnd.uniform(-2, 2) for _ in range(3)] + [rnd.uniform(-3, 3) for _ in range(3)]))
            values.update(zip(REF, [rnd.uniform(-0.2, 0.2) for _ in range(2)] + [rnd.uniform(-1, 1) for _ in range(4)]))
            s.set(**values)
            s.step(i * H)
            want, flags = _law(ident, params, values)
            assert s.get(*outs) == want
            assert s.singular() == (flags != 0)
        assert s.errors() == []
    finally:
        s.close()


@pytest.mark.parametrize("ident", IDENTS)
def test_stretched_arm_is_guarded_finite_and_flagged(fmu_dir, ident):
    s = Slave(fmu_dir, ident, None, dict(d_null=1.0), REGULAR)
    try:
        assert not s.singular()
        for i, q2 in enumerate((0.0, 1e-4, 0.0)):
            s.set(**dict(REGULAR, theta2=q2, theta3=0.0))
            s.step(i * H)
            assert s.singular()
            assert all(math.isfinite(v) for v in s.get("tau1", "tau2", "tau3", *DIAGNOSTICS[ident]))
        s.set(**REGULAR)
        s.step(3 * H)
        assert not s.singular()
        assert len([m for m in s.warnings() if "singular is true" in m]) == 1
        assert s.errors() == []
    finally:
        s.close()


@pytest.mark.parametrize("ident", IDENTS)
@pytest.mark.parametrize("params, name", [({"d_null": -1.0}, "d_null"), ({"lam": 0.0}, "lam"),
                                          ({"m3": 0.0}, "m3"), ({"tau_max": -1.0}, "tau_max")])
def test_invalid_parameters_are_an_error_naming_them(fmu_dir, ident, params, name):
    s = Slave(fmu_dir, ident, None, params)
    try:
        with pytest.raises(FMICallException):
            s.step(0.0)
        assert any(m.startswith(name + " = ") or (" %s = " % name) in m for m in s.errors()), s.errors()
    finally:
        s.close()


@pytest.mark.parametrize("ident", IDENTS)
def test_tau_max_limits_every_joint(fmu_dir, ident):
    s = Slave(fmu_dir, ident, None, dict(tau_max=0.5), REGULAR)
    try:
        s.step(0.0)
        tau = s.get("tau1", "tau2", "tau3")
        assert max(abs(v) for v in tau) == 0.5
        assert any("tau_max" in m for m in s.warnings())
    finally:
        s.close()


# --- closed loop with the 3-link plant ----------------------------------------------

class Loop:
    """Manipulator3 + a 3-joint controller, Gauss-Seidel, h = 1e-4 s, controller first, then plant."""

    def __init__(self, fmu_dir, ident, params=None):
        self.plant = Slave(fmu_dir, "Manipulator3", None, dict(zip(("theta1_0", "theta2_0", "theta3_0"), Q0)))
        meas = self.plant.get(*MEASURED)
        self.ref = [TARGET[0], TARGET[1], 0.0, 0.0, 0.0, 0.0]
        self.ctrl = Slave(fmu_dir, ident, None, params, dict(zip(INPUTS, meas + self.ref)))
        c, p = self.ctrl, self.plant
        self.c_in = [c.vr[n] for n in INPUTS]
        self.c_out = [c.vr[n] for n in ("tau1", "tau2", "tau3")]
        self.c_sing = [c.vr["singular"]]
        self.p_in = [p.vr[n] for n in ("tau1", "tau2", "tau3")]
        self.p_out = [p.vr[n] for n in MEASURED + ("x", "y")]
        self.y = p.fmu.getReal(self.p_out)

    def run(self, k0, k1):
        fc, fp = self.ctrl.fmu, self.plant.fmu
        rows = []
        for k in range(k0, k1):
            t = k * H
            fc.setReal(self.c_in, self.y[:6] + self.ref)
            fc.doStep(t, H)
            tau = fc.getReal(self.c_out)
            singular = bool(fc.getBoolean(self.c_sing)[0])
            fp.setReal(self.p_in, tau)
            fp.doStep(t, H)
            self.y = fp.getReal(self.p_out)
            rows.append((math.hypot(self.y[6] - TARGET[0], self.y[7] - TARGET[1]), singular, *tau, *self.y))
        return rows

    def close(self):
        errors = self.ctrl.errors() + self.plant.errors()
        self.ctrl.close()
        self.plant.close()
        assert errors == []


# Defaults (d_null = 0: the self-motion is left alone) and with the null space damped.
@pytest.mark.parametrize("ident, params", [("CvSmc3", {}), ("RvSmc3", {}),
                                           ("CvSmc3", {"d_null": 1.0}), ("RvSmc3", {"d_null": 20.0})])
def test_regulation_reaches_the_set_point_with_the_manipulator3(fmu_dir, ident, params):
    loop = Loop(fmu_dir, ident, params)
    try:
        rows = loop.run(0, 10000)
    finally:
        loop.close()
    errors = [r[0] for r in rows]
    rates = max(abs(v) for r in rows[-1000:] for v in r[8:11])
    print("%s %s: |e(1 s)| = %.3g m, max |e| over the last 0.1 s %.3g m, |e(0.3 s)| = %.3g m, "
          "max |tau| %.4g N.m, max joint rate over the last 0.1 s %.3g rad/s"
          % (ident, params, errors[-1], max(errors[-1000:]), errors[2999],
             max(abs(v) for r in rows for v in r[2:5]), rates))
    assert errors[-1] < 2e-3
    assert not any(r[1] for r in rows)
    if params:
        assert rates < 5.0     # the damped self-motion has settled


@pytest.mark.parametrize("ident", IDENTS)
def test_fmu_state_saved_at_half_time_replays_identically(fmu_dir, ident):
    loop = Loop(fmu_dir, ident, dict(eps=0.01, d_null=0.5 if ident == "CvSmc3" else 10.0))
    both = (loop.ctrl, loop.plant)
    try:
        loop.run(0, 500)
        y = loop.y
        saved = [s.fmu.getFMUstate() for s in both]
        serialized = [s.fmu.serializeFMUstate(state) for s, state in zip(both, saved)]
        first = loop.run(500, 1000)
        for s, state in zip(both, saved):
            s.fmu.setFMUstate(state)
        loop.y = y
        again = loop.run(500, 1000)
        for s, blob in zip(both, serialized):
            s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
        loop.y = y
        third = loop.run(500, 1000)
        for s, state in zip(both, saved):
            s.fmu.freeFMUstate(state)
    finally:
        loop.close()
    assert again == first and third == first
    assert first[0] != first[-1]

"""The spatial controller FMUs (QuatSmc, and RvSmc6 beside it) as FMUs, and QuatSmc's closed loop.

Both FMUs, FMI 2.0 and 3.0: they validate with FMPy; the interface (inputs, outputs,
parameters, units, time exponents); bad parameters refused in one line naming them; the
outputs equal laws_spatial's functions bit for bit, the orientation sign s carried; the FMU
state keeps s; the limit per joint; each FMU with fmus/Ur5.fmu in a Gauss-Seidel loop is the
monolithic loop bit for bit. QuatSmc on the UR5 model in a monolithic loop
(tests/support/spatial_loop.py): a start 350 degrees from the target turns 10 degrees; the
unit quaternions stay unit; the regulation and tracking targets of docs/models.md.
"""

import math
import random

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from controller_fmus import laws_spatial, pose_references
from plant_fmu import quaternion as qt
from plant_fmu import spatial, ur5_model
from support import spatial_loop as sl
from support.fmu3_slave import Slave3
from support.fmu_slave import Slave

IDENTS = ("QuatSmc", "RvSmc6")
MEASURED = tuple("theta%d" % i for i in range(1, 7)) + tuple("omega%d" % i for i in range(1, 7))
REF = tuple(name for name, _, _ in pose_references.SPATIAL_SIGNALS)
DIAG = tuple(name for name, _, _ in laws_spatial.DIAGNOSTICS)
TAUS = tuple("tau%d" % i for i in range(1, 7))
LIMITS = tuple("tau_max%d" % i for i in range(1, 7))
DEFAULTS = {"QuatSmc": sl.QUAT_GAINS, "RvSmc6": sl.RV_GAINS}
UNITS = {"QuatSmc": ("s", "N", "s", "N.m", "m", "rad", "1"), "RvSmc6": ("s", "m/s", "s", "rad/s", "m", "rad", "1")}
EXPONENTS = {"QuatSmc": (-1, 2, -1, 2, None, None, None), "RvSmc6": (-1, 1, -1, 1, None, None, None)}
LAW = {"QuatSmc": laws_spatial.quat_smc, "RvSmc6": laws_spatial.rv_smc6}


def _inputs(rnd, eta_sign=1.0):
    """Random measured state near sl.POSE and a reference near its tool pose, eta of sign eta_sign."""
    q = tuple(a + rnd.uniform(-0.2, 0.2) for a in sl.POSE)
    p, tool = spatial.tcp_pose(ur5_model.UR5, q)
    q_d = qt.mul(qt.exp(tuple(rnd.uniform(-0.4, 0.4) for _ in range(3))), tool)
    q_d = q_d if eta_sign > 0 else tuple(-c for c in q_d)
    ref = (tuple(a + rnd.uniform(-0.05, 0.05) for a in p) + tuple(rnd.uniform(-0.3, 0.3) for _ in range(6))
           + q_d + tuple(rnd.uniform(-0.5, 0.5) for _ in range(6)))
    return dict(zip(MEASURED + REF, q + tuple(rnd.uniform(-1.0, 1.0) for _ in range(6)) + ref))


def _clamp(tau, limits):
    return tuple(v if m <= 0.0 else max(-m, min(m, v)) for v, m in zip(tau, limits))


def _law(ident, values, s, limits=ur5_model.EFFORT_LIMITS):
    """The law function on the FMU's inputs, its torque limited as the FMU's: (outputs, s, flags)."""
    tau, s, diag, flags = LAW[ident](ur5_model.UR5, DEFAULTS[ident], tuple(values[n] for n in MEASURED[:6]),
                                     tuple(values[n] for n in MEASURED[6:]),
                                     pose_references.PoseReference.of(values[n] for n in REF), s)
    tau = _clamp(tau, limits)
    return list(tau) + list(diag), s, flags


# --- interface ---------------------------------------------------------------------

@pytest.mark.parametrize("ident", IDENTS)
@pytest.mark.parametrize("fmi", ("2.0", "3.0"))
def test_model_description(fmu_dir, fmu3_dir, ident, fmi):
    path = str((fmu_dir if fmi == "2.0" else fmu3_dir) / (ident + ".fmu"))
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.fmiVersion == fmi and md.coSimulation.modelIdentifier == ident
    assert "doStep(t, h) computes tau from the inputs set for time t" in md.description
    by = {c: [v for v in md.modelVariables if v.causality == c] for c in ("input", "output", "parameter")}
    assert [v.name for v in by["input"]] == list(MEASURED + REF)
    assert [v.name for v in by["output"]] == list(TAUS + DIAG) + ["singular"]
    assert [v.name for v in by["parameter"]] == ["g", "payload", *laws_spatial.GAIN_NAMES, *LIMITS]
    variables = {v.name: v for v in md.modelVariables}
    for name, start in zip(laws_spatial.GAIN_NAMES, DEFAULTS[ident]):
        assert float(variables[name].start) == start and variables[name].variability == "tunable"
    for name, unit in zip(laws_spatial.GAIN_NAMES, UNITS[ident]):
        assert variables[name].unit == unit, name
    for name, limit in zip(LIMITS, ur5_model.EFFORT_LIMITS):
        assert float(variables[name].start) == limit and variables[name].unit == "N.m"
    assert float(variables["payload"].start) == 0.0 and float(variables["g"].start) == 9.81
    for name in TAUS:
        assert variables[name].unit == "N.m"
    for v in md.modelVariables:
        assert v.name == "time" or (v.description and len(v.description) > 5), v.name


@pytest.mark.parametrize("ident", IDENTS)
def test_gains_carry_their_time_exponents(fmu_dir, ident):
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(fmu_dir / (ident + ".fmu")) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    variables = {v.get("name"): v for v in root.find("ModelVariables").findall("ScalarVariable")}
    for name, want in zip(laws_spatial.GAIN_NAMES, EXPONENTS[ident]):
        node = variables[name].find("Annotations/Tool/TimeScaling")
        assert (node is None) if want is None else (int(node.get("exponent")) == want), name


@pytest.mark.parametrize("ident", IDENTS)
@pytest.mark.parametrize("params, name", [({"lam_p": 0.0}, "lam_p"), ({"k_o": -1.0}, "k_o"),
                                          ({"eps_p": -1e-3}, "eps_p"), ({"delta": 1.0}, "delta"),
                                          ({"payload": -1.0}, "payload"), ({"tau_max3": -1.0}, "tau_max3"),
                                          ({"g": math.inf}, "g")])
def test_bad_parameters_are_one_error_naming_them(fmu_dir, ident, params, name):
    s = Slave(fmu_dir, ident, None, params)
    try:
        with pytest.raises(FMICallException):
            s.step(0.0)
        errors = s.errors()
        assert errors and all("\n" not in m for m in errors)
        assert any(m.startswith(name + " = ") or (" %s = " % name) in m for m in errors), errors
    finally:
        s.close()


# --- outputs: the law's, bit for bit ----------------------------------------------------

@pytest.mark.parametrize("ident", IDENTS)
@pytest.mark.parametrize("fmi", ("2.0", "3.0"))
def test_outputs_are_the_law_of_the_inputs_at_t_with_s_carried(fmu_dir, fmu3_dir, ident, fmi):
    rnd = random.Random(11)
    values = _inputs(rnd, -1.0)
    s = (Slave(fmu_dir, ident, None, None, values) if fmi == "2.0" else Slave3(fmu3_dir, ident, None, None, values))
    outs = TAUS + DIAG
    try:
        want, sign, flags = _law(ident, values, None)
        assert s.get(*outs) == want                       # after initialization
        for i in range(40):
            values = _inputs(rnd, rnd.choice((1.0, -1.0)))
            s.set(**values)
            s.step(i * sl.H)
            want, sign, flags = _law(ident, values, sign)
            assert s.get(*outs) == want
            assert s.singular() == (flags != 0)
        assert s.errors() == []
    finally:
        s.close()


def _pose_with_eta(eta):
    """Inputs at rest at sl.POSE with the reference at the tool point turned so that eta(q q_d*) = eta."""
    p, tool = spatial.tcp_pose(ur5_model.UR5, sl.POSE)
    q_d = qt.mul(qt.exp((0.0, 0.0, -2.0 * math.acos(eta))), tool)       # q q_d* = exp((0, 0, 2 acos eta))
    return dict(zip(MEASURED + REF, sl.POSE + (0.0,) * 6 + p + (0.0,) * 6 + q_d + (0.0,) * 6))


@pytest.mark.parametrize("ident", IDENTS)
def test_fmu_state_keeps_the_orientation_sign(fmu_dir, ident):
    s = Slave(fmu_dir, ident, None, None, _pose_with_eta(-0.5))
    try:
        sign = lambda: s.get("s")[0]
        assert s.get("eta")[0] == pytest.approx(-0.5) and sign() == -1.0
        s.set(**_pose_with_eta(0.05))
        s.step(0.0)
        assert sign() == -1.0                        # inside the hysteresis band: s holds
        saved = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(saved)
        s.set(**_pose_with_eta(0.5))
        s.step(sl.H)
        assert sign() == 1.0                         # past +delta: s switches
        for restore in (lambda: s.fmu.setFMUstate(saved), lambda: s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))):
            restore()
            assert sign() == -1.0
            s.set(**_pose_with_eta(0.05))
            s.step(sl.H)
            assert sign() == -1.0                    # the restored s, not the later +1
        s.fmu.freeFMUstate(saved)
        assert s.errors() == []
    finally:
        s.close()


@pytest.mark.parametrize("ident", IDENTS)
def test_the_limit_is_per_joint(fmu_dir, ident):
    values = _inputs(random.Random(12))
    limits = dict(zip(LIMITS, (0.5, 0.0, 0.2, 0.01, 0.01, 0.01)))   # 0: no limit on joint 2
    s = Slave(fmu_dir, ident, None, limits, values)
    try:
        s.step(0.0)
        want, _, _ = _law(ident, values, None, tuple(limits.values()))
        free, _, _ = _law(ident, values, None, (0.0,) * 6)
        assert s.get(*TAUS) == want[:6]
        assert any(abs(f) > m > 0.0 for f, m in zip(free, limits.values()))   # the limit acted
        assert any("tau_max1..6" in m for m in s.warnings())
    finally:
        s.close()


def test_an_unreachable_reference_is_flagged():
    values = _inputs(random.Random(13))
    values.update(x_ref=2.0, y_ref=0.0, z_ref=0.5)
    _, _, flags = _law("QuatSmc", values, None)
    assert flags == laws_spatial.GUARD_REACH


# --- closed loop, monolithic (the UR5 model and the law in a Python loop) -----------------------

def test_a_start_350_degrees_from_the_target_turns_10_degrees():
    p, tool = spatial.tcp_pose(ur5_model.UR5, sl.POSE)
    axis = (0.6, 0.0, 0.8)
    target = qt.mul(qt.from_axis_angle(axis, math.radians(350.0)), tool)
    assert target[0] * tool[0] + qt.dot(target[1:], tool[1:]) < 0.0     # the naive error is 350 degrees
    rows, _ = sl.run(laws_spatial.quat_smc, sl.QUAT_GAINS, pose_references.hold(p, target), 0.4, h=1e-3)
    turned = max(sl.angle_between(r[3], tool) for r in rows)
    assert math.degrees(turned) < 11.0
    assert math.degrees(rows[-1][2]) < 1.0 and all(r[5] == -1.0 for r in rows)


def test_the_unit_quaternions_stay_unit_over_a_run():
    rows, _ = sl.run(laws_spatial.quat_smc, sl.QUAT_GAINS, sl.tracking_reference(), 0.2)
    ref = sl.tracking_reference()
    for t, _, _, tool, _, _, _ in rows:
        assert abs(qt.norm(tool[1:] + (tool[0],)) - 1.0) < 1e-12
        eta, v = laws_spatial.orientation_error(tool, pose_references.PoseReference.of(ref(t)).q)
        assert abs(math.sqrt(eta * eta + qt.dot(v, v)) - 1.0) < 1e-12


@pytest.mark.parametrize("h", (1e-3, 1e-4))     # the UR5 campaign's controller step, and the thesis's
def test_regulation_and_tracking_targets(h):
    # docs/models.md, "The quaternion CV-SMC": regulation within 1 mm and 0.5 deg; tracking RMS < 2 mm, < 1 deg
    final_p, final_o, rms_p, rms_o, guarded = sl.short_targets(laws_spatial.quat_smc, sl.QUAT_GAINS, h)
    assert final_p < 1e-3 and final_o < 0.5
    assert rms_p < 2e-3 and rms_o < 1.0
    assert not guarded


@pytest.mark.parametrize("ident", IDENTS)
def test_the_fmus_closed_loop_with_ur5_fmu_is_the_monolithic_loop_bit_for_bit(fmu_dir, ident):
    # Gauss-Seidel at h = 1e-3 s: the controller takes the plant's outputs at t_k and steps, then the
    # plant integrates over [t_k, t_k + h] with that torque (one RK4 substep: max_step = 2e-3 s)
    h, steps = 1e-3, 100
    reference = sl.regulation_target()
    want, _ = sl.run(LAW[ident], DEFAULTS[ident], reference, steps * h, h=h)
    plant = Slave(fmu_dir, "Ur5", None, {"theta%d_0" % (i + 1): q for i, q in enumerate(sl.POSE)})
    ctrl = Slave(fmu_dir, ident, None, None, dict(zip(MEASURED + REF, tuple(plant.get(*MEASURED)) + reference(0.0))))
    try:
        got = []
        for k in range(steps):
            ctrl.set(**dict(zip(MEASURED + REF, tuple(plant.get(*MEASURED)) + reference(k * h))))
            ctrl.step(k * h, h)
            tau = ctrl.get(*TAUS)
            got.append((tuple(tau), ctrl.get("s")[0]))
            plant.set(**dict(zip(TAUS, tau)))
            plant.step(k * h, h)
        assert got == [(r[4], r[5]) for r in want]
        assert ctrl.errors() == [] and plant.errors() == []
    finally:
        ctrl.close()
        plant.close()


@pytest.mark.parametrize("name, bad", [("lam_p", 0.0), ("lam_o", -1.0), ("k_p", -1.0), ("k_o", -0.5),
                                       ("eps_p", -1e-3), ("eps_o", -1e-3), ("delta", 1.0), ("delta", -0.1)])
def test_a_bad_gain_is_refused_by_name(name, bad):
    from controller_fmus.quat_smc import QuatSmc

    slave = QuatSmc(instance_name="gains")
    assert slave.validate() is None
    setattr(slave, name, bad)
    assert slave.validate().startswith("%s = %r " % (name, bad))

"""The built plant FMU (fmus/Manipulator.fmu) driven through FMPy.

Reference trajectories come from scipy's DOP853 (rtol = atol = 1e-12) on a
right-hand side written here by the Newton-Euler / d'Alembert route (COM
Jacobians of two uniform bars), independent of plant_fmu.physics.
"""

import contextlib
import math
import re

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from scipy.integrate import solve_ivp

from support.plant_slave import DISCARD, ERROR, OK, Plant

NOMINAL = dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81, b1=0.0, b2=0.0)
OUTPUTS = ("theta1", "theta2", "omega1", "omega2", "x", "y")
START = dict(theta1_0=0.3, theta2_0=0.5)


# --- independent reference model --------------------------------------------------

def reference_rhs(par, tau=(0.0, 0.0), tau_d=(0.0, 0.0)):
    """y = (q1, q2, w1, w2) -> ydot, from sum_i [m_i J_vi^T a_ci + I_i J_wi^T alpha_i] = Q."""
    m1, m2, l1, l2, g = (par[k] for k in ("m1", "m2", "l1", "l2", "g"))
    b = np.array([par["b1"], par["b2"]])
    i1, i2 = m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12
    jw1, jw2 = np.array([1.0, 0.0]), np.array([1.0, 1.0])       # link angular-rate Jacobians
    tau_net = np.array(tau, float) - np.array(tau_d, float)

    def rhs(t, y):
        q1, q2, w1, w2 = y
        c1, s1, c12, s12 = math.cos(q1), math.sin(q1), math.cos(q1 + q2), math.sin(q1 + q2)
        # COM position Jacobians and the velocity-product part of the COM accelerations
        jv1 = np.array([[-l1 / 2 * s1, 0.0], [l1 / 2 * c1, 0.0]])
        jv2 = np.array([[-l1 * s1 - l2 / 2 * s12, -l2 / 2 * s12], [l1 * c1 + l2 / 2 * c12, l2 / 2 * c12]])
        acc1 = -l1 / 2 * w1 ** 2 * np.array([c1, s1])
        acc2 = -l1 * w1 ** 2 * np.array([c1, s1]) - l2 / 2 * (w1 + w2) ** 2 * np.array([c12, s12])
        M = (m1 * jv1.T @ jv1 + m2 * jv2.T @ jv2
             + i1 * np.outer(jw1, jw1) + i2 * np.outer(jw2, jw2))
        grav = np.array([0.0, -g])                                 # gravity along -y
        rhs_ = (tau_net - b * np.array([w1, w2])
                - m1 * jv1.T @ acc1 - m2 * jv2.T @ acc2
                + m1 * jv1.T @ grav + m2 * jv2.T @ grav)
        qdd = np.linalg.solve(M, rhs_)
        return [w1, w2, qdd[0], qdd[1]]

    return rhs


def reference(par, y0, times, tau=(0.0, 0.0), tau_d=(0.0, 0.0)):
    """States (n, 4) at `times` and TCP (n, 2)."""
    sol = solve_ivp(reference_rhs(par, tau, tau_d), (times[0], times[-1]), y0, method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=times)
    assert sol.success
    y = sol.y.T
    q1, q12 = y[:, 0], y[:, 0] + y[:, 1]
    xy = np.column_stack([par["l1"] * np.cos(q1) + par["l2"] * np.cos(q12),
                          par["l1"] * np.sin(q1) + par["l2"] * np.sin(q12)])
    return y, xy


def fk(l1, l2, q1, q2):
    return (l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2))


# --- FMU driving --------------------------------------------------------------------

@pytest.fixture(scope="module")
def plant_fmu(fmu_dir):
    path = fmu_dir / "Manipulator.fmu"
    md = read_model_description(str(path))
    return md, extract(str(path))


@pytest.fixture
def make_plant(plant_fmu):
    """Factory of plant instances, each terminated and freed at teardown."""
    md, unzipdir = plant_fmu
    made = []

    def make(name="plant"):
        p = Plant(md, unzipdir, "%s%d" % (name, len(made)), OUTPUTS)
        made.append(p)
        return p

    yield make
    for p in made:
        with contextlib.suppress(FMICallException):
            p.close()


def _assert_matches(out, ref_y, ref_xy, tol):
    err_q = np.abs(out[:, :2] - ref_y[:, :2]).max()
    err_w = np.abs(out[:, 2:4] - ref_y[:, 2:4]).max()
    err_xy = np.abs(out[:, 4:6] - ref_xy).max()
    assert err_q < tol, err_q
    assert err_w < 10 * tol, err_w
    assert err_xy < tol, err_xy
    return err_q


# --- trajectories -------------------------------------------------------------------

def test_free_motion_under_gravity_matches_reference(make_plant):
    plant = make_plant()
    plant.init(**START)
    h, n = 1e-4, 5000
    out = plant.run(h, n)
    times = h * np.arange(n + 1)
    ref_y, ref_xy = reference(NOMINAL, [0.3, 0.5, 0.0, 0.0], times)
    _assert_matches(out, ref_y, ref_xy, 1e-8)
    assert abs(out[-1, 0] - 0.3) > 0.5       # it fell a long way: the comparison is not trivial


def test_coarse_communication_step_still_matches(make_plant):
    plant = make_plant()
    plant.init(**START)                      # default max_step 1e-4: 100 RK4 substeps per 1e-2 step
    h, n = 1e-2, 50
    out = plant.run(h, n)
    ref_y, ref_xy = reference(NOMINAL, [0.3, 0.5, 0.0, 0.0], h * np.arange(n + 1))
    _assert_matches(out, ref_y, ref_xy, 1e-8)


def test_max_step_sets_the_substeps(make_plant):
    """With max_step = h a 1e-2 step is one RK4 step: visibly less accurate; the default is not."""
    coarse, fine = make_plant(), make_plant()
    coarse.init(max_step=1e-2, **START)
    fine.init(**START)
    h, n = 1e-2, 50
    ref_y, _ = reference(NOMINAL, [0.3, 0.5, 0.0, 0.0], h * np.arange(n + 1))
    err_coarse = np.abs(coarse.run(h, n)[:, :2] - ref_y[:, :2]).max()
    err_fine = np.abs(fine.run(h, n)[:, :2] - ref_y[:, :2]).max()
    assert err_fine < 1e-8 < 1e-6 < err_coarse < 1e-1, (err_fine, err_coarse)
    # max_step is tunable: changing it while stepping is accepted and takes effect
    assert coarse.set(max_step=1e-4) == OK
    assert coarse.errors() == []
    assert coarse.step(h) == OK


@pytest.mark.parametrize("params, inputs", [
    (dict(m2=1.0), {}),
    (dict(l1=0.15), {}),
    (dict(m1=2.25, m2=1.0), {}),
    (dict(l2=0.3, g=3.7), {}),
    (dict(b1=0.3, b2=0.1), {}),
    (dict(g=0.0, omega1_0=2.0, omega2_0=-3.0), {}),
    ({}, dict(tau1=0.5, tau2=-0.2)),
    ({}, dict(tau_d1=0.5, tau_d2=-0.5)),
    (dict(b2=0.05), dict(tau1=0.8, tau2=0.3, tau_d1=0.2, tau_d2=-0.1)),
], ids=lambda v: ",".join(v) or "-")
def test_parameters_and_inputs_take_effect(make_plant, params, inputs):
    plant = make_plant()
    plant.init(**START, **params)
    assert plant.set(**inputs) == OK
    h, n = 1e-3, 200
    out = plant.run(h, n)
    par = dict(NOMINAL, **{k: v for k, v in params.items() if k in NOMINAL})
    y0 = [0.3, 0.5, params.get("omega1_0", 0.0), params.get("omega2_0", 0.0)]
    tau = (inputs.get("tau1", 0.0), inputs.get("tau2", 0.0))
    tau_d = (inputs.get("tau_d1", 0.0), inputs.get("tau_d2", 0.0))
    times = h * np.arange(n + 1)
    ref_y, ref_xy = reference(par, y0, times, tau, tau_d)
    _assert_matches(out, ref_y, ref_xy, 1e-8)
    # and it differs from the nominal, input-free trajectory by far more than the tolerance
    nominal_y, _ = reference(NOMINAL, [0.3, 0.5, 0.0, 0.0], times)
    assert np.abs(out[:, :2] - nominal_y[:, :2]).max() > 1e-4
    assert plant.errors() == []


def test_outputs_valid_after_initialization_before_first_step(make_plant):
    default = make_plant()
    default.init()
    np.testing.assert_allclose(default.outputs(), [0, 0, 0, 0, 0.3, 0.0], atol=1e-15)

    plant = make_plant()
    start = dict(theta1_0=0.7, theta2_0=-1.1, omega1_0=0.4, omega2_0=-0.2)
    plant.init(l1=0.15, l2=0.25, **start)
    got = dict(zip(OUTPUTS, plant.get(*OUTPUTS)))
    assert (got["theta1"], got["theta2"], got["omega1"], got["omega2"]) == (0.7, -1.1, 0.4, -0.2)
    assert (got["x"], got["y"]) == pytest.approx(fk(0.15, 0.25, 0.7, -1.1), abs=1e-15)
    # theta1_0 alone moves the outputs
    other = make_plant()
    other.init(theta1_0=-0.4)
    assert other.get("theta1", "x", "y") == pytest.approx([-0.4, *fk(0.1, 0.2, -0.4, 0.0)], abs=1e-15)
    for p in (default, plant, other):
        assert p.errors() == []


# --- bad values -------------------------------------------------------------------------

def _names(message, name):
    return re.search(r"(?<![\w.])%s(?![\w])" % re.escape(name), message) is not None


@pytest.mark.parametrize("when, name, value, text", [
    ("after", "tau1", math.nan, "nan"),
    ("after", "tau2", math.inf, "inf"),
    ("after", "tau_d1", -math.inf, "-inf"),
    ("before", "m1", 0.0, "0.0"),
    ("before", "l2", -0.1, "-0.1"),
    ("before", "m2", math.nan, "nan"),
    ("before", "b1", -1.0, "-1.0"),
    ("before", "max_step", 0.0, "0.0"),
    ("after", "m1", 3.0, "3.0"),            # a fixed parameter, after initialization
])
def test_bad_value_is_reported_by_name_and_the_run_stops_cleanly(make_plant, when, name, value, text):
    bystander = make_plant("ok")            # a healthy instance in the same process
    bystander.init(**START)
    plant = make_plant("bad")
    if when == "before":
        plant.init(**START, **{name: value})
    else:
        plant.init(**START)
        assert plant.step(1e-3) == OK
    before = plant.outputs()
    if when == "after":
        plant.set(**{name: value})
    # the message comes at once (fmi2Error), names the variable and its value
    errors = plant.errors()
    assert len(errors) == 1, plant.log
    assert _names(errors[0], name) and text in errors[0], errors[0]
    assert [s for s, _, _ in plant.log] == [ERROR]
    # the bad value was not used: the next doStep is refused (fmi2Discard), outputs stay finite
    assert plant.step(1e-3) == DISCARD
    after = plant.outputs()
    assert np.all(np.isfinite(after))
    np.testing.assert_array_equal(after, before)
    assert plant.step(1e-3) == DISCARD      # latched
    assert len(plant.errors()) == 3 and all(name in m for m in plant.errors())
    if name == "m1" and when == "after":
        assert plant.get("m1") == [1.5]     # refused: the fixed parameter kept its value
    # the outputs held are a consistent state: the TCP is FK of the joint outputs
    assert tuple(after[4:]) == pytest.approx(fk(0.1, 0.2, after[0], after[1]), abs=1e-15)
    # no crash: the failing instance terminates normally, the other one steps on
    plant.close()
    assert bystander.step(1e-3) == OK and bystander.errors() == []


def test_bad_communication_step_is_reported(make_plant):
    plant = make_plant()
    plant.init(**START)
    assert plant.step(0.0) == DISCARD
    assert any("step" in m and "0.0" in m for m in plant.errors()), plant.log
    assert np.all(np.isfinite(plant.outputs()))


def test_state_overflow_is_reported_and_outputs_hold_the_last_finite_state(make_plant):
    plant = make_plant()
    plant.init(**START)
    assert plant.step(1e-4) == OK
    assert plant.set(tau1=1e300) == OK      # finite, so accepted
    assert plant.errors() == []
    status = plant.step(1e-2)
    assert status == DISCARD
    errors = plant.errors()
    assert len(errors) == 1, plant.log
    message = errors[0]
    # names the state variable(s) that went non-finite, with the value
    assert re.search(r"\b(theta|omega)[12] = (nan|inf|-inf)\b", message), message
    out = plant.outputs()
    assert np.all(np.isfinite(out)), out
    assert plant.step(1e-2) == DISCARD
    assert np.array_equal(plant.outputs(), out)
    assert "not stepping" in plant.errors()[-1]


def test_two_instances_run_independently(make_plant):
    a, b = make_plant("a"), make_plant("b")
    a.init(**START)
    b.init(theta1_0=-1.0, theta2_0=1.2, m2=1.0)
    h, n = 1e-3, 100
    outs_a, outs_b = [], []
    for k in range(n):                      # interleaved stepping
        assert a.step(h) == OK and b.step(h) == OK
        a.t = b.t = (k + 1) * h
        outs_a.append(a.outputs())
        outs_b.append(b.outputs())
    times = h * np.arange(1, n + 1)
    ref_a, _ = reference(NOMINAL, [0.3, 0.5, 0.0, 0.0], np.concatenate([[0.0], times]))
    ref_b, _ = reference(dict(NOMINAL, m2=1.0), [-1.0, 1.2, 0.0, 0.0], np.concatenate([[0.0], times]))
    assert np.abs(np.array(outs_a)[:, :4] - ref_a[1:]).max() < 1e-8
    assert np.abs(np.array(outs_b)[:, :4] - ref_b[1:]).max() < 1e-8


def test_simulate_fmu_with_start_values(fmu_dir):
    from fmpy import simulate_fmu

    res = simulate_fmu(str(fmu_dir / "Manipulator.fmu"), start_values=dict(START, m2=1.0),
                       stop_time=0.5, step_size=1e-2, output_interval=1e-2, output=list(OUTPUTS))
    t = res["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.5)
    ref_y, ref_xy = reference(dict(NOMINAL, m2=1.0), [0.3, 0.5, 0.0, 0.0], np.asarray(t, float))
    out = np.column_stack([res[k] for k in OUTPUTS])
    _assert_matches(out, ref_y, ref_xy, 1e-8)

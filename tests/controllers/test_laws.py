"""Each control law, run through its built FMU, against its formulas in docs/models.md.

The reference values come from an independent evaluation written here from
docs/models.md (The 2-link arm, The 2-link controllers and one section per law) (numpy and complex arithmetic, matrix inverses by
np.linalg), never from controller_fmus or plant_fmu. Samples are a few
hundred random states and references away from the singular poses, where
every law must be exactly its formula (singular stays false); the
guards are tested in test_controller_fmus.py.
"""

import math

import numpy as np
import pytest

from support.fmu_slave import Slave

H = 1e-4
N_SAMPLES = 300
INPUTS = ("theta1", "theta2", "omega1", "omega2", "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
NOMINAL = dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81)
OTHER = dict(m1=1.2, m2=2.6, l1=0.12, l2=0.23, g=9.7)   # a controller model that is not the default
MODELS = {"nominal": NOMINAL, "other": OTHER}


# --- docs/models.md's formulas, independently ------------------------------------------

def arm(P, q, w):
    """M, n = C w + G, z, zdot, xi, zeta, J, Jdot w of docs/models.md, The 2-link arm (numpy / complex)."""
    m1, m2, l1, l2, g = P["m1"], P["m2"], P["l1"], P["l2"], P["g"]
    I1, I2 = m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12
    c2, th12 = math.cos(q[1]), q[0] + q[1]
    M = np.array([[m1 * l1 ** 2 / 4 + I1 + m2 * (l1 ** 2 + l2 ** 2 / 4 + l1 * l2 * c2) + I2,
                   m2 * (l2 ** 2 / 4 + l1 * l2 * c2 / 2) + I2],
                  [m2 * (l2 ** 2 / 4 + l1 * l2 * c2 / 2) + I2, m2 * l2 ** 2 / 4 + I2]])
    h = m2 * l1 * l2 * math.sin(q[1]) / 2
    Cw = np.array([-h * (2 * w[0] * w[1] + w[1] ** 2), h * w[0] ** 2])
    G = np.array([(m1 * l1 / 2 + m2 * l1) * g * math.cos(q[0]) + m2 * g * l2 / 2 * math.cos(th12),
                  m2 * g * l2 / 2 * math.cos(th12)])
    e1, e12 = np.exp(1j * q[0]), np.exp(1j * th12)
    z = l1 * e1 + l2 * e12
    xi = 1j * np.array([l1 * e1 + l2 * e12, l2 * e12])
    zeta = -(l1 * w[0] ** 2 * e1 + l2 * (w[0] + w[1]) ** 2 * e12)
    J = np.array([xi.real, xi.imag])
    return dict(M=M, n=Cw + G, z=z, zdot=xi @ w, xi=xi, zeta=zeta, J=J,
                p=np.array([z.real, z.imag]), jdw=np.array([zeta.real, zeta.imag]))


def inverse_kinematics(P, x, y):
    l1, l2 = P["l1"], P["l2"]
    th2 = math.acos((x * x + y * y - l1 ** 2 - l2 ** 2) / (2 * l1 * l2))
    return np.array([math.atan2(y, x) - math.atan2(l2 * math.sin(th2), l1 + l2 * math.cos(th2)), th2])


def joint_reference(P, pd, vd, ad):
    """q_d (IK), qd_d = J(q_d)^-1 pdot_d, qdd_d = J(q_d)^-1 (pdd_d - Jdot(q_d, qd_d) qd_d)."""
    qd = inverse_kinematics(P, *pd)
    J = arm(P, qd, np.zeros(2))["J"]
    qdot = np.linalg.solve(J, vd)
    qddot = np.linalg.solve(J, ad - arm(P, qd, qdot)["jdw"])
    return qd, qdot, qddot


def sign(v, eps):
    return np.clip(v / eps, -1, 1) if eps > 0 else np.sign(v)


def cv_smc(P, lam, k, eps, law, q, w, pd, vd, ad):
    """(tau, sigma) of the CV-SMC."""
    a = arm(P, q, w)
    zd, zdd, zddd = complex(*pd), complex(*vd), complex(*ad)
    sigma = (a["z"] - zd) + lam * (a["zdot"] - zdd)
    gamma = np.real(np.conj(sigma) * a["xi"]) / max(abs(sigma), eps) if sigma != 0 else np.zeros(2)
    tau = -k * gamma
    if law == "equivalent":
        psi = (a["zdot"] - zdd) + lam * (a["zeta"] - zddd)
        row = a["xi"] @ np.linalg.inv(a["M"])         # xi^T M^-1, complex 1x2
        A = np.array([row.real, row.imag])            # xi^T M^-1 (tau_eq - n) = -Psi / lam, split
        tau = a["n"] + np.linalg.solve(A, -np.array([psi.real, psi.imag]) / lam) + tau
    return tau, np.array([sigma.real, sigma.imag])


def rv_smc(P, lam, k, eps, space, q, w, pd, vd, ad):
    """(tau, sigma) of the RV-SMC."""
    a = arm(P, q, w)
    M, n = a["M"], a["n"]
    if space == "cartesian":
        pdot = a["J"] @ w
        sigma = (a["p"] - pd) + lam * (pdot - vd)
        psi = (pdot - vd) + lam * (a["jdw"] - ad)
        gam = lam * a["J"]
        tau = -M @ np.linalg.solve(gam, psi) + n - k * M @ np.linalg.solve(gam, sign(sigma, eps))
    else:
        qd, qdot, qddot = joint_reference(P, pd, vd, ad)
        sigma = (q - qd) + lam * (w - qdot)
        tau = M @ (qddot - (w - qdot) / lam) + n - (k / lam) * M @ sign(sigma, eps)
    return tau, sigma


def pid(P, gains, integral, q, w, pd, vd):
    """(tau, e2) of the PD / PID; integral = int e2 up to this sample."""
    a = arm(P, q, w)
    qd, qdot, _ = joint_reference(P, pd, vd, np.zeros(2))
    e, edot = qd - q, qdot - w
    v = np.array([gains["Kp1"] * e[0] + gains["Kd1"] * edot[0],
                  gains["Kp2"] * e[1] + gains["Ki2"] * integral + gains["Kd2"] * edot[1]])
    return a["M"] @ v + a["n"], e[1]


def sfc(P, gains, integrals, q, w, pd):
    """(tau, (x - x_d, y - y_d)) of the state feedback; integrals of x - x_d, y - y_d so far."""
    a = arm(P, q, w)
    e = a["p"] - pd
    v = np.array([-(gains["K11"] * w[0] + gains["K12"] * e[0] + gains["Ki1"] * integrals[0]),
                  -(gains["K21"] * w[1] + gains["K22"] * e[1] + gains["Ki2"] * integrals[1])])
    return a["M"] @ v + a["n"], e


# --- samples ----------------------------------------------------------------------

def samples(P, seed, n=N_SAMPLES):
    """Random states (theta2 at least 0.2 rad from a singular pose) and reachable references.

    The reference radius stays 10 % inside the annulus so that J(q_d) is
    regular too; rates up to 3 rad/s, reference rates 0.5 m/s, accelerations 2 m/s^2.
    """
    rng = np.random.default_rng(seed)
    rmin, rmax = abs(P["l1"] - P["l2"]), P["l1"] + P["l2"]
    out = []
    for _ in range(n):
        q = np.array([rng.uniform(-math.pi, math.pi), rng.choice([-1, 1]) * rng.uniform(0.2, math.pi - 0.2)])
        w = rng.uniform(-3, 3, 2)
        r = rng.uniform(rmin + 0.1 * (rmax - rmin), rmax - 0.1 * (rmax - rmin))
        phi = rng.uniform(-math.pi, math.pi)
        out.append((q, w, np.array([r * math.cos(phi), r * math.sin(phi)]),
                    rng.uniform(-0.5, 0.5, 2), rng.uniform(-2, 2, 2)))
    return out


def inputs(q, w, pd, vd, ad):
    return dict(zip(INPUTS, (*q, *w, *pd, *vd, *ad)))


def close(actual, expected, tol=1e-10):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    return np.all(np.abs(actual - expected) <= tol * np.maximum(1.0, np.abs(expected)))


def run_samples(slave, law, P, seed, outs):
    """Step the FMU through the samples; compare outs (output names) with law(sample)."""
    bad = []
    for i, (q, w, pd, vd, ad) in enumerate(samples(P, seed)):
        slave.set(**inputs(q, w, pd, vd, ad))
        slave.step(i * H)
        got = slave.get(*outs)
        want = law(q, w, pd, vd, ad)
        assert not slave.singular(), "guard engaged at a regular sample %d" % i
        if not close(got, want):
            bad.append((i, got, list(want)))
    assert not bad, "%d of %d samples differ, first: %r" % (len(bad), N_SAMPLES, bad[0])


# --- tests ------------------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("law", ["simplified", "equivalent"])
@pytest.mark.parametrize("eps", [0.0, 0.2])
def test_cv_smc_equals_its_formula(fmu_dir, law, eps, model):
    P = MODELS[model]
    lam, k = 0.05, 750.0
    s = Slave(fmu_dir, "CvSmc", {"law": law}, dict(P, lam=lam, k=k, eps=eps))

    def want(q, w, pd, vd, ad):
        tau, sigma = cv_smc(P, lam, k, eps, law, q, w, pd, vd, ad)
        return [*tau, *sigma]

    run_samples(s, want, P, 1, ("tau1", "tau2", "sigma_re", "sigma_im"))
    s.close()


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("space", ["cartesian", "joint"])
@pytest.mark.parametrize("eps", [0.0, 0.1])
def test_rv_smc_equals_its_formula(fmu_dir, space, eps, model):
    P = MODELS[model]
    lam, k = 0.05, 25.0
    s = Slave(fmu_dir, "RvSmc", {"space": space}, dict(P, lam=lam, k=k, eps=eps))

    def want(q, w, pd, vd, ad):
        tau, sigma = rv_smc(P, lam, k, eps, space, q, w, pd, vd, ad)
        return [*tau, *sigma]

    run_samples(s, want, P, 2, ("tau1", "tau2", "sigma1", "sigma2"))
    s.close()


@pytest.mark.parametrize("model", MODELS)
def test_pid_equals_its_formula_with_its_integral(fmu_dir, model):
    P = MODELS[model]
    gains = dict(Kp1=500.0, Kd1=50.0, Kp2=500.0, Ki2=10.0, Kd2=50.0)
    s = Slave(fmu_dir, "Pid", {}, dict(P, **gains))
    state = {"int": 0.0}

    def want(q, w, pd, vd, ad):
        tau, e2 = pid(P, gains, state["int"], q, w, pd, vd)
        used = state["int"]
        state["int"] += e2 * H          # forward Euler after use
        return [*tau, used]

    run_samples(s, want, P, 3, ("tau1", "tau2", "int_e2"))
    s.close()


@pytest.mark.parametrize("model", MODELS)
def test_sfc_equals_its_formula_with_its_integrals(fmu_dir, model):
    P = MODELS[model]
    gains = dict(K11=255.5, K12=-46352.0, K21=196.7, K22=-44838.0, Ki1=-5000.0, Ki2=-3000.0)
    s = Slave(fmu_dir, "Sfc", {}, dict(P, **gains))
    state = {"int": np.zeros(2)}

    def want(q, w, pd, vd, ad):
        tau, e = sfc(P, gains, state["int"], q, w, pd)
        used = state["int"].copy()
        state["int"] = state["int"] + e * H
        return [*tau, *used]

    run_samples(s, want, P, 4, ("tau1", "tau2", "int_ex", "int_ey"))
    s.close()


@pytest.mark.parametrize("ident, strings, law", [
    ("CvSmc", {"law": "simplified"}, lambda q, w, pd, vd, ad: cv_smc(NOMINAL, 0.05, 750.0, 0.0, "simplified",
                                                                      q, w, pd, vd, ad)[0]),
    ("RvSmc", {"space": "cartesian"}, lambda q, w, pd, vd, ad: rv_smc(NOMINAL, 0.05, 25.0, 0.0, "cartesian",
                                                                       q, w, pd, vd, ad)[0]),
    ("Pid", {}, lambda q, w, pd, vd, ad: pid(NOMINAL, dict(Kp1=500.0, Kd1=50.0, Kp2=500.0, Ki2=0.0, Kd2=50.0),
                                             0.0, q, w, pd, vd)[0]),
])
def test_tau_max_clips_each_joint(fmu_dir, ident, strings, law):
    tau_max = 5.0
    params = {"tau_max": tau_max, "Ki2": 0.0} if ident == "Pid" else {"tau_max": tau_max}
    s = Slave(fmu_dir, ident, strings, params)
    clipped = 0
    for i, smp in enumerate(samples(NOMINAL, 5, 100)):
        s.set(**inputs(*smp))
        s.step(i * H)
        raw = law(*smp)
        clipped += np.any(np.abs(raw) > tau_max)
        assert close(s.get("tau1", "tau2"), np.clip(raw, -tau_max, tau_max))
    assert clipped > 10
    warnings = [m for st, m in s.messages if st == 1 and "tau_max" in m]
    assert len(warnings) == 1, s.messages       # once per episode
    s.close()


def test_pid_integral_advances_by_h_after_use(fmu_dir):
    P = NOMINAL
    gains = dict(Kp1=500.0, Kd1=50.0, Kp2=500.0, Ki2=10.0, Kd2=50.0)
    q, w, pd, vd, ad = samples(P, 6, 1)[0]
    s = Slave(fmu_dir, "Pid", {}, gains, inputs(q, w, pd, vd, ad))
    e2 = pid(P, gains, 0.0, q, w, pd, vd)[1]
    integral = 0.0
    for t, h in ((0.0, 1e-3), (1e-3, 2.5e-4), (1.25e-3, 1e-4)):
        s.step(t, h)
        tau1, tau2, used = s.get("tau1", "tau2", "int_e2")
        assert used == pytest.approx(integral, rel=1e-12, abs=1e-15)
        assert close([tau1, tau2], pid(P, gains, integral, q, w, pd, vd)[0])
        integral += e2 * h
    assert integral == pytest.approx(e2 * 1.35e-3, rel=1e-12)
    s.close()


def test_sfc_integrals_advance_by_h_after_use(fmu_dir):
    P = NOMINAL
    gains = dict(K11=75.0, K12=-12500.0, K21=75.0, K22=-6250.0, Ki1=-5000.0, Ki2=-5000.0)
    q, w, pd, vd, ad = samples(P, 7, 1)[0]
    s = Slave(fmu_dir, "Sfc", {}, gains, inputs(q, w, pd, vd, ad))
    e = sfc(P, gains, np.zeros(2), q, w, pd)[1]
    integral = np.zeros(2)
    for t, h in ((0.0, 1e-3), (1e-3, 1e-4), (1.1e-3, 1e-4)):
        s.step(t, h)
        out = s.get("tau1", "tau2", "int_ex", "int_ey")
        assert close(out[2:], integral, 1e-12)
        assert close(out[:2], sfc(P, gains, integral, q, w, pd)[0])
        integral = integral + e * h
    s.close()


def test_cv_smc_lyapunov_function_decreases(fmu_dir):
    """Plant = the controller's model, k above the bound: Vdot = Re(conj(sigma) sigmadot) < 0."""
    P, lam = NOMINAL, 0.05
    s = Slave(fmu_dir, "CvSmc", {"law": "simplified"}, {"lam": lam})
    for i, (q, w, pd, vd, ad) in enumerate(samples(P, 8)):
        a = arm(P, q, w)
        zd, zdd, zddd = complex(*pd), complex(*vd), complex(*ad)
        sigma = (a["z"] - zd) + lam * (a["zdot"] - zdd)
        psi = (a["zdot"] - zdd) + lam * (a["zeta"] - zddd)
        Minv = np.linalg.inv(a["M"])
        gamma = np.real(np.conj(sigma) * a["xi"]) / abs(sigma)
        drift = np.real(np.conj(sigma) * (psi - lam * a["xi"] @ Minv @ a["n"]))
        bound = drift / (lam * abs(sigma) * gamma @ Minv @ gamma)   # Vdot < 0 iff k > bound
        k = max(1.5 * bound, 0.0) + 1.0
        s.set(k=k, **inputs(q, w, pd, vd, ad))
        s.step(i * H)
        tau = np.array(s.get("tau1", "tau2"))
        qdd = Minv @ (tau - a["n"])
        sigmadot = psi + lam * a["xi"] @ qdd
        assert np.real(np.conj(sigma) * sigmadot) < 0, (i, sigma, k, bound)
    s.close()


@pytest.mark.parametrize("space", ["cartesian", "joint"])
def test_rv_smc_sigmadot_is_minus_k_sign_with_a_perfect_model(fmu_dir, space):
    P, lam, k = NOMINAL, 0.05, 25.0
    s = Slave(fmu_dir, "RvSmc", {"space": space}, {"lam": lam, "k": k})
    for i, (q, w, pd, vd, ad) in enumerate(samples(P, 9)):
        s.set(**inputs(q, w, pd, vd, ad))
        s.step(i * H)
        tau1, tau2, s1, s2 = s.get("tau1", "tau2", "sigma1", "sigma2")
        a = arm(P, q, w)
        qdd = np.linalg.solve(a["M"], np.array([tau1, tau2]) - a["n"])
        if space == "cartesian":
            pdot = a["J"] @ w
            sigmadot = (pdot - vd) + lam * (a["J"] @ qdd + a["jdw"] - ad)
        else:
            _, qdot, qddot = joint_reference(P, pd, vd, ad)
            sigmadot = (w - qdot) + lam * (qdd - qddot)
        assert np.all(np.abs(sigmadot + k * np.sign([s1, s2])) <= 1e-9), (i, sigmadot)
    s.close()

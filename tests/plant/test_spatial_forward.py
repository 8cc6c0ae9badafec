"""spatial.forward: one kinematics pass shared by every quantity a step needs.

Its frames, tool pose, Jacobian, Jdot w, G and (M, C w + G) must equal, bit for bit, what
the separate functions give when each starts from q again (tests/support/spatial_reference.py
holds them as they were before the pass was shared; spatial_dynamics.gravity and model_terms
still start from q), on seeded random states of the UR5 and of a general chain, signed zeros
and extreme angles included. The spatial laws, which read everything from one pass, must equal
their terms computed the old way, and run the forward kinematics once per call. The plant
hands its outputs' pass to the next step's first RK4 stage: its steps equal spatial.integrate's
bit for bit, with one pass fewer, also after an FMU state restore. The independent checks of these quantities (Pinocchio, finite differences) are test_spatial.py's.
"""

import math
import random

import pytest

from controller_fmus import laws_spatial as ls
from controller_fmus.pose_references import PoseReference
from plant_fmu import quaternion as qt
from plant_fmu import spatial, spatial_dynamics, ur5_model
from plant_fmu.ur5 import Ur5
from support import spatial_reference as old

QUAT_GAINS = (0.03, 400.0, 0.03, 20.0, 0.006, 0.05, 0.1)
RV_GAINS = (0.05, 0.5, 0.05, 0.5, 0.005, 0.005, 0.1)
SPECIAL = (0.0, -0.0, math.pi, -math.pi, 1e-300, -5e-324, 1e6, 2.0 ** 52)


def bits(value):
    """value's floats as float.hex strings, nested as value is: == then compares bits (signed zeros too)."""
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, int):
        return value          # a law's flags
    return tuple(bits(v) for v in value)


def general_chain(rnd):
    """A 6-joint chain with turned joint origins, random axes, inertial origins and full inertias."""
    joints, links = [], []
    for _ in range(6):
        joints.append(spatial.Joint([rnd.uniform(-0.3, 0.3) for _ in range(3)],
                                    [rnd.uniform(-math.pi, math.pi) for _ in range(3)],
                                    [rnd.uniform(-1.0, 1.0) for _ in range(3)]))
        d = [rnd.uniform(0.01, 0.2) for _ in range(3)]
        links.append(spatial.Link(rnd.uniform(0.5, 5.0), [rnd.uniform(-0.2, 0.2) for _ in range(3)],
                                  (d[0], 0.1 * d[2], -0.1 * d[1], d[1], 0.05 * d[0], d[2]),
                                  [rnd.uniform(-1.0, 1.0) for _ in range(3)]))
    return spatial.SpatialChain(joints, links, (0.01, 0.08, 0.02), (0.1, -0.2, 0.3), g=9.81, payload=0.7)


def states(rnd, count):
    """count (q, w) pairs: random ones, then some with special values among the angles and rates."""
    out = []
    for k in range(count):
        q = [rnd.uniform(-2.0 * math.pi, 2.0 * math.pi) for _ in range(6)]
        w = [rnd.uniform(-3.0, 3.0) for _ in range(6)]
        if k % 4 == 0:
            for i in rnd.sample(range(6), 3):
                q[i] = rnd.choice(SPECIAL)
                w[i] = rnd.choice(SPECIAL[:6])
        out.append((tuple(q), tuple(w)))
    return out


CHAINS = {"ur5": ur5_model.UR5, "general": general_chain(random.Random(30)),
          "ur5_payload": ur5_model.ur5(g=3.7, payload=2.5)}


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_forward_equals_the_separate_functions_bit_for_bit(name):
    chain = CHAINS[name]
    for q, w in states(random.Random(31), 500):
        data = spatial.forward(chain, q, w)
        # the dynamics first on some states: the order in which a data is asked must not matter
        if q[0] > 0.0:
            assert bits(data.model_terms()) == bits(spatial_dynamics.model_terms(chain, q, w))
        assert bits(data.frames()) == bits(old.frames(chain, q))
        assert bits((data.p, data.quat)) == bits(old.tcp_pose(chain, q))
        assert bits(data.jacobian()) == bits(old.jacobian(chain, q))
        assert bits(data.jdot_w()) == bits(old.jdot_w(chain, q, w))
        assert bits(data.gravity()) == bits(spatial_dynamics.gravity(chain, q))
        assert bits(data.model_terms()) == bits(spatial_dynamics.model_terms(chain, q, w))
        # the one-quantity functions are forward's answers
        assert bits(spatial.frames(chain, q)) == bits(old.frames(chain, q))
        assert bits(spatial.tcp_pose(chain, q)) == bits(old.tcp_pose(chain, q))
        assert bits(spatial.jacobian(chain, q)) == bits(old.jacobian(chain, q))
        assert bits(spatial.jdot_w(chain, q, w)) == bits(old.jdot_w(chain, q, w))


def test_a_data_without_rates_refuses_what_needs_them():
    data = spatial.forward(ur5_model.UR5, (0.1,) * 6)
    with pytest.raises(ValueError, match="without rates w"):
        data.jdot_w()
    with pytest.raises(ValueError, match="without rates w"):
        data.model_terms()


def _reference(rnd, chain, q):
    p, tool = old.tcp_pose(chain, q)
    vec = lambda scale: tuple(rnd.uniform(-scale, scale) for _ in range(3))
    return PoseReference(qt.add(p, vec(0.05)), vec(0.3), vec(1.0), qt.mul(qt.exp(vec(0.5)), tool), vec(0.5),
                         vec(1.0))


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_the_laws_equal_their_terms_computed_call_by_call(name):
    chain = CHAINS[name]
    rnd = random.Random(32)
    for q, w in states(random.Random(33), 150):
        if not all(abs(v) < 1e3 for v in q + w):
            continue          # a law's model at 1e6 rad: not a state a controller sees, and J may be singular
        ref = _reference(rnd, chain, q)
        for s in (None, 1.0, -1.0):
            p, tool = old.tcp_pose(chain, q)
            reach = ls.reach_flag(chain, ref.p)
            tau, s_out, diag, flags = ls.quat_smc_terms(QUAT_GAINS, p, tool, old.jacobian(chain, q),
                                                        spatial_dynamics.gravity(chain, q), w, ref, s)
            assert bits(ls.quat_smc(chain, QUAT_GAINS, q, w, ref, s)) == bits((tau, s_out, diag)) + (flags | reach,)
            mass, bias = spatial_dynamics.model_terms(chain, q, w)
            tau, s_out, diag, flags = ls.rv_smc6_terms(RV_GAINS, p, tool, old.jacobian(chain, q),
                                                       old.jdot_w(chain, q, w), mass, bias, w, ref, s)
            assert bits(ls.rv_smc6(chain, RV_GAINS, q, w, ref, s)) == bits((tau, s_out, diag)) + (flags | reach,)


def test_each_law_runs_the_forward_kinematics_once_per_call(monkeypatch):
    calls = []
    counted = lambda chain, q: calls.append(tuple(q)) or old.kinematics(chain, q)
    monkeypatch.setattr(spatial, "kinematics", counted)
    monkeypatch.setattr(spatial_dynamics, "kinematics", counted)
    q, w = (0.3, -1.2, 1.4, -1.7, -1.5708, 0.4), (0.1, -0.2, 0.1, 0.3, 0.2, -0.1)
    ref = _reference(random.Random(34), ur5_model.UR5, q)
    for law, gains in ((ls.quat_smc, QUAT_GAINS), (ls.rv_smc6, RV_GAINS)):
        del calls[:]
        law(ur5_model.UR5, gains, q, w, ref, None)
        assert calls == [q]


# --- the plant: the outputs' pass feeds the next step's first RK4 stage ----------------------------

def test_integrate_from_a_start_equals_integrate_bit_for_bit(monkeypatch):
    calls = []
    counted = lambda chain, q: calls.append(1) or old.kinematics(chain, q)
    rnd = random.Random(35)
    for name, chain in sorted(CHAINS.items()):
        for q, w in states(random.Random(36), 60):
            state = q + w
            tau = tuple(rnd.uniform(-50.0, 50.0) for _ in range(6))
            tau_d = tuple(rnd.uniform(-5.0, 5.0) for _ in range(6))
            for h, substeps in ((1e-3, 1), (3e-3, 3)):
                monkeypatch.setattr(spatial_dynamics, "kinematics", counted)
                del calls[:]
                want = spatial_dynamics.integrate(chain, state, tau, tau_d, h, 1e-3)
                assert len(calls) == 4 * substeps
                del calls[:]
                start = spatial.forward(chain, q).dynamics_terms()
                monkeypatch.setattr(spatial_dynamics, "kinematics", counted)
                got = spatial_dynamics.integrate(chain, state, tau, tau_d, h, 1e-3, start)
                assert len(calls) == 4 * substeps - 1, name
                monkeypatch.undo()
                assert bits(got[0]) == bits(want[0]) and (got[1] is None) == (want[1] is None)


def _plant(q0, w0, **parameters):
    plant = Ur5(instance_name="plant")
    for i in range(6):
        setattr(plant, "theta%d_0" % (i + 1), q0[i])
        setattr(plant, "omega%d_0" % (i + 1), w0[i])
    for name, value in parameters.items():
        setattr(plant, name, value)
    plant.setup_experiment(0.0)
    plant.enter_initialization_mode()
    plant.exit_initialization_mode()
    return plant


def test_the_plant_runs_four_kinematics_passes_a_step_and_integrates_as_before(monkeypatch):
    calls = []
    counted = lambda chain, q: calls.append(1) or old.kinematics(chain, q)
    monkeypatch.setattr(spatial, "kinematics", counted)
    monkeypatch.setattr(spatial_dynamics, "kinematics", counted)
    rnd = random.Random(37)
    q0, w0 = (0.3, -1.2, 1.4, -1.7, -1.5708, 0.4), (0.1, -0.2, 0.1, 0.3, 0.2, -0.1)
    plant = _plant(q0, w0, max_step=1e-3, b2=0.3, payload=1.5)
    chain = ur5_model.ur5(9.81, (0.0, 0.3, 0.0, 0.0, 0.0, 0.0), 1.5)
    state, h = q0 + w0, 1e-3
    for k in range(40):
        tau = tuple(rnd.uniform(-20.0, 20.0) for _ in range(6))
        for i, v in enumerate(tau, 1):
            setattr(plant, "tau%d" % i, v)
        if k == 20:
            # a restored FMU state replaces the state and the chain: the published data is not theirs
            plant._set_fmu_state(plant._get_fmu_state())
        del calls[:]
        assert plant.do_step(k * h, h) is True
        # three RK4 stages and the outputs' pass, the first stage's taken from the last outputs' pass;
        # after the restore all four stages run their own
        assert len(calls) == (5 if k == 20 else 4), k
        state, failure = spatial_dynamics.integrate(chain, state, tau, (0.0,) * 6, h, 1e-3)
        assert failure is None and bits(plant.state) == bits(state)
        assert bits((plant.x, plant.y, plant.z)) == bits(old.tcp_pose(chain, state[:6])[0])

"""The UR5 plant FMU: the 6-joint spatial arm of plant_fmu.ur5_model driven by joint torques.

The integrator's state, the FMU state and the error behaviour (a non-finite state named, the
last finite state held, validation messages at the end of initialization) are the planar
plants' (plant_base.PlantSlave); the variables are the UR5's (docs/fmus.md, "Ur5"): no masses
or lengths (the URDF's constants), gravity g along -z, viscous friction b1..b6, a payload at
the tool point, and as outputs the tool's pose and the joints' positions for drawing the arm.
The dynamics are plant_fmu.spatial.integrate's.
"""

from fmu_runtime.fmu_base import Bound, DefaultExperiment

from . import plant_base, spatial, ur5_model

N = 6
JOINTS = range(1, N + 1)
TAUS = tuple("tau%d" % i for i in JOINTS)
DISTURBANCES = tuple("tau_d%d" % i for i in JOINTS)
_EOM = "(EOM: M qdd + C w + b w + G + tau_d = tau)"


def _angle(i):
    return "angle of joint %d (%s), zero in the URDF's zero pose" % (i, ur5_model.JOINT_NAMES[i - 1])


def variables():
    """(PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES) in plant_fmu.planar.variables' form."""
    physical = (
        (("g", "m/s2", "gravitational acceleration, along -z of the base frame", 9.81, None),)
        + tuple(("b%d" % i, "N.m.s/rad", "viscous friction of joint %d" % i, 0.0, 0.0) for i in JOINTS)
        + (("payload", "kg", "payload: a point mass at the tool point (ee_link's origin), 0 = none", 0.0, 0.0),)
    )
    initial_state = (
        tuple(("theta%d_0" % i, "rad", "initial " + _angle(i), 0.0, None) for i in JOINTS)
        + tuple(("omega%d_0" % i, "rad/s", "initial rate of joint %d" % i, 0.0, None) for i in JOINTS)
    )
    inputs = (
        tuple(("tau%d" % i, "N.m", "actuator torque at joint %d" % i) for i in JOINTS)
        + tuple(("tau_d%d" % i, "N.m", "disturbance torque at joint %d %s" % (i, _EOM)) for i in JOINTS)
    )
    angles0 = tuple("theta%d_0" % i for i in JOINTS)
    base = "in the base frame (the URDF's world frame)"
    outputs = (
        tuple(("theta%d" % i, "rad", _angle(i), ("theta%d_0" % i,)) for i in JOINTS)
        + tuple(("omega%d" % i, "rad/s", "rate of joint %d" % i, ("omega%d_0" % i,)) for i in JOINTS)
        + tuple((c, "m", "tool point (ee_link's origin), %s %s" % (c, base), angles0) for c in "xyz")
        + tuple(("q%s" % c, "1", "tool frame orientation, unit quaternion (w, x, y, z) %s, component %s; "
                 "continuous in time, its sign not forced" % (base, c), angles0) for c in "wxyz")
        + tuple(("joint%d_%s" % (i, c), "m", "origin of joint %d's frame, %s %s" % (i, c, base), angles0[:i - 1])
                for i in JOINTS for c in "xyz")
    )
    state_names = tuple("theta%d" % i for i in JOINTS) + tuple("omega%d" % i for i in JOINTS)
    return physical, initial_state, inputs, outputs, state_names


class Ur5(plant_base.PlantSlave):
    """UR5 6-joint arm (example-robot-data's URDF), FMI 2.0 co-simulation.

    Each doStep(t, h) integrates the equations of motion over [t, t + h]
    with the inputs held, in ceil(h / max_step) equal classical RK4
    substeps (spatial.integrate). Outputs are valid from initialization on.
    """

    description = ("UR5 6-joint arm (URDF of example-robot-data 6.0.0, gravity along -z): "
                   "M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau; each doStep "
                   "integrates over the step with inputs held in ceil(h/max_step) RK4 substeps")
    # docs/performance.md, "The UR5 plant": the largest measured max_step whose joint and tool
    # errors stay under 1e-6 rad and 1e-6 m; the default experiment steps at it
    MAX_STEP = 2e-3
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=MAX_STEP)

    N = N
    PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES = variables()
    BOUNDS = {"payload": Bound(message="%s = %r: a payload must not be negative")}

    def rebuild(self):
        self.chain = ur5_model.ur5(self.g, tuple(getattr(self, "b%d" % i) for i in JOINTS), self.payload)

    def _publish(self):
        state = self.state
        (self.theta1, self.theta2, self.theta3, self.theta4, self.theta5, self.theta6,
         self.omega1, self.omega2, self.omega3, self.omega4, self.omega5, self.omega6) = state
        data = spatial.forward(self.chain, state[:N])
        # the next step's first RK4 stage is at this state: integrate takes its dynamics from this data
        self._published = (state, data)
        frames = data.frames()
        (self.x, self.y, self.z), (self.qw, self.qx, self.qy, self.qz) = frames[N]
        for i, (origin, _) in enumerate(frames[:N], 1):
            setattr(self, "joint%d_x" % i, origin[0])
            setattr(self, "joint%d_y" % i, origin[1])
            setattr(self, "joint%d_z" % i, origin[2])

    def integrate(self, h):
        state, data = self._published
        # the published data is the state's only while neither the state (a tuple: replaced, never
        # changed, also by an FMU state restore) nor the chain (rebuild) has been replaced since
        start = data.dynamics_terms() if state is self.state and data.chain is self.chain else None
        return spatial.integrate(self.chain, self.state, [getattr(self, n) for n in TAUS],
                                 [getattr(self, n) for n in DISTURBANCES], h, self.max_step, start)

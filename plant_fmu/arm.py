"""The arm plant FMU of any chain table: a serial arm driven by joint torques (or forces).

One class per table, made by plant_class(table, identifier): the variables are the Ur5's
(plant_fmu.ur5, docs/fmus.md, "Arm FMUs") for the table's n joints, with the units of each
joint's type (a revolute joint's rad, rad/s, N.m, N.m.s/rad; a prismatic one's m, m/s, N,
N.s/m) and its name from the table in the descriptions. The integrator's state, the FMU state
and the error behaviour are plant_base.PlantSlave's; the dynamics are plant_fmu.spatial.integrate's
on chain_table.chain(table, g, b, payload), as the Ur5's on ur5_model.ur5: the plant built from the
UR5's table steps bit for bit as Ur5 does. An arm FMU's stub calls shipped_class, which reads the
table the build shipped (plant_fmu.arm_table).
"""

from fmu_runtime.fmu_base import Bound, DefaultExperiment

from . import arm_table, chain_table, plant_base, spatial
from .ur5 import Ur5

__all__ = ["UNITS", "joint_units", "variables", "ArmPlantSlave", "plant_class", "shipped_class"]

# per joint type: (position, rate, effort, viscous friction) units
UNITS = {False: ("rad", "rad/s", "N.m", "N.m.s/rad"), True: ("m", "m/s", "N", "N.s/m")}
_EOM = "(EOM: M qdd + C w + b w + G + tau_d = tau)"


def joint_units(table):
    """Per joint, (position, rate, effort, friction) units of its type."""
    return tuple(UNITS[p] for p in chain_table.is_prismatic(table))


def variables(table):
    """(PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES) of the table's arm, in
    plant_fmu.ur5.variables' form (the same names, for n joints)."""
    names = chain_table.joint_names(table)
    units = joint_units(table)
    prismatic = chain_table.is_prismatic(table)
    joints = range(1, len(names) + 1)

    def position(i):
        if prismatic[i - 1]:
            return "position of joint %d (%s) along its axis, zero in the table's zero pose" % (i, names[i - 1])
        return "angle of joint %d (%s), zero in the table's zero pose" % (i, names[i - 1])

    def effort(i):
        return "force" if prismatic[i - 1] else "torque"

    tool = table["tool"]["name"]
    physical = (
        (("g", "m/s2", "gravitational acceleration, along -z of the base frame", 9.81, None),)
        + tuple(("b%d" % i, units[i - 1][3], "viscous friction of joint %d (%s)" % (i, names[i - 1]), 0.0, 0.0)
                for i in joints)
        + (("payload", "kg", "payload: a point mass at the tool point (%s's origin), 0 = none" % tool, 0.0, 0.0),)
    )
    initial_state = (
        tuple(("theta%d_0" % i, units[i - 1][0], "initial " + position(i), 0.0, None) for i in joints)
        + tuple(("omega%d_0" % i, units[i - 1][1], "initial rate of joint %d (%s)" % (i, names[i - 1]), 0.0, None)
                for i in joints)
    )
    inputs = (
        tuple(("tau%d" % i, units[i - 1][2], "actuator %s at joint %d (%s)" % (effort(i), i, names[i - 1]))
              for i in joints)
        + tuple(("tau_d%d" % i, units[i - 1][2], "disturbance %s at joint %d (%s) %s"
                 % (effort(i), i, names[i - 1], _EOM)) for i in joints)
    )
    positions0 = tuple("theta%d_0" % i for i in joints)
    base = "in the base frame (%s's frame)" % table["base"]
    outputs = (
        tuple(("theta%d" % i, units[i - 1][0], position(i), ("theta%d_0" % i,)) for i in joints)
        + tuple(("omega%d" % i, units[i - 1][1], "rate of joint %d (%s)" % (i, names[i - 1]), ("omega%d_0" % i,))
                for i in joints)
        + tuple((c, "m", "tool point (%s's origin), %s %s" % (tool, c, base), positions0) for c in "xyz")
        + tuple(("q%s" % c, "1", "tool frame orientation, unit quaternion (w, x, y, z) %s, component %s; "
                 "continuous in time, its sign not forced" % (base, c), positions0) for c in "wxyz")
        + tuple(("joint%d_%s" % (i, c), "m", "origin of joint %d's frame (%s), %s %s" % (i, names[i - 1], c, base),
                 positions0[:i - 1]) for i in joints for c in "xyz")
    )
    state_names = tuple("theta%d" % i for i in joints) + tuple("omega%d" % i for i in joints)
    return physical, initial_state, inputs, outputs, state_names


class ArmPlantSlave(plant_base.PlantSlave):
    """Base of the arm plants: a class per table (plant_class) sets TABLE, N and the tables.

    Each doStep(t, h) integrates the equations of motion over [t, t + h] with the inputs held,
    in ceil(h / max_step) equal classical RK4 substeps (spatial.integrate), as Ur5's.
    """

    # the Ur5's: an arm of a table has no measured step of its own (docs/performance.md, "The UR5 plant")
    MAX_STEP = Ur5.MAX_STEP
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=MAX_STEP)
    TABLE = None

    def __init__(self, **kwargs):
        self._friction_names = tuple("b%d" % i for i in range(1, self.N + 1))
        self._tau_names = tuple("tau%d" % i for i in range(1, self.N + 1))
        self._disturbance_names = tuple("tau_d%d" % i for i in range(1, self.N + 1))
        self._position_names = self.STATE_NAMES[:self.N]
        self._rate_names = self.STATE_NAMES[self.N:]
        self._origin_names = tuple(tuple("joint%d_%s" % (i, c) for c in "xyz") for i in range(1, self.N + 1))
        super().__init__(**kwargs)

    def rebuild(self):
        self.chain = chain_table.chain(self.TABLE, self.g, tuple(getattr(self, n) for n in self._friction_names),
                                       self.payload)

    def _publish(self):
        state = self.state
        n = self.N
        for name, value in zip(self.STATE_NAMES, state):
            setattr(self, name, value)
        data = spatial.forward(self.chain, state[:n])
        # the next step's first RK4 stage is at this state: integrate takes its dynamics from this data
        self._published = (state, data)
        frames = data.frames()
        (self.x, self.y, self.z), (self.qw, self.qx, self.qy, self.qz) = frames[n]
        for names, (origin, _) in zip(self._origin_names, frames[:n]):
            for name, value in zip(names, origin):
                setattr(self, name, value)

    def integrate(self, h):
        state, data = self._published
        # the published data is the state's only while neither the state (a tuple: replaced, never
        # changed, also by an FMU state restore) nor the chain (rebuild) has been replaced since
        start = data.dynamics_terms() if state is self.state and data.chain is self.chain else None
        return spatial.integrate(self.chain, self.state, [getattr(self, n) for n in self._tau_names],
                                 [getattr(self, n) for n in self._disturbance_names], h, self.max_step, start)


def plant_class(table, identifier):
    """The plant FMU class of the chain table `table` (checked), named `identifier`."""
    chain_table.check(table)
    n = len(table["joints"])
    physical, initial_state, inputs, outputs, state_names = variables(table)
    kinds = sorted(set(j["type"] for j in table["joints"]))
    description = ("%s: %d-joint serial arm of the chain table %s (%s joints; from %s), gravity along -z: "
                   "M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau; each doStep integrates over the "
                   "step with inputs held in ceil(h/max_step) RK4 substeps"
                   % (identifier, n, table["name"], ", ".join(kinds), table["source"]))
    return type(identifier, (ArmPlantSlave,), {
        "__doc__": "%s, %d joints, FMI co-simulation (plant_fmu.arm)." % (table["name"], n),
        "__module__": __name__,
        "description": description,
        "TABLE": table,
        "N": n,
        "PHYSICAL": physical, "INITIAL_STATE": initial_state, "INPUTS": inputs, "OUTPUTS": outputs,
        "STATE_NAMES": state_names,
        # friction bounds for every joint (plant_base.FRICTION covers b1..b9 only)
        "BOUNDS": {"payload": Bound(message="%s = %r: a payload must not be negative"),
                   **{"b%d" % i: Bound(message="%s = %r: friction must not be negative") for i in range(1, n + 1)}},
    })


def shipped_class(identifier):
    """The plant class of the table this FMU ships (an arm FMU's stub calls it)."""
    return plant_class(arm_table.shipped(), identifier)

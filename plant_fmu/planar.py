"""The variables of an n-link planar arm's FMUs: the joint angles' conventions, the plant's
tables and how their bounds are checked.

Plain tables, no model: the planar plants (plant_fmu.manipulator, manipulator3) declare them,
and the controllers' own tables (controller_fmus.planar_base.variables) describe their
inputs by the same conventions (theta1 from +x, theta_k relative to link k-1; docs/models.md,
"The 2-link arm").
"""

from fmu_runtime.fmu_base import Bound

_EOM = "(EOM: M qdd + C w + b w + G + tau_d = tau)"


def angle_origin(joint):
    """What a planar arm's joint `joint`'s angle (1-based) is measured from, for variable descriptions."""
    return "from +x" if joint == 1 else "relative to link %d" % (joint - 1)


def variables(n, masses, lengths):
    """(PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES) of an n-link plant with nominal masses [kg]
    and lengths [m].

    PHYSICAL, INITIAL_STATE: (name, unit, description, start, physical minimum; FMI's min is
    inclusive: a zero mass or length passes it and is refused, `bounds(n)`); INPUTS: (name, unit,
    description); OUTPUTS: (name, unit, description, what its initial value depends on).
    """
    joints = range(1, n + 1)
    physical = (
        tuple(("m%d" % i, "kg", "mass of link %d (uniform bar), > 0" % i, masses[i - 1], 0.0) for i in joints)
        + tuple(("l%d" % i, "m", "length of link %d, > 0" % i, lengths[i - 1], 0.0) for i in joints)
        + (("g", "m/s2", "gravitational acceleration, along -y", 9.81, None),)
        + tuple(("b%d" % i, "N.m.s/rad", "viscous friction of joint %d" % i, 0.0, 0.0) for i in joints)
    )
    initial_state = (
        tuple(("theta%d_0" % i, "rad", "initial angle of joint %d, %s" % (i, angle_origin(i)), 0.0, None)
              for i in joints)
        + tuple(("omega%d_0" % i, "rad/s", "initial rate of joint %d" % i, 0.0, None) for i in joints)
    )
    inputs = (
        tuple(("tau%d" % i, "N.m", "actuator torque at joint %d" % i) for i in joints)
        + tuple(("tau_d%d" % i, "N.m", "disturbance torque at joint %d %s" % (i, _EOM)) for i in joints)
    )
    state_names = tuple("theta%d" % i for i in joints) + tuple("omega%d" % i for i in joints)
    tcp_depends = tuple("l%d" % i for i in joints) + tuple("theta%d_0" % i for i in joints)
    outputs = (
        tuple(("theta%d" % i, "rad", "angle of joint %d, %s" % (i, angle_origin(i)), ("theta%d_0" % i,))
              for i in joints)
        + tuple(("omega%d" % i, "rad/s", "rate of joint %d" % i, ("omega%d_0" % i,)) for i in joints)
        + (("x", "m", "TCP position, x", tcp_depends),
           ("y", "m", "TCP position, y", tcp_depends))
    )
    return physical, initial_state, inputs, outputs, state_names


def bounds(n):
    """How the bounds of an n-link plant's masses and lengths are checked: each declared with
    minimum 0, each must be positive (a friction's bound is every plant's, plant_base.FRICTION)."""
    positive = Bound(strict=True, message="%s = %r: a mass or length must be positive")
    return {"%s%d" % (c, i): positive for c in "ml" for i in range(1, n + 1)}

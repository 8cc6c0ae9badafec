"""Sample 2-link arms for the physics tests: the nominal parameters, random parameters and random states."""

import math

NOMINAL = dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81)


def random_params(rng, g=None, friction=False):
    """Random physical parameters (masses, lengths of either order, gravity)."""
    values = dict(m1=rng.uniform(0.3, 3.0), m2=rng.uniform(0.3, 3.0),
                  l1=rng.uniform(0.05, 0.5), l2=rng.uniform(0.05, 0.5),
                  g=rng.uniform(0.0, 20.0) if g is None else g)
    if friction:
        values.update(b1=rng.uniform(0.0, 0.5), b2=rng.uniform(0.0, 0.5))
    return values


def random_state(rng, wmax=5.0):
    """Random joint angles [rad] in (-pi, pi) and rates [rad/s] in (-wmax, wmax): (theta1, theta2, omega1, omega2)."""
    return (rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi),
            rng.uniform(-wmax, wmax), rng.uniform(-wmax, wmax))

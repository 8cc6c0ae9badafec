"""What every control law shares, planar or spatial: the guard flags, the Jacobian's guard
threshold and the sign with its boundary layer (docs/models.md, The 2-link controllers: Guards).

Its own module so that a controller ships the laws it runs and no other (the spatial ones
no 2-link law).
"""

__all__ = ["GUARD_JACOBIAN", "GUARD_REACH", "RHO_MIN", "sgn"]

GUARD_JACOBIAN = 1   # damped least squares replaced J^-1
GUARD_REACH = 2      # reference outside the reachable annulus: IK argument clamped

# Inverse condition number 1/cond(J) below which J^-1 is damped. With 0.01 the
# inverse's gain never exceeds 1 / (0.01 s_max), about 280 rad/m for the
# thesis's arm, and the guard is idle at every reference pose of the study
# (the tracking reference's closest approach to the rim, r = 0.29 m, has
# theta2 = 0.55 rad; the guard starts below 0.065 rad).
RHO_MIN = 1e-2


def sgn(v, eps):
    """sign(v) with sign(0) = 0; with a boundary layer eps > 0: clip(v / eps, -1, 1).

    # docs/models.md, The 2-link controllers: sgn, per component; boundary layer clip(v / eps, -1, 1)
    """
    if eps > 0.0:
        v = v / eps
        return 1.0 if v > 1.0 else (-1.0 if v < -1.0 else v)
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)

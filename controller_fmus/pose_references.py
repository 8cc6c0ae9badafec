"""Tool pose references in plain Python: p_d(t), q_d(t) and their rates.

The spatial controllers' (QuatSmc, RvSmc6) reference inputs, SPATIAL_SIGNALS:
the tool point's position, velocity and acceleration in the base frame and the
tool frame's orientation (a unit quaternion (w, x, y, z)), angular velocity
and angular acceleration, both in the base frame (docs/models.md, "The
quaternion CV-SMC").
"""

__all__ = ["SPATIAL_SIGNALS"]

# The pose reference signals: the spatial controllers' inputs, in this order.
SPATIAL_SIGNALS = (
    ("x_ref", "m", "reference tool position, x (base frame)"),
    ("y_ref", "m", "reference tool position, y (base frame)"),
    ("z_ref", "m", "reference tool position, z (base frame)"),
    ("vx_ref", "m/s", "reference tool velocity, x (base frame)"),
    ("vy_ref", "m/s", "reference tool velocity, y (base frame)"),
    ("vz_ref", "m/s", "reference tool velocity, z (base frame)"),
    ("ax_ref", "m/s2", "reference tool acceleration, x (base frame)"),
    ("ay_ref", "m/s2", "reference tool acceleration, y (base frame)"),
    ("az_ref", "m/s2", "reference tool acceleration, z (base frame)"),
    ("qw_ref", None, "reference tool orientation, unit quaternion, scalar part"),
    ("qx_ref", None, "reference tool orientation, unit quaternion, x part"),
    ("qy_ref", None, "reference tool orientation, unit quaternion, y part"),
    ("qz_ref", None, "reference tool orientation, unit quaternion, z part"),
    ("wx_ref", "rad/s", "reference tool angular velocity, x (base frame)"),
    ("wy_ref", "rad/s", "reference tool angular velocity, y (base frame)"),
    ("wz_ref", "rad/s", "reference tool angular velocity, z (base frame)"),
    ("awx_ref", "rad/s2", "reference tool angular acceleration, x (base frame)"),
    ("awy_ref", "rad/s2", "reference tool angular acceleration, y (base frame)"),
    ("awz_ref", "rad/s2", "reference tool angular acceleration, z (base frame)"),
)

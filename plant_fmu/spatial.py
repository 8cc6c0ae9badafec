"""The spatial serial chain of revolute joints: kinematics and dynamics, the public API.

Plain Python (tuples of floats, plant_fmu.quaternion) because it runs inside the
Ur5 plant FMU and the spatial controllers. The equations are docs/models.md's,
"The spatial chain". The chain's description and forward kinematics are
plant_fmu.spatial_chain's, the dynamics (RNEA, CRBA, Cholesky, RK4)
plant_fmu.spatial_dynamics'; this module gathers them and adds the tool's
kinematics. Every quantity is in the base frame (the URDF's root frame,
gravity along -z): a link's orientation is the unit quaternion
q_0k = q_1 x ... x q_k, each factor the joint's fixed origin rotation times its
turn. Jacobian rows 0-2: the tool point's linear velocity, rows 3-5: the tool
frame's angular velocity; columns = joints.

Units: angles rad, rates rad/s, lengths m, masses kg, inertias kg.m^2, torques N.m.
"""

from . import quaternion as qt
from .spatial_chain import Joint, Link, SpatialChain, kinematics, tool
from .spatial_dynamics import (bias, energy, forward_dynamics, gravity, integrate, inverse_dynamics,
                               mass_matrix, model_terms, solve)

__all__ = [
    "Joint", "Link", "SpatialChain", "frames", "tcp_pose", "jacobian", "jdot_w", "kinematics",
    "mass_matrix", "bias", "gravity", "inverse_dynamics", "forward_dynamics", "model_terms", "integrate",
    "solve", "energy",
]


def frames(chain, q):
    """Per joint k, (origin [m], q_0k) of its frame (after its turn) in the base frame, then the tool's."""
    quats, mats, origins, _ = kinematics(chain, q)
    return tuple(zip(origins, quats)) + (tool(chain, quats, mats, origins),)


def tcp_pose(chain, q):
    """(p, quat): the tool point [m] and the tool frame's unit quaternion in the base frame."""
    quats, mats, origins, _ = kinematics(chain, q)
    return tool(chain, quats, mats, origins)


def jacobian(chain, q):
    """The geometric Jacobian, 6 x n rows: rows 0-2 the tool point's velocity [m/rad], rows 3-5 the
    tool frame's angular velocity [1], both in the base frame.

    # docs/models.md, "The spatial chain": J_k = (z_k x (p - o_k), z_k)
    """
    quats, mats, origins, axes = kinematics(chain, q)
    p = tool(chain, quats, mats, origins)[0]
    cols = [qt.cross(z, qt.sub(p, o)) + z for o, z in zip(origins, axes)]
    return tuple(tuple(col[i] for col in cols) for i in range(6))


def jdot_w(chain, q, w):
    """Jdot(q, w) w [m/s^2, rad/s^2]: the tool point's and frame's acceleration at qdd = 0, g = 0.

    # docs/models.md, "The spatial chain": a_p = A_v + A_w x p + omega x v_p from the spatial
    #   velocity-product acceleration A = sum_k V_k x S_k w_k
    """
    quats, mats, origins, axes = kinematics(chain, q)
    p = tool(chain, quats, mats, origins)[0]
    om, v = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    aw, av = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for o, z, wk in zip(origins, axes, w):
        sv = qt.cross(o, z)
        # A += V x S w, with V the velocity of link k-1 (S x S = 0)
        aw = qt.add(aw, qt.scale(wk, qt.cross(om, z)))
        av = qt.add(av, qt.scale(wk, qt.add(qt.cross(om, sv), qt.cross(v, z))))
        om, v = qt.add(om, qt.scale(wk, z)), qt.add(v, qt.scale(wk, sv))
    vp = qt.add(v, qt.cross(om, p))
    return qt.add(qt.add(av, qt.cross(aw, p)), qt.cross(om, vp)) + aw

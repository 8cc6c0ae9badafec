"""The spatial chain's kinematics as one function per quantity, each starting from q again: the
code plant_fmu.spatial had before its KinematicsData shared one pass, kept here as the reference
that spatial.forward's results must equal bit for bit (tests/plant/test_spatial_forward.py).
"""

from plant_fmu import quaternion as qt
from plant_fmu.spatial_chain import kinematics, tool

__all__ = ["frames", "tcp_pose", "jacobian", "jdot_w"]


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

"""The spatial serial chain of revolute and prismatic joints: kinematics and dynamics, the public API.

Plain Python (tuples of floats, plant_fmu.quaternion) because it runs inside the
Ur5 plant FMU and the spatial controllers. The equations are docs/models.md's,
"The spatial chain". The chain's description and forward kinematics are
plant_fmu.spatial_chain's, the dynamics (RNEA, CRBA, Cholesky, RK4)
plant_fmu.spatial_dynamics'; this module gathers them and adds the tool's
kinematics. As Pinocchio separates a model from its data, `forward(chain, q, w)`
makes one KinematicsData: a single forward-kinematics pass at q, from which the
frames, the Jacobian, Jdot w and the dynamics' terms are computed, each at most
once, when first asked for. A controller step asks one data for everything it
needs (one kinematics pass a step); `frames`, `tcp_pose`, `jacobian` and `jdot_w`
are that data's answers for callers that need one of them. Every quantity is in the base frame (the URDF's root frame,
gravity along -z): a link's orientation is the unit quaternion
q_0k = q_1 x ... x q_k, each factor the joint's fixed origin rotation times its
turn. Jacobian rows 0-2: the tool point's linear velocity, rows 3-5: the tool
frame's angular velocity; columns = joints.

Units: angles rad, rates rad/s, lengths m, masses kg, inertias kg.m^2, torques N.m (a prismatic
joint's position m, rate m/s, force N).
"""

from . import quaternion as qt
from . import spatial_dynamics
from .spatial_chain import Joint, Link, SpatialChain, kinematics, tool
from .spatial_dynamics import (bias, energy, forward_dynamics, gravity, integrate, inverse_dynamics,
                               mass_matrix, model_terms, solve)

__all__ = [
    "Joint", "Link", "SpatialChain", "KinematicsData", "forward", "frames", "tcp_pose", "jacobian", "jdot_w",
    "kinematics", "mass_matrix", "bias", "gravity", "inverse_dynamics", "forward_dynamics", "model_terms",
    "integrate", "solve", "energy",
]


class KinematicsData:
    """The chain's kinematics at joint angles q [rad] (and rates w [rad/s], None if not known).

    Attributes from the one kinematics pass: quats, mats, origins, axes (spatial_chain.kinematics),
    p [m] and quat, the tool's pose. Methods compute the rest from them the first time they are
    called and keep it: jacobian(), jdot_w() (needs w), frames(), and the dynamics' terms
    dynamics_terms(), gravity() and model_terms() (needs w). Every result equals the one-call function's
    (spatial.jacobian, spatial_dynamics.gravity, ...) bit for bit: the same operations on the same
    values, in the same order.
    """

    __slots__ = ("chain", "q", "w", "quats", "mats", "origins", "axes", "p", "quat",
                 "_jacobian", "_jdot_w", "_terms")

    def __init__(self, chain, q, w=None):
        self.chain, self.q, self.w = chain, q, w
        self.quats, self.mats, self.origins, self.axes = kinematics(chain, q)
        self.p, self.quat = tool(chain, self.quats, self.mats, self.origins)
        self._jacobian = self._jdot_w = self._terms = None

    def frames(self):
        """Per joint k, (origin [m], q_0k) of its frame (after its turn) in the base frame, then the tool's."""
        return tuple(zip(self.origins, self.quats)) + ((self.p, self.quat),)

    def jacobian(self):
        """The geometric Jacobian, 6 x n rows: rows 0-2 the tool point's velocity [m/rad], rows 3-5 the
        tool frame's angular velocity [1], both in the base frame.

        # docs/models.md, "The spatial chain": J_k = (z_k x (p - o_k), z_k), a prismatic joint's
        #   J_k = (z_k, 0)
        """
        if self._jacobian is None:
            p = self.p
            if self.chain.any_prismatic:
                cols = [z + (0.0, 0.0, 0.0) if slides else qt.cross(z, qt.sub(p, o)) + z
                        for o, z, slides in zip(self.origins, self.axes, self.chain.prismatic)]
            else:
                cols = [qt.cross(z, qt.sub(p, o)) + z for o, z in zip(self.origins, self.axes)]
            self._jacobian = tuple(tuple(col[i] for col in cols) for i in range(6))
        return self._jacobian

    def jdot_w(self):
        """Jdot(q, w) w [m/s^2, rad/s^2]: the tool point's and frame's acceleration at qdd = 0, g = 0.

        # docs/models.md, "The spatial chain": a_p = A_v + A_w x p + omega x v_p from the spatial
        #   velocity-product acceleration A = sum_k V_k x S_k w_k; a prismatic joint's S_k = (0, z_k)
        """
        if self._jdot_w is None:
            if self.w is None:
                raise ValueError("KinematicsData.jdot_w: the data was made without rates w")
            p = self.p
            om, v = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            aw, av = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            slides = self.chain.prismatic
            for k, (o, z, wk) in enumerate(zip(self.origins, self.axes, self.w)):
                if slides[k]:
                    # V x (0, z) w = (0, omega x z) w; the slide adds z w to the linear part only
                    av = qt.add(av, qt.scale(wk, qt.cross(om, z)))
                    v = qt.add(v, qt.scale(wk, z))
                    continue
                sv = qt.cross(o, z)
                # A += V x S w, with V the velocity of link k-1 (S x S = 0)
                aw = qt.add(aw, qt.scale(wk, qt.cross(om, z)))
                av = qt.add(av, qt.scale(wk, qt.add(qt.cross(om, sv), qt.cross(v, z))))
                om, v = qt.add(om, qt.scale(wk, z)), qt.add(v, qt.scale(wk, sv))
            vp = qt.add(v, qt.cross(om, p))
            self._jdot_w = qt.add(qt.add(av, qt.cross(aw, p)), qt.cross(om, vp)) + aw
        return self._jdot_w

    def dynamics_terms(self):
        """spatial_dynamics.setup's (bodies, subspaces) at q: the bodies' spatial inertias and the
        joints' subspaces, shared by gravity(), model_terms() and the plant's next first RK4 stage."""
        if self._terms is None:
            self._terms = spatial_dynamics.setup(self.chain, self.mats, self.origins, self.axes)
        return self._terms

    def gravity(self):
        """G(q) [N.m] of the chain (spatial_dynamics.gravity)."""
        return spatial_dynamics.gravity_of(self.chain, self.dynamics_terms())

    def model_terms(self):
        """(M(q) [kg.m^2] as n rows, C(q, w) w + G(q) [N.m]) of the chain (spatial_dynamics.model_terms)."""
        if self.w is None:
            raise ValueError("KinematicsData.model_terms: the data was made without rates w")
        return spatial_dynamics.model_terms_of(self.chain, self.dynamics_terms(), self.w)


def forward(chain, q, w=None):
    """The kinematics of the chain at joint angles q [rad] and rates w [rad/s]: one KinematicsData.

    # docs/models.md, "The spatial chain": kinematics, one pass from which the laws read
    """
    return KinematicsData(chain, q, w)


def frames(chain, q):
    """Per joint k, (origin [m], q_0k) of its frame (after its turn) in the base frame, then the tool's."""
    return forward(chain, q).frames()


def tcp_pose(chain, q):
    """(p, quat): the tool point [m] and the tool frame's unit quaternion in the base frame."""
    data = forward(chain, q)
    return data.p, data.quat


def jacobian(chain, q):
    """The geometric Jacobian at q (KinematicsData.jacobian)."""
    return forward(chain, q).jacobian()


def jdot_w(chain, q, w):
    """Jdot(q, w) w [m/s^2, rad/s^2] at q, w (KinematicsData.jdot_w)."""
    return forward(chain, q, w).jdot_w()

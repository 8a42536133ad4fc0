"""A user's controller, outside the package: per-joint PD with acceleration feedforward.

    τ_i = N_i (q̈_d,i − kp_i e_i − kd_i ė_i)

Use it as ``controller.kind: pd_joint`` after ``aofstsm.family.register("controller",
"pd_joint", "pd_joint")``, or by its module path (``controller.kind: pd_joint`` needs the
registration; ``user_members.pd_joint`` does not), with ``controller.params.kp`` etc.
"""

from numba import njit

from aofstsm.family import Param

PARAMS = (
    Param("kp", 400.0, low=0.0, doc="proportional gain [1/s²]"),
    Param("kd", 40.0, low=0.0, doc="derivative gain [1/s]"),
    Param("N", 1.0, low=0.0, doc="τ = N u"),
)
STATE = ()  # no per-joint state
MEMORY = ()  # no fractional memory


@njit(cache=True)
def init(p, state):
    pass


@njit(inline="always", cache=True)
def step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h):
    s = edot + (p[0] / p[1]) * e  # reported as the "sliding variable" s
    return p[2] * (qd_ddot - p[0] * e - p[1] * edot), s

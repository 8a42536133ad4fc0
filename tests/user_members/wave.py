"""A user's trajectory, outside the package: q_d,i = offset_i + A_i sin(ω t) on every joint."""

import math

from numba import njit

from aofstsm.family import Param

JOINTS = 0  # any number of joints
PARAMS = (
    Param("offset", 0.0, doc="[rad]"),
    Param("amplitude", 0.2, doc="[rad]"),
    Param("omega", 2.0, low=0.0, per_joint=False, doc="[rad/s]"),
)


@njit(cache=True)
def desired(t, params, qd, qd_dot, qd_ddot):
    for i in range(qd.shape[0]):
        a = params[i, 1]
        w = params[i, 2]
        s = math.sin(w * t)
        qd[i] = params[i, 0] + a * s
        qd_dot[i] = a * w * math.cos(w * t)
        qd_ddot[i] = -a * w * w * s

"""The paper's 2-joint desired trajectory (model §1). A trajectory member (:mod:`aofstsm.family`).

q_d = [0.5 sin 3t + 0.05 sin 6t, −0.2 cos 3t − 0.04 sin 6t − 0.2 cos 6t + 0.4]; no parameters.
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm._jit import njit

JOINTS = 2


def pack(trajectory, n):
    """No parameters: a (n, 1) block of zeros."""
    return np.zeros((n, 1))


@njit(inline="always")
def desired(t, params, qd, qd_dot, qd_ddot):
    s3 = math.sin(3.0 * t)
    c3 = math.cos(3.0 * t)
    s6 = math.sin(6.0 * t)
    c6 = math.cos(6.0 * t)
    qd[0] = 0.5 * s3 + 0.05 * s6
    qd_dot[0] = 1.5 * c3 + 0.3 * c6
    qd_ddot[0] = -4.5 * s3 - 1.8 * s6
    qd[1] = -0.2 * c3 - 0.04 * s6 - 0.2 * c6 + 0.4
    qd_dot[1] = 0.6 * s3 - 0.24 * c6 + 1.2 * s6
    qd_ddot[1] = 1.8 * c3 + 1.44 * s6 + 7.2 * c6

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
    """q_d, q̇_d, q̈_d at t (model §1) from one sine and cosine of 3t (one ``sincos`` call).

    The 6t terms by the double-angle identities: sin 6t = 2 s3 c3 (the doubling is exact) and
    cos 6t = (c3 − s3)(c3 + s3). Near a zero of cos 6t the vanishing factor is a difference of
    nearly equal numbers, exact (Sterbenz), so only the roundings of s3 and c3 remain; 1 − 2 s3²
    and 2 c3² − 1 add that of the square there. 6.0 * t is exactly 2 (3.0 * t) in floating
    point, so the identities evaluate the argument sin(6.0 * t) would: both agree with it to a
    few ulp of 1 (tests/test_trig_identities.py).
    """
    s3 = math.sin(3.0 * t)
    c3 = math.cos(3.0 * t)
    s6 = 2.0 * s3 * c3
    c6 = (c3 - s3) * (c3 + s3)
    qd[0] = 0.5 * s3 + 0.05 * s6
    qd_dot[0] = 1.5 * c3 + 0.3 * c6
    qd_ddot[0] = -4.5 * s3 - 1.8 * s6
    qd[1] = -0.2 * c3 - 0.04 * s6 - 0.2 * c6 + 0.4
    qd_dot[1] = 0.6 * s3 - 0.24 * c6 + 1.2 * s6
    qd_ddot[1] = 1.8 * c3 + 1.44 * s6 + 7.2 * c6

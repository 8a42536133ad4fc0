"""Desired joint trajectories with closed-form derivatives (SPEC §1).

Kinds (``TRAJECTORY_KINDS``):

- ``paper`` (2 joints): q_d = [0.5 sin 3t + 0.05 sin 6t,
  −0.2 cos 3t − 0.04 sin 6t − 0.2 cos 6t + 0.4].
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm._jit import njit

TRAJECTORY_KINDS = {"paper": 0}
PAPER = 0
#: Number of joints each kind is defined for (0 = any).
TRAJECTORY_JOINTS = {"paper": 2}


@njit(inline="always")
def desired(kind, t, qd, qd_dot, qd_ddot):
    """Write q_d(t), q̇_d(t), q̈_d(t) into the three (n,) arrays."""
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


def desired_trajectory(t, kind="paper"):
    """q_d, q̇_d, q̈_d at the times ``t`` (array-level helper); each of shape (len(t), n)."""
    if kind not in TRAJECTORY_KINDS:
        raise ValueError(
            f"trajectory kind = {kind!r} is not allowed: one of {sorted(TRAJECTORY_KINDS)}"
        )
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    n = TRAJECTORY_JOINTS[kind]
    out = np.empty((3, t.size, n))
    for k in range(t.size):
        desired(TRAJECTORY_KINDS[kind], t[k], out[0, k], out[1, k], out[2, k])
    return out[0], out[1], out[2]

"""Minimum-jerk point to point (any n; Flash & Hogan 1985). A trajectory member
(:mod:`aofstsm.family`).

From q_start to q_goal over [t_start, t_start + T_m]: q_d = q_s + (q_g − q_s)(10 τ³ − 15 τ⁴ +
6 τ⁵), τ = (t − t_start)/T_m clamped to [0, 1]; velocity and acceleration are zero at both
ends. Block ``[q_start_i, q_goal_i, t_start, T_m]`` (K = 4).
"""

from __future__ import annotations

import numpy as np

from aofstsm._jit import njit

JOINTS = 0


def rows(n, start, goal, t_start, duration):
    """The (n, 4) block: per joint q_start, q_goal, t_start, duration."""
    out = np.empty((n, 4))
    out[:, 0] = start
    out[:, 1] = goal
    out[:, 2] = t_start
    out[:, 3] = duration
    return out


def pack(trajectory, n):
    from aofstsm import values as cfg

    return rows(
        n,
        cfg._per_joint("trajectory.start", trajectory.start, n),
        cfg._per_joint("trajectory.goal", trajectory.goal, n),
        trajectory.t_start,
        trajectory.duration,
    )


@njit
def desired(t, params, qd, qd_dot, qd_ddot):
    for i in range(qd.shape[0]):
        q_start = params[i, 0]
        delta = params[i, 1] - q_start
        duration = params[i, 3]
        tau = (t - params[i, 2]) / duration
        if tau <= 0.0:
            qd[i] = q_start
            qd_dot[i] = 0.0
            qd_ddot[i] = 0.0
        elif tau >= 1.0:
            qd[i] = q_start + delta
            qd_dot[i] = 0.0
            qd_ddot[i] = 0.0
        else:
            t2 = tau * tau
            t3 = t2 * tau
            qd[i] = q_start + delta * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2)
            qd_dot[i] = delta * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / duration
            qd_ddot[i] = delta * (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (duration * duration)

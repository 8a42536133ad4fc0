"""Per-joint sum of sines (any n). A trajectory member (:mod:`aofstsm.family`).

q_d,i(t) = o_i + Σ_k A_ik sin(ω_ik t + φ_ik), ω in rad/s, with q̇_d,i = Σ A ω cos(ω t + φ) and
q̈_d,i = −Σ A ω² sin(ω t + φ). Block ``[o_i, A_i1, ω_i1, φ_i1, A_i2, ...]`` (K = 1 + 3 S; a
joint with fewer terms is padded with A = 0).
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm._jit import njit

JOINTS = 0


def rows(n, offset, terms):
    """The (n, 1 + 3 K) block: per joint its offset, then (A, ω, φ) of each of its K terms."""
    width = max((len(t) for t in terms), default=0)
    out = np.zeros((n, 1 + 3 * max(width, 1)))
    for i in range(n):
        out[i, 0] = offset[i]
        for k, (amp, w, phi) in enumerate(terms[i]):
            out[i, 1 + 3 * k : 4 + 3 * k] = (amp, w, phi)
    return out


def pack(trajectory, n):
    from aofstsm import values as cfg

    return rows(
        n, cfg._per_joint("trajectory.offset", trajectory.offset, n), cfg.sine_terms(trajectory, n)
    )


@njit
def desired(t, params, qd, qd_dot, qd_ddot):
    n_terms = (params.shape[1] - 1) // 3
    for i in range(qd.shape[0]):
        x = params[i, 0]
        v = 0.0
        a = 0.0
        for k in range(n_terms):
            amp = params[i, 1 + 3 * k]
            w = params[i, 2 + 3 * k]
            arg = w * t + params[i, 3 + 3 * k]
            s = math.sin(arg)
            x += amp * s
            v += amp * w * math.cos(arg)
            a -= amp * w * w * s
        qd[i] = x
        qd_dot[i] = v
        qd_ddot[i] = a

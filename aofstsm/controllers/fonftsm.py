"""FONFTSM, the paper's comparison controller: a reconstruction (SPEC §6).

The paper names "FONFTSM (Ahmed et al. 2018b)" but prints none of it. This is SPEC's best public
reconstruction, after Ahmed, Wang & Tian (J. Vibration and Control, 2018): a model-free,
time-delay-estimation (TDE) fractional-order nonsingular fast terminal sliding mode controller.
Per joint i, with γ1 > 1 > γ2 > 0::

    s   = ė + k̄1 D^{β−1} sig(e)^{γ1} + k̄2 D^{β−1} sig(e)^{γ2}
    N̂   = τ(t−h) − N q̈(t−h)                      (TDE of the unknown dynamics)
    τ   = N̂ + N [q̈_d − k̄1 D^β sig(e)^{γ1} − k̄2 D^β sig(e)^{γ2} − K1 s − K̂2 sig(s)^ρ]
    K̂̇2 = μ |s|

"Parameters selected as same as the proposed method": k̄1, k̄2, β, N as for AOFSTSM; K1 = k1,
K̂2(0) = k2; γ2 = ν and μ = γ unless set (``controller.gamma2``, ``controller.mu``); γ1 and ρ are
``controller.gamma1`` (default 1.5) and ``controller.rho`` (default 0.5).

NOTE: q̈(t−h) is the acceleration produced under τ(t−h): in state feedback the backward
difference of the measured velocity over the last step, (q̇_k − q̇_{k−1}) / h; in output feedback
the differentiator's z2 at t_k. K̂2 advances by explicit Euler (SPEC §2).
"""

from __future__ import annotations

from aofstsm._jit import njit
from aofstsm.controllers.super_twisting import K1, K1_BAR, K2_BAR, N_GAIN, sig


@njit(inline="always")
def fonftsm_step(
    i, edot, qdd_d, d_int1, d_der1, d_int2, d_der2, qddot_prev, tau_prev, gains, k2_hat, mu, rho, h
):
    """Torque of joint ``i``; returns ``(tau_i, s_i, tde_i)`` and advances ``k2_hat[i]``."""
    k1_bar = gains[i, K1_BAR]
    k2_bar = gains[i, K2_BAR]
    N = gains[i, N_GAIN]
    s = edot + k1_bar * d_int1 + k2_bar * d_int2
    tde = tau_prev - N * qddot_prev
    u = qdd_d - k1_bar * d_der1 - k2_bar * d_der2 - gains[i, K1] * s - k2_hat[i] * sig(s, rho)
    k2_hat[i] += h * mu * abs(s)
    return tde + N * u, s, tde

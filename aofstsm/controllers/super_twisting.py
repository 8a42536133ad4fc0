"""Fractional-order super-twisting controllers (SPEC §6; paper eqs. 12, 16–18, 30, 31, 34).

Per joint i, with e = q̂ − q_d, ė = q̂̇ − q̇_d, x = sig(e)^ν and the fractional terms
``I = D^{β−1} x`` and ``D = D^β x`` from the fractional memory::

    s   = ė + k̄1 I + k̄2 e                                        (eq. 12)
    Ξ   = [1, |q̂_i|, q̂̇_i²]                                       (Assumption 1)
    u   = q̈_d − k̄1 D − k̄2 ė + Ξᵀ ς̂_i − k1 sig(s)^{1/2} + η         (eqs. 17/31 + 18)
    η̇   = −k2 sign(s)                                              (eq. 18, integral form)
    τ_i = N_i u                                                    (SPEC §6: eq. 8 makes τ = N u)
    ς̂̇_i = 0 if |s| ≤ ζ else −γ Ξ ½[(4k2 + k1²) sign(s) − k1 η / |s|^{1/2}]   (eq. 34)

Kinds (``CONTROLLER_KINDS``): ``aofstsm`` adapts ς̂ (the proposed method); ``ofstsm`` holds ς̂ at
the known bound ς (Sect. 4.1, model-based); ``fonftsm`` is the comparison controller, in
:mod:`aofstsm.controllers.fonftsm`. η and ς̂ advance by explicit Euler from the sample at
the start of the step (SPEC §2).

Per-joint gain row layout (``gains[i, :]``): k1_bar, k2_bar, k1, k2, N, sigma_0, sigma_1, sigma_2
(ς̂(0) for ``aofstsm``, ς for ``ofstsm``).
"""

from __future__ import annotations

import math

from aofstsm._jit import njit

CONTROLLER_KINDS = {"aofstsm": 0, "ofstsm": 1, "fonftsm": 2}
AOFSTSM, OFSTSM, FONFTSM = 0, 1, 2
JOINT_GAIN_NAMES = ("k1_bar", "k2_bar", "k1", "k2", "N", "sigma_0", "sigma_1", "sigma_2")
N_JOINT_GAINS = len(JOINT_GAIN_NAMES)
K1_BAR, K2_BAR, K1, K2, N_GAIN, SIGMA0 = 0, 1, 2, 3, 4, 5


@njit(inline="always")
def sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(inline="always")
def sig(x, p):
    """sig(x)^p = |x|^p sign(x)."""
    return math.copysign(abs(x) ** p, x) if x != 0.0 else 0.0


@njit(inline="always")
def sliding_surface(e, edot, d_int, k1_bar, k2_bar):
    """s = ė + k̄1 D^{β−1} sig(e)^ν + k̄2 e (eq. 12)."""
    return edot + k1_bar * d_int + k2_bar * e


@njit(inline="always")
def controller_step(
    kind, i, e, edot, q_hat, qdot_hat, qdd_d, d_int, d_der, gains, eta, sigma_hat, zeta, gamma, h
):
    """Torque of joint ``i`` at this sample, and the Euler update of η_i and ς̂_i.

    Returns ``(tau_i, s_i)``. ``eta`` (n,) and ``sigma_hat`` (n, 3) are updated in place.
    """
    k1_bar = gains[i, K1_BAR]
    k2_bar = gains[i, K2_BAR]
    k1 = gains[i, K1]
    k2 = gains[i, K2]
    s = sliding_surface(e, edot, d_int, k1_bar, k2_bar)
    xi1 = abs(q_hat)
    xi2 = qdot_hat * qdot_hat
    adaptive_term = sigma_hat[i, 0] + xi1 * sigma_hat[i, 1] + xi2 * sigma_hat[i, 2]
    eta_i = eta[i]
    u = qdd_d - k1_bar * d_der - k2_bar * edot + adaptive_term - k1 * sig(s, 0.5) + eta_i
    tau = gains[i, N_GAIN] * u
    sign_s = sign(s)
    eta[i] = eta_i - h * k2 * sign_s
    if kind == AOFSTSM and abs(s) > zeta:
        # −γ Ξ Bᵀ K ξ with ξ = [sig(s)^{1/2}, η], B = [|s|^{−1/2}, 0]ᵀ (eq. 34 written out).
        drive = 0.5 * ((4.0 * k2 + k1 * k1) * sign_s - k1 * eta_i / math.sqrt(abs(s)))
        sigma_hat[i, 0] -= h * gamma * drive
        sigma_hat[i, 1] -= h * gamma * xi1 * drive
        sigma_hat[i, 2] -= h * gamma * xi2 * drive
    return tau, s

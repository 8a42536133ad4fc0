"""AOFSTSM, the proposed adaptive fractional-order super-twisting controller (model §6; paper eqs.
12, 16–18, 30, 31, 34). A member of the controller family (contract: :mod:`aofstsm.family`).

Per joint i, with e = q̂ − q_d, ė = q̂̇ − q̇_d, x = sig(e)^ν and the fractional terms
``I = D^{β−1} x`` and ``D = D^β x`` from the fractional memory::

    s   = ė + k̄1 I + k̄2 e                                        (eq. 12)
    Ξ   = [1, |q̂_i|, q̂̇_i²]                                       (Assumption 1)
    u   = q̈_d − k̄1 D − k̄2 ė + Ξᵀ ς̂_i − k1 sig(s)^{1/2} + η         (eqs. 17/31 + 18)
    η̇   = −k2 sign(s)                                              (eq. 18, integral form)
    τ_i = N_i u                                                    (model §6: eq. 8 makes τ = N u)
    ς̂̇_i = 0 if |s| ≤ ζ else −γ Ξ ½[(4k2 + k1²) sign(s) − k1 η / |s|^{1/2}]   (eq. 34)

η and ς̂ advance by explicit Euler from the sample at the start of the step (model §2). OFSTSM
(:mod:`aofstsm.controllers.ofstsm`) is the same law with ς̂ held at the known bound ς.
"""

from __future__ import annotations

import math

from aofstsm._jit import njit
from aofstsm.controllers._windup import eta_step
from aofstsm.family import Param
from aofstsm.maths import sign

LABEL = "AOFSTSM"
PARAMS = (
    Param("k1_bar", 0.1, low=0.0, doc="k̄1, weight of D^{β−1} sig(e)^ν in s (eq. 12)"),
    Param("k2_bar", 60.0, low=0.0, doc="k̄2, weight of e in s (eq. 12)"),
    Param("k1", 20.0, low=0.0, doc="k1, super-twisting gain of sig(s)^{1/2} (eq. 18)"),
    Param("k2", 10.0, low=0.0, doc="k2, super-twisting integral gain (eq. 18)"),
    Param("N", 0.1, low=0.0, doc="τ = N u (docs/model.md §6)"),
    Param(
        "sigma_hat0",
        (2.0, 2.0, 2.0),
        low=0.0,
        low_open=False,
        size=3,
        doc="ς̂(0) (AOFSTSM) or the fixed bound ς (OFSTSM)",
    ),
    Param("nu", 0.8, low=0.0, high=1.0, per_joint=False, doc="ν, exponent of x = sig(e)^ν"),
    Param("zeta", 2.0, low=0.0, low_open=False, per_joint=False, doc="ζ, dead zone of eq. 34"),
    Param(
        "gamma", 0.01, low=0.0, low_open=False, per_joint=False, doc="γ, adaptation rate of eq. 34"
    ),
    Param(
        "anti_windup",
        False,
        per_joint=False,
        doc="conditional integration of η while the actuator falls short (docs/model.md §6)",
    ),
)
K1_BAR, K2_BAR, K1, K2, N_GAIN, SIGMA0, NU, ZETA, GAMMA, ANTI_WINDUP = (
    0,
    1,
    2,
    3,
    4,
    5,
    8,
    9,
    10,
    11,
)
#: ``tau_commanded``: the torque this law commanded at the previous sample (the anti-windup
#: compares it with the applied ``tau_prev``).
STATE = ("eta", "sigma_hat_0", "sigma_hat_1", "sigma_hat_2", "tau_commanded")
ETA, SIGMA, TAU_COMMANDED = 0, 1, 4
MEMORY = ("nu",)


@njit(inline="always")
def sliding_surface(e, edot, d_int, k1_bar, k2_bar):
    """s = ė + k̄1 D^{β−1} sig(e)^ν + k̄2 e (eq. 12)."""
    return edot + k1_bar * d_int + k2_bar * e


@njit(inline="always")
def init(p, state):
    """η(0) = 0, ς̂(0) from ``sigma_hat0``, no earlier command."""
    state[ETA] = 0.0
    state[TAU_COMMANDED] = 0.0
    for c in range(3):
        state[SIGMA + c] = p[SIGMA0 + c]


@njit(inline="always")
def super_twisting(p, state, e, edot, q_hat, qdot_hat, qd_ddot, d_int, d_der, tau_prev, h, adapt):
    """Torque of one joint, and the Euler update of η (held by the anti-windup, when on, see
    :mod:`aofstsm.controllers._windup`) and (``adapt``) ς̂. Returns (τ, s)."""
    k1_bar = p[K1_BAR]
    k2_bar = p[K2_BAR]
    k1 = p[K1]
    k2 = p[K2]
    s = sliding_surface(e, edot, d_int, k1_bar, k2_bar)
    xi1 = abs(q_hat)
    xi2 = qdot_hat * qdot_hat
    adaptive_term = state[SIGMA] + xi1 * state[SIGMA + 1] + xi2 * state[SIGMA + 2]
    eta_i = state[ETA]
    # |s|^{1/2} once: sig(s)^{1/2} is its signed copy and eq. 34 divides by it.
    root_s = math.sqrt(abs(s))
    sig_half = math.copysign(root_s, s) if s != 0.0 else 0.0
    u = qd_ddot - k1_bar * d_der - k2_bar * edot + adaptive_term - k1 * sig_half + eta_i
    tau = p[N_GAIN] * u
    sign_s = sign(s)
    windup = p[ANTI_WINDUP]
    state[ETA] = eta_i + eta_step(windup, state[TAU_COMMANDED], tau_prev, sign_s, -h * k2 * sign_s)
    if windup != 0.0:
        state[TAU_COMMANDED] = tau
    if adapt and abs(s) > p[ZETA]:
        # −γ Ξ Bᵀ K ξ with ξ = [sig(s)^{1/2}, η], B = [|s|^{−1/2}, 0]ᵀ (eq. 34 written out).
        gamma = p[GAMMA]
        drive = 0.5 * ((4.0 * k2 + k1 * k1) * sign_s - k1 * eta_i / root_s)
        state[SIGMA] -= h * gamma * drive
        state[SIGMA + 1] -= h * gamma * xi1 * drive
        state[SIGMA + 2] -= h * gamma * xi2 * drive
    return tau, s


@njit(inline="always")
def step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h):
    """The controller contract's step (:mod:`aofstsm.family`): ς̂ adapts."""
    return super_twisting(
        p, state, e, edot, q_hat, qdot_hat, qd_ddot, d_int[i], d_der[i], tau_prev, h, True
    )

"""STA: the conventional integer-order super-twisting controller, a baseline (model-free, no
fractional memory). A member of the controller family (contract: :mod:`aofstsm.family`).

It is AOFSTSM's law (:mod:`aofstsm.controllers.aofstsm`) in the β = 1 limit with the fractional
term and the adaptive term dropped (k̄1 = 0, ς̂ = 0): a linear surface and Levant's
super-twisting reaching law, per joint::

    s   = ė + k̄2 e
    u   = q̈_d − k̄2 ė − k1 sig(s)^{1/2} + η,     η̇ = −k2 sign(s)
    τ_i = N_i u

η advances by explicit Euler (docs/model.md §2). k̄2, k1, k2, N are the proposed method's fields.
"""

from __future__ import annotations

from aofstsm._jit import njit
from aofstsm.controllers._windup import eta_step
from aofstsm.family import Param
from aofstsm.maths import sig, sign

LABEL = "STA"
PARAMS = (
    Param("k2_bar", 60.0, low=0.0, doc="k̄2, slope of the surface s = ė + k̄2 e"),
    Param("k1", 20.0, low=0.0, doc="k1, gain of sig(s)^{1/2}"),
    Param("k2", 10.0, low=0.0, doc="k2, integral gain"),
    Param("N", 0.1, low=0.0, doc="τ = N u"),
    Param(
        "anti_windup",
        False,
        per_joint=False,
        doc="conditional integration of η while the actuator falls short (docs/model.md §6)",
    ),
)
K2_BAR, K1, K2, N_GAIN, ANTI_WINDUP = range(5)
#: η and the torque commanded at the previous sample (read by the anti-windup).
STATE = ("eta", "tau_commanded")
ETA, TAU_COMMANDED = range(2)
MEMORY = ()


@njit(inline="always")
def init(p, state):
    state[ETA] = 0.0
    state[TAU_COMMANDED] = 0.0


@njit(inline="always")
def step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h):
    lam = p[K2_BAR]
    s = edot + lam * e
    eta = state[ETA]
    u = qd_ddot - lam * edot - p[K1] * sig(s, 0.5) + eta
    tau = p[N_GAIN] * u
    sign_s = sign(s)
    windup = p[ANTI_WINDUP]
    state[ETA] = eta + eta_step(windup, state[TAU_COMMANDED], tau_prev, sign_s, -h * p[K2] * sign_s)
    if windup != 0.0:
        state[TAU_COMMANDED] = tau
    return tau, s

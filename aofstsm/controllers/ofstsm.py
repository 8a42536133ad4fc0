"""OFSTSM: the super-twisting law of :mod:`aofstsm.controllers.aofstsm` with ς̂ held at the
known bound ς (paper Sect. 4.1, model-based; model §6). A member of the controller family."""

from __future__ import annotations

from aofstsm._jit import njit
from aofstsm.controllers.aofstsm import MEMORY, PARAMS, STATE, super_twisting
from aofstsm.controllers.aofstsm import init as init  # noqa: PLC0414 (the contract's name)

__all__ = ["MEMORY", "PARAMS", "STATE", "init", "step"]
LABEL = "OFSTSM"


@njit(inline="always")
def step(p, state, e, edot, q_hat, qdot_hat, qddot_hat, qd_ddot, d_int, d_der, i, n, tau_prev, h):
    """The controller contract's step: ς stays fixed."""
    return super_twisting(
        p, state, e, edot, q_hat, qdot_hat, qd_ddot, d_int[i], d_der[i], tau_prev, h, False
    )

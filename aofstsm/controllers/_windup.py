"""Conditional integration for the super-twisting members' η (docs/model.md §6, anti-windup).

η̇ = −k2 sign(s) keeps integrating while the actuator cannot deliver the torque the law asks
for, and the η so accumulated must be unwound after the saturation ends (windup). With
``anti_windup`` on, η is not integrated at a sample where the previous sample's applied torque
fell short of its command in the direction η's step pushes the torque: τ = N u with N > 0 and
u ∋ +η, so the step −h k2 sign(s) pushes τ towards −sign(s), and it is held when
(τc_{k−1} − τ_{k−1}) · sign(s) < 0. Under a pure saturation that is "saturated in the direction
of η's step"; the command is the member's own state (``tau_commanded``), the applied torque the
contract's ``tau_prev``. With an ideal actuator τ = τc and nothing is held.
"""

from __future__ import annotations

from aofstsm._jit import njit


@njit(inline="always")
def eta_step(on, commanded_prev, tau_prev, sign_s, step):
    """η's increment ``step`` (−h k2 sign(s)), or 0 while conditional integration holds it."""
    if on != 0.0 and (commanded_prev - tau_prev) * sign_s < 0.0:
        return 0.0
    return step

"""Joint friction, a payload and an external torque pulse: the plant's non-idealities (model §14).

They are the same for every plant kind, so they live beside the members rather than in them:
the step loop adds them only in kernels generated for a batch that has them
(:mod:`aofstsm.kernels.codegen`'s ``friction``, ``payload`` and ``pulse`` blocks), and a kernel
without them holds none of this code.

A kernel that has any of them gets a plant row extended past the member's own row (length P0,
its member's layout), the one place this layout is written down::

    [ own row (P0) | row with the payload (P0) | pulse amplitude (n) | friction (FRICTION_BLOCK n) ]

so that every offset follows from the row's length and n (:func:`offsets`). Friction per joint:
``[F_v, F_c, F_s, v_s, v_c]``.
"""

from __future__ import annotations

import math

from aofstsm._jit import njit

#: Friction numbers per joint: viscous F_v, Coulomb F_c, static F_s, Stribeck velocity v_s and
#: smoothing velocity v_c (0: sign(q̇)).
FRICTION_BLOCK = 5
F_VISCOUS, F_COULOMB, F_STATIC, F_STRIBECK, F_SMOOTHING = range(FRICTION_BLOCK)
#: The default smoothing velocity v_c [rad/s] of tanh(q̇ / v_c).
SMOOTHING = 0.01


@njit(inline="always")
def offsets(length, n):
    """(P0, pulse, friction): the own row's length and the offsets of the pulse amplitudes and of
    the friction block in an extended row of ``length`` floats for n joints."""
    friction = length - FRICTION_BLOCK * n
    pulse = friction - n
    return pulse // 2, pulse, friction


@njit(inline="always")
def joint_friction(p, at, qdot_i):
    """F(q̇) = F_v q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/v_c) of one joint, from the
    five numbers at ``p[at:]`` (docs/model.md §14); v_c = 0 gives sign(q̇)."""
    v_c = p[at + F_SMOOTHING]
    if v_c > 0.0:
        # tanh |x| = (1 − e) / (1 + e) with e = exp(−2|x|) ∈ (0, 1]: one exp, where libm's
        # tanh cost about twice as much per call (RK4 evaluates this 4 n times a step); within
        # a few ulp of tanh, and no overflow for any |x|.
        e = math.exp(-2.0 * abs(qdot_i) / v_c)
        direction = math.copysign((1.0 - e) / (1.0 + e), qdot_i)
    else:
        direction = 1.0 if qdot_i > 0.0 else (-1.0 if qdot_i < 0.0 else 0.0)
    coulomb = p[at + F_COULOMB]
    level = coulomb
    hump = p[at + F_STATIC] - coulomb
    if hump != 0.0:
        ratio = qdot_i / p[at + F_STRIBECK]
        level += hump * math.exp(-ratio * ratio)
    return p[at + F_VISCOUS] * qdot_i + level * direction


@njit(inline="always")
def add_friction(p, qdot, bias):
    """bias += F(q̇), per joint, for the extended row ``p`` (layout above)."""
    n = qdot.shape[0]
    at = p.shape[0] - FRICTION_BLOCK * n
    for i in range(n):
        bias[i] += joint_friction(p, at + FRICTION_BLOCK * i, qdot[i])


# Packing (plain Python, above the jitted line).


def _per_joint(name, v, n):
    from aofstsm import values

    return values._per_joint(name, v, n, low=0.0, low_open=False)


def friction_rows(plant, n):
    """The (n, FRICTION_BLOCK) friction block of ``plant`` (a PlantConfig), validated: every
    coefficient >= 0, v_s > 0. Without ``friction_stribeck`` F_s = F_c (no Stribeck hump)."""
    import numpy as np

    from aofstsm import values

    block = np.zeros((n, FRICTION_BLOCK))
    block[:, F_VISCOUS] = _per_joint("plant.friction_viscous", plant.friction_viscous, n)
    block[:, F_COULOMB] = _per_joint("plant.friction_coulomb", plant.friction_coulomb, n)
    block[:, F_SMOOTHING] = _per_joint("plant.friction_smoothing", plant.friction_smoothing, n)
    stribeck = plant.friction_stribeck
    if stribeck is None:
        block[:, F_STATIC] = block[:, F_COULOMB]
        block[:, F_STRIBECK] = 1.0
        return block
    allowed = "[F_s, v_s] (F_s >= 0, v_s > 0), or one such pair per joint, or null"
    pair = isinstance(stribeck, (list, tuple)) and len(stribeck) == 2
    shared = pair and all(values._is_number(x) for x in stribeck)
    if shared:
        rows = [stribeck] * n
    elif (
        isinstance(stribeck, (list, tuple))
        and len(stribeck) == n
        and all(isinstance(r, (list, tuple)) and len(r) == 2 for r in stribeck)
    ):
        rows = list(stribeck)
    else:
        raise values.ConfigError("plant.friction_stribeck", stribeck, allowed)
    for i, (f_s, v_s) in enumerate(rows):
        name = "plant.friction_stribeck" + ("" if shared else f"[{i}]")
        if not (values._is_number(f_s) and values._is_number(v_s)):
            raise values.ConfigError(name, [f_s, v_s], allowed)
        block[i, F_STATIC] = values._number(f"{name}[0]", f_s, low=0.0, low_open=False)
        block[i, F_STRIBECK] = values._number(f"{name}[1]", v_s, low=0.0)
    return block


def pulse_amplitudes(plant, n):
    """The pulse's per-joint amplitude [N·m] (any sign)."""
    import numpy as np

    from aofstsm import values

    return np.asarray(values._per_joint("plant.pulse_amplitude", plant.pulse_amplitude, n))


def flags(plant, n) -> tuple[bool, bool, bool]:
    """(friction, payload, pulse): which of the non-idealities ``plant`` has (each of them
    compiles its own code into the kernel; none: the default kernel)."""
    friction = friction_rows(plant, n)
    has_friction = bool(
        (friction[:, [F_VISCOUS, F_COULOMB]] != 0.0).any()
        or (friction[:, F_STATIC] != friction[:, F_COULOMB]).any()
    )
    has_payload = float(plant.payload_mass) > 0.0
    has_pulse = float(plant.pulse_duration) > 0.0 and bool(
        (pulse_amplitudes(plant, n) != 0.0).any()
    )
    return has_friction, has_payload, has_pulse


def extend_row(row, with_payload, plant, n):
    """The extended row (layout above) from the member's own ``row`` and ``with_payload`` (its
    row with the payload, the member's ``with_payload``)."""
    import numpy as np

    return np.concatenate(
        [row, with_payload, pulse_amplitudes(plant, n), friction_rows(plant, n).ravel()]
    )

"""The paper's 2-DOF manipulator in closed form (docs/model.md §1, paper eq. 41 and Table 1).

All functions are jitted and see only a parameter row ``p`` (float64, layout below), the joint
state and preallocated outputs. They are the reference plant: the serial-arm plant that follows
must reproduce them.

Parameter row layout (``p[i]``):

=====  ===================  ===========================================================
index  name                 meaning
=====  ===================  ===========================================================
0      m1                   link 1 mass [kg]
1      m2                   link 2 mass [kg]
2      I1                   link 1 (rotor) inertia [kg m^2], added to M11 as printed
3      I2                   link 2 (rotor) inertia [kg m^2], added to M22 as printed
4      l1                   link 1 length [m]
5      l2                   link 2 length [m]
6      g                    gravity [m/s^2]
7      gravity_as_printed   1.0: paper's ``cos q2`` in G1; 0.0: textbook ``cos q1`` (model §1)
8      disturbance_scale    multiplies the paper's d (1.0 = paper, 0.0 = none)
=====  ===================  ===========================================================
"""

from __future__ import annotations

import math

from aofstsm._jit import njit

N_JOINTS = 2
#: The plant contract's number of joints (:mod:`aofstsm.family`).
JOINTS = N_JOINTS
PARAM_NAMES = ("m1", "m2", "I1", "I2", "l1", "l2", "g", "gravity_as_printed", "disturbance_scale")
N_PARAMS = len(PARAM_NAMES)
M1, M2, I1, I2, L1, L2, G, GRAVITY_AS_PRINTED, DISTURBANCE_SCALE = range(N_PARAMS)


@njit(inline="always")
def joint_trig(q):
    """(sin q1, cos q1, sin q2, cos q2): every angle function of the model derives from these.

    They are the plant's only transcendental calls. Each sin/cos pair shares its argument and
    sits in one block, so LLVM emits one ``sincos`` per joint: two calls per evaluation, where
    the terms as printed (cos q2, sin q2, cos(q1 + q2), cos q1, sin 3q1, sin 2q2) took six, and
    RK4 evaluates the terms four times a step.
    """
    q1 = q[0]
    q2 = q[1]
    return math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)


@njit(inline="always")
def _mass(p, c2, M):
    m2l1l2c = p[M2] * p[L1] * p[L2] * c2
    m2l2sq = p[M2] * p[L2] * p[L2]
    M[0, 0] = (p[M1] + p[M2]) * p[L1] * p[L1] + m2l2sq + 2.0 * m2l1l2c + p[I1]
    M[0, 1] = m2l2sq + m2l1l2c
    M[1, 0] = M[0, 1]
    M[1, 1] = m2l2sq + p[I2]


@njit(inline="always")
def _coriolis(p, s2, qdot, out):
    h = p[M2] * p[L1] * p[L2] * s2
    out[0] = -h * (2.0 * qdot[0] * qdot[1] + qdot[1] * qdot[1])
    out[1] = h * qdot[0] * qdot[0]


@njit(inline="always")
def _gravity(p, s1, c1, s2, c2, out):
    g = p[G]
    # cos(q1 + q2) by the addition theorem: within a few ulp of 1 of the exact value, where cos
    # of the rounded sum is off by up to ulp(q1 + q2) / 2 (tests/test_trig_identities.py).
    c12 = c1 * c2 - s1 * s2
    first = c2 if p[GRAVITY_AS_PRINTED] != 0.0 else c1
    out[0] = (p[M1] + p[M2]) * g * p[L1] * first + p[M2] * g * p[L2] * c12
    out[1] = p[M2] * g * p[L2] * c12


@njit(inline="always")
def _disturbance(p, s1, s2, c2, qdot, out):
    scale = p[DISTURBANCE_SCALE]
    # sin 3q1 = sin q1 (3 − 4 sin² q1) and sin 2q2 = 2 sin q2 cos q2, within a few ulp of 1 of
    # the exact values; sin(3.0 * q1) is off by up to ulp(3 q1) / 2 (its argument's rounding).
    sin3q1 = s1 * (3.0 - 4.0 * s1 * s1)
    sin2q2 = 2.0 * s2 * c2
    out[0] = scale * (0.5 * qdot[0] + sin3q1)
    out[1] = scale * (1.3 * qdot[1] - sin2q2)


@njit(inline="always")
def mass_matrix(p, q, M):
    """Inertia matrix M(q) (docs/model.md §1), written into ``M`` (2, 2)."""
    _mass(p, math.cos(q[1]), M)


@njit(inline="always")
def coriolis_times_qdot(p, q, qdot, out):
    """C(q, q̇) q̇ in the Euler–Lagrange form that belongs to the printed M (docs/model.md §1)."""
    _coriolis(p, math.sin(q[1]), qdot, out)


@njit(inline="always")
def gravity(p, q, out):
    """G(q): textbook form, or the paper's printed ``cos q2`` in the first term (model §1)."""
    s1, c1, s2, c2 = joint_trig(q)
    _gravity(p, s1, c1, s2, c2, out)


@njit(inline="always")
def disturbance(p, q, qdot, out):
    """The paper's disturbance d = [0.5 q̇1 + sin 3q1, 1.3 q̇2 − sin 2q2], scaled (model §1)."""
    s1, c1, s2, c2 = joint_trig(q)
    _disturbance(p, s1, s2, c2, qdot, out)


@njit(inline="always")
def _bias(p, s1, c1, s2, c2, qdot, out, work):
    _coriolis(p, s2, qdot, out)
    _gravity(p, s1, c1, s2, c2, work)
    out[0] += work[0]
    out[1] += work[1]
    _disturbance(p, s1, s2, c2, qdot, work)
    out[0] += work[0]
    out[1] += work[1]


@njit(inline="always")
def bias_forces(p, q, qdot, out, work):
    """C(q, q̇) q̇ + G(q) + d into ``out``: all but M q̈ in M q̈ + C q̇ + G + d = τ (eq. 41).

    ``work`` is scratch of length 2, so that the step loop allocates nothing.
    """
    s1, c1, s2, c2 = joint_trig(q)
    _bias(p, s1, c1, s2, c2, qdot, out, work)


@njit(inline="always")
def potential_energy(p, q):
    """Potential energy for the textbook gravity (docs/model.md §1 energy check).

    sin(q1 + q2) by the addition theorem, from the same sines and cosines as :func:`gravity`.
    """
    s1, c1, s2, c2 = joint_trig(q)
    s12 = s1 * c2 + c1 * s2
    return (p[M1] + p[M2]) * p[G] * p[L1] * s1 + p[M2] * p[G] * p[L2] * s12


# The plant contract (:mod:`aofstsm.family`).


@njit
def work_length(n):
    """Scratch for :func:`bias_forces`: n floats."""
    return n


@njit(inline="always")
def terms(p, q, qdot, M, bias, work):
    """M(q) and C q̇ + G + d (the plant contract), from one :func:`joint_trig` per call."""
    s1, c1, s2, c2 = joint_trig(q)
    _mass(p, c2, M)
    _bias(p, s1, c1, s2, c2, qdot, bias, work)


def pack(config):
    """The parameter row of ``config.plant`` (layout above)."""
    import numpy as np

    plant = config.plant
    row = np.empty(N_PARAMS)
    for idx, name in enumerate(PARAM_NAMES[:7]):
        row[idx] = float(getattr(plant, name))
    row[GRAVITY_AS_PRINTED] = 1.0 if plant.gravity == "as_printed" else 0.0
    row[DISTURBANCE_SCALE] = float(plant.disturbance_scale)
    return row


def with_payload(row, m_p):
    """The row with a point mass ``m_p`` [kg] at the tip of link 2 (docs/model.md §14): link 2
    is itself a point mass at its tip (model §1), so the payload adds to it, m2 → m2 + m_p."""
    out = row.copy()
    out[M2] += m_p
    return out
